// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/video/plots.h"

#include <torch/types.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/io/image.h"
#include "smplcap/render/plot.h"

namespace smplcap::video {

void write_loss_plot(const std::string& path, const std::map<std::string, at::Tensor>& curves, int width,
                     int panel_height) {
  SMPLCAP_CHECK(!curves.empty(), ConfigError, path, ": no loss curves to plot");
  // Every term over the iterations of all windows, concatenated; the windows' boundaries marked.
  int64_t n = 0, per = 0;
  for (const auto& [name, t] : curves)
    if (t.defined() && t.numel() > 0) {
      n = std::max<int64_t>(n, t.numel());
      per = t.dim() == 2 ? t.size(1) : t.numel();
    }
  SMPLCAP_CHECK(n > 0, ConfigError, path, ": the loss curves are empty");
  std::vector<at::Tensor> ys;
  std::vector<std::string> titles;
  for (const auto& [name, t] : curves) {
    at::Tensor v = torch::full({n}, std::nan(""), torch::kDouble);
    if (t.defined() && t.numel() > 0) v.narrow(0, 0, t.numel()).copy_(t.to(torch::kDouble).reshape({-1}));
    const at::Tensor pos = v.masked_select(v > 0);
    char title[200];
    if (pos.numel() == 0) {
      std::snprintf(title, sizeof title, "%s: all zero", name.c_str());
    } else {
      std::snprintf(title, sizeof title, "%s (log scale, %.3g .. %.3g; first %.4g, last %.4g)", name.c_str(),
                    pos.min().item<double>(), pos.max().item<double>(), v[0].item<double>(),
                    v[std::min<int64_t>(n, t.defined() ? t.numel() : n) - 1].item<double>());
    }
    ys.push_back(v);
    titles.emplace_back(title);
  }
  std::vector<double> marks;
  for (int64_t w = per; per > 0 && w < n; w += per) marks.push_back(static_cast<double>(w) - 0.5);
  const auto o = render::PlotOptions()
                     .width(width)
                     .height(panel_height * static_cast<int>(curves.size()))
                     .xlabel("iteration (windows concatenated)")
                     .log_y(true)
                     .marks(marks);
  io::write_image(path, render::plot_stacked(torch::arange(n, torch::kDouble), ys, titles, o));
}

}  // namespace smplcap::video
