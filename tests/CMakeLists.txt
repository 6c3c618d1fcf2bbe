# SPDX-License-Identifier: BSD-3-Clause
find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per module folder: tests/<module>/*_test.cpp → test_<module>.
# SMPLCAP_TEST_DATA points at the repository's shared sample data (../shared/data) when present.
get_filename_component(SMPLCAP_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
function(smplcap_add_test_module mod)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${mod}/*_test.cpp)
  if(NOT _src)
    return()
  endif()
  add_executable(test_${mod} ${_src} ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp)
  target_link_libraries(test_${mod} PRIVATE smplcap::smplcap GTest::gtest
                        opencv_core opencv_imgproc opencv_imgcodecs hdf5::hdf5 nlohmann_json::nlohmann_json)
  target_include_directories(test_${mod} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/libsmplcap/src)
  target_compile_definitions(test_${mod} PRIVATE
    SMPLCAP_SHARED_DATA="${SMPLCAP_SHARED_DATA}"
    SMPLCAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp_${mod}")
  if(SMPLCAP_USE_PCH)
    target_precompile_headers(test_${mod} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test_pch.h)
  endif()
  gtest_discover_tests(test_${mod} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${mod})
endfunction()

foreach(mod IN LISTS SMPLCAP_MODULES)
  smplcap_add_test_module(${mod})
endforeach()

# Downstream use: configure, build and run a tiny project that does find_package(smplcap) against
# an install of this build tree.
if(SMPLCAP_INSTALL)
  add_test(NAME consumer_find_package
    COMMAND ${CMAKE_COMMAND}
      -DSMPLCAP_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_SRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
  set_tests_properties(consumer_find_package PROPERTIES LABELS consumer TIMEOUT 900)
endif()

if(SMPLCAP_BUILD_PYTHON)
  # SMPLCAP_BIN: the folder of the `smplcap` CLI (the CLI tests skip without it).
  if(TARGET smplcap_cli)
    set(_smplcap_bin $<TARGET_FILE_DIR:smplcap_cli>)
  else()
    set(_smplcap_bin ${PROJECT_BINARY_DIR}/bin)
  endif()
  add_test(NAME pytest
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
            SMPLCAP_SHARED_DATA=${SMPLCAP_SHARED_DATA} SMPLCAP_BIN=${_smplcap_bin}
            /usr/bin/python3 -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(pytest PROPERTIES LABELS python TIMEOUT 1800)
endif()
