# SPDX-License-Identifier: BSD-3-Clause
# One library, one folder per module (see docs/architecture.md). Sources are globbed: a new file in
# src/<module>/, or a new module folder src/<module>/, joins the build without editing this file.
file(GLOB SMPLCAP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
# The module names (folders of src/), for the apps and the Python extension.
set(SMPLCAP_MODULE_NAMES)
foreach(f IN LISTS SMPLCAP_SOURCES)
  get_filename_component(_dir ${f} DIRECTORY)
  get_filename_component(_mod ${_dir} NAME)
  list(APPEND SMPLCAP_MODULE_NAMES ${_mod})
endforeach()
list(REMOVE_DUPLICATES SMPLCAP_MODULE_NAMES)
set(SMPLCAP_MODULE_NAMES ${SMPLCAP_MODULE_NAMES} PARENT_SCOPE)

# The demo's generator config (configs/synthetic_small.yaml), embedded in the library.
file(READ ${PROJECT_SOURCE_DIR}/configs/synthetic_small.yaml SMPLCAP_DEMO_CONFIG)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/synthetic_small.yaml)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/demo/demo_config.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated_private/demo_config.h @ONLY)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/core/version.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/smplcap/core/version_config.h @ONLY)

# Two groups of units, each with its own precompiled header (docs/build.md): loading a PCH costs
# in proportion to its size, and most units only use tensors. Those include <torch/types.h> (a
# 320 MB PCH, src/pch.h); the units that use libtorch's nn, optim or serialize API include
# <torch/torch.h> (570 MB, src/pch_torch.h) and are compiled as an object library whose objects
# join libsmplcap. The group follows from the unit's own #include: no list to keep.
set(SMPLCAP_TORCH_SOURCES)
foreach(f IN LISTS SMPLCAP_SOURCES)
  file(STRINGS ${f} _full REGEX "^#include <torch/torch.h>")
  if(_full)
    list(APPEND SMPLCAP_TORCH_SOURCES ${f})
  endif()
endforeach()
list(REMOVE_ITEM SMPLCAP_SOURCES ${SMPLCAP_TORCH_SOURCES})
add_library(smplcap_torch_units OBJECT ${SMPLCAP_TORCH_SOURCES})

option(SMPLCAP_SHARED "Build libsmplcap as a shared library" ON)
if(SMPLCAP_SHARED)
  add_library(smplcap SHARED ${SMPLCAP_SOURCES} $<TARGET_OBJECTS:smplcap_torch_units>)
else()
  add_library(smplcap STATIC ${SMPLCAP_SOURCES} $<TARGET_OBJECTS:smplcap_torch_units>)
endif()
add_library(smplcap::smplcap ALIAS smplcap)
target_compile_features(smplcap PUBLIC cxx_std_17)
target_include_directories(smplcap
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Torch is public: the API takes and returns at::Tensor. OpenCV: the components the sources include
# (core, imgproc, imgcodecs; videoio for io/frames.cpp and mocap/outputs.cpp).
target_link_libraries(smplcap PUBLIC torch Eigen3::Eigen)
set(_private_libs opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio hdf5::hdf5
    nlohmann_json::nlohmann_json yaml-cpp libzip::zip PkgConfig::MATIO Threads::Threads)
foreach(t smplcap smplcap_torch_units)
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_BINARY_DIR}/generated_private)
  target_link_libraries(${t} PRIVATE ${_private_libs})
  target_compile_options(${t} PRIVATE -Wall -Wextra -Wno-unused-parameter)
endforeach()
# The object library gets the library's public usage requirements (its headers, torch, Eigen).
target_include_directories(smplcap_torch_units PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
                           ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(smplcap_torch_units PRIVATE torch Eigen3::Eigen)
target_compile_features(smplcap_torch_units PRIVATE cxx_std_17)
set_target_properties(smplcap PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                         EXPORT_NAME smplcap)
# Distributed training (train/distributed.cpp): libtorch's c10d ProcessGroupGloo is exported by
# Debian's libtorch, its header needs gloo's headers (libgloo-dev).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/train/distributed.cpp)
  find_path(SMPLCAP_GLOO_INCLUDE gloo/algorithm.h)
  if(SMPLCAP_GLOO_INCLUDE)
    set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/train/distributed.cpp PROPERTIES
      COMPILE_DEFINITIONS "USE_C10D_GLOO;SMPLCAP_HAS_GLOO" SKIP_PRECOMPILE_HEADERS ON)
  else()
    message(STATUS "smplcap: gloo headers not found (libgloo-dev): training on one process only")
  endif()
endif()
# Unity builds (docs/build.md): a batch of units compiled as one, so the precompiled header is
# loaded and libtorch's inline code generated once per batch instead of once per unit. The glob's
# sorted order keeps each module's units together. SMPLCAP_UNITY=OFF (top-level CMakeLists.txt)
# compiles unit by unit; the sanitized build of fuzz/ always does.
if(SMPLCAP_UNITY)
  set_target_properties(smplcap PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
  set_target_properties(smplcap_torch_units PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 3)
endif()
if(SMPLCAP_USE_PCH)
  target_precompile_headers(smplcap PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/pch.h)
  target_precompile_headers(smplcap_torch_units PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/pch_torch.h)
  # Units that include no torch header: loading the torch PCH would cost them ~5-14 s of CPU each
  # against ~1 s without it (docs/build.md).
  set_source_files_properties(src/core/log.cpp src/core/progress.cpp src/core/version.cpp src/io/zip.cpp src/train/launch.cpp
                              PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()

if(SMPLCAP_INSTALL)
  include(CMakePackageConfigHelpers)
  install(TARGETS smplcap EXPORT smplcapTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY include/smplcap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/generated/smplcap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT smplcapTargets NAMESPACE smplcap:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smplcap)
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/smplcapConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/smplcapConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smplcap)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/smplcapConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/smplcapConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/smplcapConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smplcap)
endif()
