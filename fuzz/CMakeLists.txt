# SPDX-License-Identifier: BSD-3-Clause
# Fuzzing and sanitizers for the io readers (docs/fuzzing.md). A small project of its own, built with
# clang by tools/fuzz.sh and tools/sanitize.sh: it compiles only core, io (less the files that need
# OpenCV or other modules) and camera/crop.cpp (openpose.cpp's crop transforms) into one static
# library with ASan + UBSan + libFuzzer coverage, then one libFuzzer target per parser and, with
# SMPLCAP_FUZZ_TESTS=ON, the io unit tests against the same sanitized library.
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
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json REQUIRED)
find_package(libzip REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(Threads REQUIRED)

# -fno-sanitize-recover=all: a UBSan report aborts like an ASan one, so libFuzzer counts it.
set(SMPLCAP_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
# vptr needs RTTI of every polymorphic type it sees; libtorch's headers are fine with it.

# The readers and what they need: core, io less capture_result.cpp (HDF5 results, rewritten
# elsewhere), frames.cpp and image.cpp (OpenCV), and camera/crop.cpp (ATen only).
set(_src ${SMPLCAP_ROOT}/libsmplcap/src)
file(GLOB SMPLCAP_FUZZ_LIB_SOURCES CONFIGURE_DEPENDS ${_src}/core/*.cpp ${_src}/io/*.cpp)
list(REMOVE_ITEM SMPLCAP_FUZZ_LIB_SOURCES ${_src}/io/capture_result.cpp ${_src}/io/frames.cpp ${_src}/io/image.cpp)
list(APPEND SMPLCAP_FUZZ_LIB_SOURCES ${_src}/camera/crop.cpp)

add_library(smplcap_io_san STATIC ${SMPLCAP_FUZZ_LIB_SOURCES})
target_include_directories(smplcap_io_san
  PUBLIC ${SMPLCAP_ROOT}/libsmplcap/include ${CMAKE_CURRENT_BINARY_DIR}/generated
  PRIVATE ${_src})
target_compile_options(smplcap_io_san PRIVATE -O1 -g -fsanitize=fuzzer-no-link ${SMPLCAP_SAN_FLAGS})
target_link_libraries(smplcap_io_san
  PUBLIC torch hdf5::hdf5 nlohmann_json::nlohmann_json libzip::zip PkgConfig::MATIO Threads::Threads)
target_link_options(smplcap_io_san INTERFACE ${SMPLCAP_SAN_FLAGS})

# One libFuzzer target per parser: fuzz_<name> from targets/<name>.cpp.
file(GLOB _targets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/targets/*.cpp)
set(SMPLCAP_FUZZ_TARGETS)
foreach(f IN LISTS _targets)
  get_filename_component(_name ${f} NAME_WE)
  add_executable(fuzz_${_name} ${f})
  target_compile_options(fuzz_${_name} PRIVATE -O1 -g -fsanitize=fuzzer ${SMPLCAP_SAN_FLAGS})
  target_link_options(fuzz_${_name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/targets)
  target_link_libraries(fuzz_${_name} PRIVATE smplcap_io_san)
  list(APPEND SMPLCAP_FUZZ_TARGETS fuzz_${_name})
endforeach()
add_custom_target(fuzz_targets DEPENDS ${SMPLCAP_FUZZ_TARGETS})

# Seed generator: writes seed corpora with the library's own writers (no binary blobs committed).
add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_compile_options(fuzz_make_seeds PRIVATE -O1 -g ${SMPLCAP_SAN_FLAGS})
target_link_libraries(fuzz_make_seeds PRIVATE smplcap_io_san)
target_link_options(fuzz_make_seeds PRIVATE -fsanitize=fuzzer-no-link)

# The io unit tests, sanitized (tools/sanitize.sh): every tests/io/*_test.cpp that needs only
# core and io (image_test.cpp needs OpenCV and io/image.cpp: left out).
option(SMPLCAP_FUZZ_TESTS "Build the io unit tests with ASan + UBSan" ON)
if(SMPLCAP_FUZZ_TESTS)
  find_package(GTest REQUIRED)
  get_filename_component(_ext "${SMPLCAP_ROOT}/../shared/data" ABSOLUTE)
  set(SMPLCAP_FUZZ_EXTERNAL_DATA "${_ext}" CACHE PATH "Folder with sample files that are not shipped")
  file(GLOB _tests CONFIGURE_DEPENDS ${SMPLCAP_ROOT}/tests/io/*_test.cpp)
  list(REMOVE_ITEM _tests ${SMPLCAP_ROOT}/tests/io/image_test.cpp)
  add_executable(test_io_san ${_tests} ${SMPLCAP_ROOT}/tests/test_main.cpp)
  target_compile_options(test_io_san PRIVATE -O1 -g ${SMPLCAP_SAN_FLAGS})
  target_link_options(test_io_san PRIVATE -fsanitize=fuzzer-no-link)
  target_include_directories(test_io_san PRIVATE ${SMPLCAP_ROOT}/tests ${_src})
  target_link_libraries(test_io_san PRIVATE smplcap_io_san GTest::gtest)
  target_compile_definitions(test_io_san PRIVATE
    SMPLCAP_SAMPLES="${SMPLCAP_ROOT}/tests/samples"
    SMPLCAP_EXTERNAL_DATA="${SMPLCAP_FUZZ_EXTERNAL_DATA}"
    SMPLCAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    SMPLCAP_FUZZ_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
endif()
