// SPDX-License-Identifier: BSD-3-Clause
// Line plots of training curves as PNG (OpenCV drawing), private to the trainer.
#pragma once

#include <string>
#include <vector>

namespace smplcap::train::detail {

struct Series {
  std::string name;
  std::vector<double> x, y;
};

/// Draws every series (x: step) into one chart and writes it atomically as PNG. `log_y` plots
/// log10(y) (non-positive values are skipped). Series with no finite point are left out.
void write_curves_png(const std::string& path, const std::string& title, const std::vector<Series>& series,
                      bool log_y, int width = 900, int height = 540);

}  // namespace smplcap::train::detail
