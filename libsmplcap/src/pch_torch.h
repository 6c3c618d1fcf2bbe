// SPDX-License-Identifier: BSD-3-Clause
// Precompiled header for the library's units that include <torch/torch.h> (libtorch's nn, optim and
// serialize API: nets, train, the demo, the video refiner); never installed. See pch.h.
#pragma once
#include <torch/torch.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>
