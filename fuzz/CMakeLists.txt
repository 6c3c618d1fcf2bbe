# SPDX-License-Identifier: BSD-3-Clause
# Fuzzing and sanitizers for the readers of user files (docs/fuzzing.md). A small project of its
# own, built with clang by tools/fuzz.sh and tools/sanitize.sh: it compiles the modules that read
# files and what they stand on (core, geometry, camera, io, body, render, data, nets,
# train/config.cpp for the YAML configs, video/track.cpp for OpenPose tracking) into one static
# library with ASan + UBSan + libFuzzer coverage, then one libFuzzer target per parser and, with
# SMPLCAP_FUZZ_TESTS=ON, the io, body and data unit tests against the same sanitized library.
cmake_minimum_required(VERSION 3.18)
project(smplcap_fuzz LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "fuzz/: libFuzzer needs clang (configure with CC=clang CXX=clang++)")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Debug)
endif()

get_filename_component(SMPLCAP_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
list(APPEND CMAKE_MODULE_PATH "${SMPLCAP_ROOT}/cmake")

# The library's version, for core/version.h (read from the top-level project() line).
file(STRINGS "${SMPLCAP_ROOT}/CMakeLists.txt" _proj REGEX "^project\\(smplcap VERSION")
string(REGEX MATCH "VERSION ([0-9]+)\\.([0-9]+)\\.([0-9]+)" _v "${_proj}")
set(PROJECT_VERSION "${CMAKE_MATCH_1}.${CMAKE_MATCH_2}.${CMAKE_MATCH_3}")
set(PROJECT_VERSION_MAJOR ${CMAKE_MATCH_1})
set(PROJECT_VERSION_MINOR ${CMAKE_MATCH_2})
set(PROJECT_VERSION_PATCH ${CMAKE_MATCH_3})
configure_file(${SMPLCAP_ROOT}/libsmplcap/src/core/version.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/smplcap/core/version_config.h @ONLY)

find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(yaml-cpp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json REQUIRED)
find_package(libzip REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(Threads REQUIRED)

# -fno-sanitize-recover=all: a UBSan report aborts like an ASan one, so libFuzzer counts it.
set(SMPLCAP_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
# vptr needs RTTI of every polymorphic type it sees; libtorch's headers are fine with it.

# The readers and what they stand on. Two precompiled headers, as in the main build (docs/build.md):
# <torch/types.h> for most units, <torch/torch.h> for those that include it themselves (nets).
set(_src ${SMPLCAP_ROOT}/libsmplcap/src)
set(_light)
set(_heavy)
foreach(m core geometry camera io body render data nets)
  file(GLOB _m CONFIGURE_DEPENDS ${_src}/${m}/*.cpp)
  list(APPEND _all ${_m})
endforeach()
list(APPEND _all ${_src}/train/config.cpp ${_src}/video/track.cpp)
foreach(f IN LISTS _all)
  file(STRINGS ${f} _full REGEX "^#include <torch/torch.h>")
  if(_full)
    list(APPEND _heavy ${f})
  else()
    list(APPEND _light ${f})
  endif()
endforeach()
set(_private_libs opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio hdf5::hdf5 nlohmann_json::nlohmann_json
    yaml-cpp libzip::zip PkgConfig::MATIO Threads::Threads)
add_library(smplcap_san_torch_units OBJECT ${_heavy})
add_library(smplcap_san STATIC ${_light} $<TARGET_OBJECTS:smplcap_san_torch_units>)
target_include_directories(smplcap_san PUBLIC ${SMPLCAP_ROOT}/libsmplcap/include ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(smplcap_san PUBLIC torch PRIVATE ${_private_libs})
target_link_options(smplcap_san INTERFACE ${SMPLCAP_SAN_FLAGS})
target_include_directories(smplcap_san_torch_units PRIVATE ${SMPLCAP_ROOT}/libsmplcap/include
                           ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(smplcap_san_torch_units PRIVATE torch ${_private_libs})
foreach(t smplcap_san smplcap_san_torch_units)
  target_include_directories(${t} PRIVATE ${_src})
  target_compile_options(${t} PRIVATE -O1 -g -fsanitize=fuzzer-no-link ${SMPLCAP_SAN_FLAGS})
endforeach()
target_precompile_headers(smplcap_san PRIVATE ${_src}/pch.h)
target_precompile_headers(smplcap_san_torch_units PRIVATE ${_src}/pch_torch.h)

# One libFuzzer target per parser: fuzz_<name> from targets/<name>.cpp.
file(GLOB _targets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/targets/*.cpp)
set(SMPLCAP_FUZZ_TARGETS)
foreach(f IN LISTS _targets)
  get_filename_component(_name ${f} NAME_WE)
  add_executable(fuzz_${_name} ${f})
  target_compile_options(fuzz_${_name} PRIVATE -O1 -g -fsanitize=fuzzer ${SMPLCAP_SAN_FLAGS})
  target_link_options(fuzz_${_name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/targets)
  target_link_libraries(fuzz_${_name} PRIVATE smplcap_san)
  list(APPEND SMPLCAP_FUZZ_TARGETS fuzz_${_name})
endforeach()
add_custom_target(fuzz_targets DEPENDS ${SMPLCAP_FUZZ_TARGETS})

# Seed generator: writes seed corpora with the library's own writers (no binary blobs committed).
add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_compile_options(fuzz_make_seeds PRIVATE -O1 -g ${SMPLCAP_SAN_FLAGS})
target_link_libraries(fuzz_make_seeds PRIVATE smplcap_san)
target_link_options(fuzz_make_seeds PRIVATE -fsanitize=fuzzer-no-link)

# The io, body and data unit tests, sanitized (tools/sanitize.sh), in one executable.
option(SMPLCAP_FUZZ_TESTS "Build the io, body and data unit tests with ASan + UBSan" ON)
if(SMPLCAP_FUZZ_TESTS)
  find_package(GTest REQUIRED)
  get_filename_component(_ext "${SMPLCAP_ROOT}/../shared/data" ABSOLUTE)
  set(SMPLCAP_FUZZ_EXTERNAL_DATA "${_ext}" CACHE PATH "Folder with sample files that are not shipped")
  file(GLOB _tests CONFIGURE_DEPENDS ${SMPLCAP_ROOT}/tests/io/*_test.cpp ${SMPLCAP_ROOT}/tests/body/*_test.cpp
       ${SMPLCAP_ROOT}/tests/data/*_test.cpp)
  add_executable(test_san ${_tests} ${SMPLCAP_ROOT}/tests/test_main.cpp)
  target_compile_options(test_san PRIVATE -O1 -g ${SMPLCAP_SAN_FLAGS})
  target_link_options(test_san PRIVATE -fsanitize=fuzzer-no-link)
  target_include_directories(test_san PRIVATE ${SMPLCAP_ROOT}/tests ${_src})
  target_link_libraries(test_san PRIVATE smplcap_san GTest::gtest opencv_core opencv_imgproc opencv_imgcodecs hdf5::hdf5
                        nlohmann_json::nlohmann_json)
  target_precompile_headers(test_san PRIVATE ${SMPLCAP_ROOT}/tests/test_pch.h)
  # The tests in unity batches, as in the main build (the library above stays unit by unit, which
  # also checks that each of its units compiles on its own includes).
  set_target_properties(test_san PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
  target_compile_definitions(test_san PRIVATE
    SMPLCAP_SAMPLES="${SMPLCAP_ROOT}/tests/samples"
    SMPLCAP_EXTERNAL_DATA="${SMPLCAP_FUZZ_EXTERNAL_DATA}"
    SMPLCAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    SMPLCAP_CLI=""
    SMPLCAP_FUZZ_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
endif()
