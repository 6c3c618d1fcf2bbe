// SPDX-License-Identifier: BSD-3-Clause
#include "train/curves.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <limits>

#include "smplcap/core/fs.h"

namespace smplcap::train::detail {

namespace {
std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}
}  // namespace

void write_curves_png(const std::string& path, const std::string& title, const std::vector<Series>& series,
                      bool log_y, int width, int height) {
  const double inf = std::numeric_limits<double>::infinity();
  double x0 = inf, x1 = -inf, y0 = inf, y1 = -inf;
  const auto tr = [log_y](double v) { return log_y ? (v > 0 ? std::log10(v) : std::nan("")) : v; };
  for (const auto& s : series)
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double y = tr(s.y[i]);
      if (!std::isfinite(y) || !std::isfinite(s.x[i])) continue;
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int L = 80, R = 200, T = 40, B = 50;
  const int pw = width - L - R, ph = height - T - B;
  cv::putText(img, title, {L, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  cv::rectangle(img, {L, T}, {L + pw, T + ph}, {0, 0, 0}, 1);
  if (std::isfinite(x0)) {
    if (x1 <= x0) x1 = x0 + 1;
    if (y1 <= y0) y1 = y0 + (log_y ? 0.1 : std::max(1e-9, std::abs(y0) * 0.1));
    const auto px = [&](double x) { return L + static_cast<int>(std::lround((x - x0) / (x1 - x0) * pw)); };
    const auto py = [&](double y) { return T + ph - static_cast<int>(std::lround((y - y0) / (y1 - y0) * ph)); };
    for (int k = 0; k <= 4; ++k) {
      const double yv = y0 + (y1 - y0) * k / 4.0, xv = x0 + (x1 - x0) * k / 4.0;
      cv::line(img, {L, py(yv)}, {L + pw, py(yv)}, {225, 225, 225}, 1);
      cv::putText(img, fmt(log_y ? std::pow(10.0, yv) : yv), {4, py(yv) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0},
                  1, cv::LINE_AA);
      cv::putText(img, fmt(xv), {px(xv) - 15, T + ph + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
    }
    cv::putText(img, "step", {L + pw / 2 - 15, height - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    static const cv::Scalar colours[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},
                                         {189, 103, 148}, {75, 86, 140}, {194, 119, 227}, {127, 127, 127}};
    int legend = 0;
    for (size_t k = 0; k < series.size(); ++k) {
      const auto& s = series[k];
      const cv::Scalar c = colours[k % 8];
      std::vector<cv::Point> pts;
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        const double y = tr(s.y[i]);
        if (std::isfinite(y)) pts.emplace_back(px(s.x[i]), py(y));
      }
      if (pts.empty()) continue;
      if (pts.size() == 1) cv::circle(img, pts[0], 3, c, cv::FILLED);
      else cv::polylines(img, pts, false, c, 1, cv::LINE_AA);
      const int ly = T + 15 + 20 * legend++;
      cv::line(img, {L + pw + 10, ly - 4}, {L + pw + 30, ly - 4}, c, 2);
      cv::putText(img, s.name, {L + pw + 35, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.42, {0, 0, 0}, 1, cv::LINE_AA);
    }
  } else {
    cv::putText(img, "no data yet", {L + 20, T + 40}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  }
  std::vector<uchar> bytes;
  cv::imencode(".png", img, bytes);
  write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace smplcap::train::detail
