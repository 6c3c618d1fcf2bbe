# SPDX-License-Identifier: BSD-3-Clause
# A downstream project: uses an installed smplcap through find_package, exactly as a user would.
cmake_minimum_required(VERSION 3.18)
project(smplcap_consumer LANGUAGES CXX)
find_package(smplcap 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE smplcap::smplcap)
# The Eigen face (smplcap/eigen/eigen.h): an app whose code includes no torch header.
add_executable(consumer_eigen main_eigen.cpp)
target_link_libraries(consumer_eigen PRIVATE smplcap::smplcap)
# Every ```cpp block of README.md and docs/*.md (tests/consumer/docs_cpp.py writes them as one unit),
# checked against the installed package: compiled only (-fsyntax-only), the blocks name files the
# test does not have.
if(DOCS_CPP)
  add_library(docs_cpp OBJECT ${DOCS_CPP})
  target_link_libraries(docs_cpp PRIVATE smplcap::smplcap)
  target_compile_options(docs_cpp PRIVATE -fsyntax-only -pedantic-errors)
  set_target_properties(docs_cpp PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
endif()
