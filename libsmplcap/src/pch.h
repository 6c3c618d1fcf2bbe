// SPDX-License-Identifier: BSD-3-Clause
// Precompiled header for the library's units that use tensors only (never installed): libtorch's
// headers dominate compile time, so they are parsed once per build. <torch/types.h> (ATen and the
// torch:: names for it), not <torch/torch.h>: a unit loads the whole PCH, and this one is 320 MB
// against 570 MB (docs/build.md). Units that need nn/optim/serialize use pch_torch.h.
#pragma once
#include <torch/types.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>
