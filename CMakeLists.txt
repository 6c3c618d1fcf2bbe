# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.18)
project(smplcap VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Markerless motion capture from RGB video: SMPL pose and shape with libtorch")

# Options default ON only when smplcap is the top-level project (as fmt does), so a parent project
# that adds us with add_subdirectory() gets just the library.
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(SMPLCAP_MASTER_PROJECT ON)
else()
  set(SMPLCAP_MASTER_PROJECT OFF)
endif()
option(SMPLCAP_BUILD_TESTS "Build the GoogleTest suite" ${SMPLCAP_MASTER_PROJECT})
option(SMPLCAP_BUILD_PYTHON "Build the Python extension" ${SMPLCAP_MASTER_PROJECT})
option(SMPLCAP_BUILD_BENCH "Build the Google Benchmark programs" ${SMPLCAP_MASTER_PROJECT})
option(SMPLCAP_BUILD_APPS "Build the smplcap command-line tool" ${SMPLCAP_MASTER_PROJECT})
option(SMPLCAP_INSTALL "Generate the install target" ${SMPLCAP_MASTER_PROJECT})
option(SMPLCAP_USE_PCH "Use precompiled headers for libtorch" ON)
# Unity builds (docs/build.md): batches of units compiled as one. OFF: unit by unit, so an edit
# recompiles one unit, not its batch.
option(SMPLCAP_UNITY "Unity builds of the library, the CLI, the Python extension and the tests" ON)

if(SMPLCAP_MASTER_PROJECT)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  # ccache only on request: it cannot share objects between two checkouts (the precompiled
  # headers carry absolute paths and are not byte-reproducible), so a first build of a clone only
  # pays for it -- 18 % more wall time for the library on 2 cores (docs/build.md). It pays back
  # when one build folder is rebuilt from scratch or branches are switched back and forth.
  option(SMPLCAP_USE_CCACHE "Compile through ccache (rebuilds of one checkout)" OFF)
  if(SMPLCAP_USE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
    find_program(SMPLCAP_CCACHE ccache REQUIRED)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${SMPLCAP_CCACHE})
  endif()
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

include(GNUInstallDirs)
include(cmake/SmplcapDependencies.cmake)

add_subdirectory(libsmplcap)
if(SMPLCAP_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(SMPLCAP_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(SMPLCAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SMPLCAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
