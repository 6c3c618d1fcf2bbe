# SPDX-License-Identifier: BSD-3-Clause
find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per folder: tests/<module>/*_test.cpp → test_<module> (a new folder needs no edit here).
# Sample files: tests/samples (shipped; SOURCES.md there gives origin, commit and licence of each).
# Files whose licence keeps them out of the project are looked for in SMPLCAP_EXTERNAL_DATA
# (default: ../shared/data beside the checkout); the tests that need them skip when it lacks them.
set(SMPLCAP_SAMPLES "${CMAKE_CURRENT_SOURCE_DIR}/samples")
if(DEFINED ENV{SMPLCAP_EXTERNAL_DATA})
  set(_ext_default "$ENV{SMPLCAP_EXTERNAL_DATA}")
else()
  get_filename_component(_ext_default "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
endif()
set(SMPLCAP_EXTERNAL_DATA "${_ext_default}" CACHE PATH "Folder with sample files that are not shipped (LSP, OpenPose)")
# test_main.cpp once for every test executable, without a precompiled header (it needs only gtest
# and core/fs.h): compiled in each of the 16 executables with their PCH it cost 63 CPU s.
add_library(smplcap_test_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp)
target_link_libraries(smplcap_test_main PRIVATE smplcap::smplcap GTest::gtest)
target_compile_options(smplcap_test_main PRIVATE -O0)
function(smplcap_add_test_module mod)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${mod}/*_test.cpp)
  if(NOT _src)
    return()
  endif()
  add_executable(test_${mod} ${_src} $<TARGET_OBJECTS:smplcap_test_main>)
  target_link_libraries(test_${mod} PRIVATE smplcap::smplcap GTest::gtest
                        opencv_core opencv_imgproc opencv_imgcodecs hdf5::hdf5 nlohmann_json::nlohmann_json)
  target_include_directories(test_${mod} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/libsmplcap/src)
  # The tests' own code is glue around the library (built optimised, where the work runs): compile
  # it without optimisation, which costs less build time than -O3 (see docs/build.md).
  target_compile_options(test_${mod} PRIVATE -O0)
  if(SMPLCAP_UNITY)
    # A module's test files in unity batches (docs/build.md); test_main's object is not a source.
    set_target_properties(test_${mod} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
  endif()
  # SMPLCAP_CLI: the `smplcap` program, for the tests that run it as a process (crash tests).
  if(TARGET smplcap_cli)
    set(_cli "$<TARGET_FILE:smplcap_cli>")
    add_dependencies(test_${mod} smplcap_cli)
  else()
    set(_cli "")
  endif()
  target_compile_definitions(test_${mod} PRIVATE
    SMPLCAP_SAMPLES="${SMPLCAP_SAMPLES}"
    SMPLCAP_EXTERNAL_DATA="${SMPLCAP_EXTERNAL_DATA}"
    SMPLCAP_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    SMPLCAP_CLI="${_cli}")
  if(SMPLCAP_USE_PCH)
    # Two precompiled headers for all the test executables (docs/build.md): gtest with
    # <torch/types.h> (test_pch.h), or with <torch/torch.h> (test_pch_torch.h) for a module where a
    # test includes <torch/torch.h> (nn, optim, serialize). The first module of each kind builds
    # it, the others reuse it (each PCH of torch costs tens of CPU seconds).
    set(_kind light)
    foreach(f IN LISTS _src)
      file(STRINGS ${f} _full REGEX "^#include <torch/torch.h>")
      if(_full)
        set(_kind torch)
      endif()
    endforeach()
    get_property(_owner GLOBAL PROPERTY SMPLCAP_TEST_PCH_OWNER_${_kind})
    target_compile_options(test_${mod} PRIVATE -Winvalid-pch)
    if(_owner)
      target_precompile_headers(test_${mod} REUSE_FROM ${_owner})
    elseif(_kind STREQUAL "torch")
      target_precompile_headers(test_${mod} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test_pch_torch.h)
      set_property(GLOBAL PROPERTY SMPLCAP_TEST_PCH_OWNER_${_kind} test_${mod})
    else()
      target_precompile_headers(test_${mod} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test_pch.h)
      set_property(GLOBAL PROPERTY SMPLCAP_TEST_PCH_OWNER_${_kind} test_${mod})
    endif()
  endif()
  # One libtorch thread per test (OMP_NUM_THREADS, which set_num_threads(0) honours): ctest runs
  # a test per core, and two tests each spinning up a thread per core ran up to 10x slower.
  gtest_discover_tests(test_${mod} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${mod} ENVIRONMENT OMP_NUM_THREADS=1)
endfunction()

file(GLOB _test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_d IN LISTS _test_dirs)
  if(IS_DIRECTORY ${_d})
    get_filename_component(_mod ${_d} NAME)
    smplcap_add_test_module(${_mod})
  endif()
endforeach()

# docs/architecture.md's module-dependency block matches the #includes (tools/module_deps.py --write).
add_test(NAME module_deps_current
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/module_deps.py --check ${PROJECT_SOURCE_DIR}/docs/architecture.md)
set_tests_properties(module_deps_current PROPERTIES LABELS docs)

# Downstream use: configure, build and run a tiny project that does find_package(smplcap) against
# an install of this build tree.
if(SMPLCAP_INSTALL)
  add_test(NAME consumer_find_package
    COMMAND ${CMAKE_COMMAND}
      -DSMPLCAP_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_SRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work -DPYTHON=/usr/bin/python3
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
  # COST: ~30 s, started among the first so that it does not run alone at the end.
  set_tests_properties(consumer_find_package PROPERTIES LABELS consumer TIMEOUT 900 COST 500)
  # The installed CLI and Python package run from a scratch prefix (RPATHs, the package folder;
  # docs/install.md). COST: ~3 s.
  if(SMPLCAP_BUILD_PYTHON AND SMPLCAP_BUILD_APPS)
    add_test(NAME install_prefix
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/consumer/install_prefix.py ${PROJECT_BINARY_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/install_prefix_work ${SMPLCAP_INSTALL_PYTHONDIR} ${CMAKE_INSTALL_PREFIX})
    set_tests_properties(install_prefix PROPERTIES LABELS consumer TIMEOUT 300)
  endif()
endif()

if(SMPLCAP_BUILD_PYTHON)
  # SMPLCAP_BIN: the folder of the `smplcap` CLI (the CLI tests skip without it).
  if(TARGET smplcap_cli)
    set(_smplcap_bin $<TARGET_FILE_DIR:smplcap_cli>)
  else()
    set(_smplcap_bin ${PROJECT_BINARY_DIR}/bin)
  endif()
  add_test(NAME pytest
    COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=1 PYTHONPATH=${PROJECT_BINARY_DIR}/python
            SMPLCAP_SAMPLES=${SMPLCAP_SAMPLES} SMPLCAP_EXTERNAL_DATA=${SMPLCAP_EXTERNAL_DATA} SMPLCAP_BIN=${_smplcap_bin}
            /usr/bin/python3 -m pytest -q -rs --durations=25 -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests
            --ignore=${PROJECT_SOURCE_DIR}/python/tests/test_demo.py
            --ignore=${PROJECT_SOURCE_DIR}/python/tests/test_reproduce.py -k "not docs/demo.md")
  # COST: ctest starts the long tests first (a fresh build has no timing history), so they run beside
  # the short ones instead of after them: demo_quick (it trains the cached generator), then
  # reproduce_quick as soon as the lock frees, each beside pytest.
  set_tests_properties(pytest PROPERTIES LABELS python TIMEOUT 1800 COST 900)
  # `smplcap demo --quick` and `smplcap reproduce --quick` (python/tests/test_demo.py,
  # test_reproduce.py) on their own, so ctest runs them beside the rest. Both use the demo's cached
  # 60-step generator: the lock runs them one after the other, so the first trains it and the
  # second reuses it (never two writers in one cache).
  add_test(NAME demo_quick
    COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=1 PYTHONPATH=${PROJECT_BINARY_DIR}/python SMPLCAP_BIN=${_smplcap_bin}
            /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests/test_demo.py)
  add_test(NAME reproduce_quick
    COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=1 PYTHONPATH=${PROJECT_BINARY_DIR}/python SMPLCAP_BIN=${_smplcap_bin}
            /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests/test_reproduce.py)
  # docs/demo.md's Python block (the full demo, smplcap.demo.run_demo) through test_docs.py: also a
  # user of the cached generator, so after demo_quick (inside pytest it trained a second one).
  add_test(NAME docs_demo
    COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=1 PYTHONPATH=${PROJECT_BINARY_DIR}/python SMPLCAP_BIN=${_smplcap_bin}
            /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests/test_docs.py
            -k "docs/demo.md")
  set_tests_properties(demo_quick reproduce_quick docs_demo PROPERTIES LABELS python TIMEOUT 1200 RESOURCE_LOCK demo_cache)
  set_tests_properties(demo_quick PROPERTIES COST 800)
  set_tests_properties(reproduce_quick PROPERTIES COST 700 DEPENDS demo_quick)
  set_tests_properties(docs_demo PROPERTIES COST 600 DEPENDS demo_quick)
endif()

# The suite tests itself (tests/mutants/run_mutants.py, issue 33): deliberately broken programs
# (a CLI writing in place, one leaving partial outputs, a refiner that only smooths, a checkpoint
# loader dropping the optimisers' state, write_atomically without its temporary file), each run
# against the test it exists for, which must fail; the entry fails if a mutant survives. The two
# C++ mutants are LD_PRELOADed into test_nets / test_core (they interpose on libsmplcap.so).
if(SMPLCAP_BUILD_PYTHON AND TARGET smplcap_cli AND TARGET test_nets AND TARGET test_core AND SMPLCAP_SHARED)
  foreach(_m drop_optimiser_state in_place_write_atomically)
    add_library(smplcap_mutant_${_m} MODULE ${CMAKE_CURRENT_SOURCE_DIR}/mutants/${_m}.cpp)
    target_link_libraries(smplcap_mutant_${_m} PRIVATE smplcap::smplcap ${CMAKE_DL_LIBS})
    target_compile_options(smplcap_mutant_${_m} PRIVATE -O0)
    set_target_properties(smplcap_mutant_${_m} PROPERTIES UNITY_BUILD OFF)
  endforeach()
  add_test(NAME mutants
    COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=1
            /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mutants/run_mutants.py
            --cli $<TARGET_FILE:smplcap_cli> --pythonpath ${PROJECT_BINARY_DIR}/python
            --test-nets $<TARGET_FILE:test_nets> --test-core $<TARGET_FILE:test_core>
            --drop-optimiser-state $<TARGET_FILE:smplcap_mutant_drop_optimiser_state>
            --in-place-write-atomically $<TARGET_FILE:smplcap_mutant_in_place_write_atomically>)
  set_tests_properties(mutants PROPERTIES LABELS python TIMEOUT 600)
endif()
