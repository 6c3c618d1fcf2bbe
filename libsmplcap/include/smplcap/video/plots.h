// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Loss curves of a refinement as a PNG: one panel per term (log-scaled value over the
/// iterations; windows concatenated, boundaries marked).
#pragma once

#include <ATen/core/Tensor.h>

#include <map>
#include <string>

namespace smplcap::video {

/// `curves`: term name → [windows, iterations] (or [iterations]). Writes `path` atomically.
void write_loss_plot(const std::string& path, const std::map<std::string, at::Tensor>& curves,
                     int width = 900, int panel_height = 160);

}  // namespace smplcap::video
