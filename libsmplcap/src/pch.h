// SPDX-License-Identifier: BSD-3-Clause
// Precompiled header for the library's own translation units (never installed): libtorch's headers
// dominate compile time, so they are parsed once per build.
#pragma once
#include <torch/torch.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>
