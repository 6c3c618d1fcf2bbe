// SPDX-License-Identifier: BSD-3-Clause
// Private helpers shared by the dataset readers and writers (not installed).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <vector>

#include "smplcap/data/annotations.h"

namespace smplcap::data::detail {

/// `path` itself when it is a file; otherwise the first of `candidates` (relative to the folder)
/// that exists. IoError listing what was tried.
std::string resolve_file(const std::string& path, const std::vector<std::string>& candidates, const char* what);

/// Fills center/scale from the keypoint box where the reader had none (scale == 0): centre of the
/// visible keypoints' box, scale = 1.2·max(w,h)/200 (SPIN); then applies ReaderOptions (image
/// checks, dropping bad samples, logging how many were skipped). Returns the final set.
Annotations finish(Annotations ann, const ReaderOptions& options);

}  // namespace smplcap::data::detail
