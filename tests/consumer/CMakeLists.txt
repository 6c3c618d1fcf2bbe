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
