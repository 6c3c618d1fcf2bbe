// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/video/plots.h"

#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/image_cv.h"
#include "smplcap/core/error.h"

namespace smplcap::video {

void write_loss_plot(const std::string& path, const std::map<std::string, at::Tensor>& curves, int width,
                     int panel_height) {
  SMPLCAP_CHECK(!curves.empty(), ConfigError, path, ": no loss curves to plot");
  const int H = panel_height * int(curves.size());
  cv::Mat img(H, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 70, right = 15, top = 22, bottom = 18;
  int row = 0;
  for (const auto& [name, t] : curves) {
    const int y0 = row * panel_height;
    ++row;
    if (!t.defined() || t.numel() == 0) continue;
    auto c = t.to(torch::kDouble).contiguous();
    const int64_t per = c.dim() == 2 ? c.size(1) : c.numel();
    auto v = c.reshape({-1});
    const int64_t n = v.numel();
    auto a = v.accessor<double, 1>();
    double lo = INFINITY, hi = -INFINITY;
    for (int64_t i = 0; i < n; ++i)
      if (std::isfinite(a[i]) && a[i] > 0) lo = std::min(lo, a[i]), hi = std::max(hi, a[i]);
    const int pw = width - left - right, ph = panel_height - top - bottom;
    cv::rectangle(img, {left, y0 + top}, {left + pw, y0 + top + ph}, cv::Scalar(180, 180, 180));
    char label[160];
    if (!std::isfinite(lo)) {
      std::snprintf(label, sizeof label, "%s: all zero", name.c_str());
      cv::putText(img, label, {left + 5, y0 + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      continue;
    }
    double llo = std::log10(lo), lhi = std::log10(hi);
    if (lhi - llo < 1e-9) llo -= 0.5, lhi += 0.5;
    std::snprintf(label, sizeof label, "%s (log scale, %.3g .. %.3g; first %.4g, last %.4g)", name.c_str(), lo, hi,
                  a[0], a[n - 1]);
    cv::putText(img, label, {left + 5, y0 + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    std::snprintf(label, sizeof label, "%.2g", hi);
    cv::putText(img, label, {4, y0 + top + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    std::snprintf(label, sizeof label, "%.2g", lo);
    cv::putText(img, label, {4, y0 + top + ph}, cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    std::vector<cv::Point> pts;
    for (int64_t i = 0; i < n; ++i) {
      if (!(std::isfinite(a[i]) && a[i] > 0)) continue;
      const double fx = n > 1 ? double(i) / double(n - 1) : 0.5;
      const double fy = (std::log10(a[i]) - llo) / (lhi - llo);
      pts.emplace_back(left + int(fx * pw), y0 + top + ph - int(fy * ph));
    }
    for (int64_t w = per; w < n; w += per) {  // window boundaries
      const int x = left + int(double(w) / double(std::max<int64_t>(1, n - 1)) * pw);
      cv::line(img, {x, y0 + top}, {x, y0 + top + ph}, cv::Scalar(220, 200, 200));
    }
    cv::polylines(img, pts, false, cv::Scalar(180, 80, 20), 2, cv::LINE_AA);
  }
  io::detail::write_image_mat(path, img);
}

}  // namespace smplcap::video
