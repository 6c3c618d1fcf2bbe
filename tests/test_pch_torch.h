// SPDX-License-Identifier: BSD-3-Clause
// Precompiled header of the test modules where a test includes <torch/torch.h> (tests/CMakeLists.txt).
#pragma once
#include <gtest/gtest.h>
#include <torch/torch.h>
