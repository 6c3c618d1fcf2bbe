# SPDX-License-Identifier: BSD-3-Clause
# Every third-party dependency is found here, once, so the package config can re-find the same set.
find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(libzip REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(Threads REQUIRED)
# Eigen (headers only): the Eigen face, smplcap/eigen/eigen.h, for apps that do not use torch types.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
