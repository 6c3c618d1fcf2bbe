// SPDX-License-Identifier: BSD-3-Clause
// Precompiled header of the test modules whose tests use tensors only (see tests/CMakeLists.txt).
#pragma once
#include <gtest/gtest.h>
#include <torch/types.h>
