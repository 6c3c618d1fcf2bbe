// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/render/plot.h"

#include <opencv2/imgproc.hpp>
#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "smplcap/core/error.h"

namespace smplcap::render {

namespace {
const cv::Scalar kColors[] = {{200, 90, 20}, {30, 30, 220}, {40, 160, 40}, {160, 40, 160}, {20, 150, 200},
                              {120, 120, 120}, {200, 180, 40}, {90, 60, 200}};

std::vector<double> to_vec(const at::Tensor& t) {
  at::Tensor c = t.to(torch::kDouble).contiguous().view(-1);
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

double nice_step(double range, int ticks) {
  const double raw = range / std::max(1, ticks);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return b;
}

// One panel's curves: each y with its x (xs.size() == 1: one x shared by every y).
struct Curves {
  std::vector<std::vector<double>> xs, ys;
  std::vector<std::string> labels;
  const std::vector<double>& x(size_t k) const { return xs.size() == 1 ? xs[0] : xs[k]; }
};

// Draws one panel into `img` inside rect `r`. log_y: log10 of the y values (non-positive ones left
// out), tick labels in the values; marks: vertical lines at these x. Nothing finite: ConfigError,
// or (allow_empty) the frame with "no data".
void panel(cv::Mat& img, cv::Rect r, Curves c, const std::string& title, const std::string& xlabel,
           const std::string& ylabel, const std::vector<cv::Scalar>& colors, bool zero_based = false, bool log_y = false,
           const std::vector<double>& marks = {}, bool allow_empty = false) {
  if (log_y)
    for (auto& y : c.ys)
      for (double& v : y) v = v > 0 ? std::log10(v) : std::nan("");
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (size_t k = 0; k < c.ys.size(); ++k)
    for (size_t i = 0; i < c.ys[k].size() && i < c.x(k).size(); ++i)
      if (std::isfinite(c.ys[k][i]) && std::isfinite(c.x(k)[i])) {
        x0 = std::min(x0, c.x(k)[i]), x1 = std::max(x1, c.x(k)[i]);
        y0 = std::min(y0, c.ys[k][i]), y1 = std::max(y1, c.ys[k][i]);
      }
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar black(0, 0, 0), grid(225, 225, 225);
  const int left = r.x + 70, right = r.x + r.width - 15, top = r.y + 30, bottom = r.y + r.height - 40;
  if (!(x0 <= x1 && y0 <= y1)) {
    SMPLCAP_CHECK(allow_empty, ConfigError, "plot: nothing finite to plot in \"", title, "\"");
    cv::rectangle(img, {left, top}, {right, bottom}, black, 1);
    cv::putText(img, title, {left, r.y + 20}, font, 0.55, black, 1, cv::LINE_AA);
    cv::putText(img, "no data", {left + 20, top + 30}, font, 0.55, black, 1, cv::LINE_AA);
    return;
  }
  if (zero_based) y0 = std::min(0.0, y0);
  if (x1 - x0 < 1e-12) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y0 -= zero_based && y0 == 0 ? 0 : pad;
  y1 += pad;
  auto px = [&](double v) { return left + (v - x0) / (x1 - x0) * (right - left); };
  auto py = [&](double v) { return bottom - (v - y0) / (y1 - y0) * (bottom - top); };
  // Grid and ticks (log_y: at whole and half decades when they fit, labelled with the values).
  const double xs = nice_step(x1 - x0, 8), ysz = log_y ? std::max(0.5, nice_step(y1 - y0, 5)) : nice_step(y1 - y0, 5);
  for (double v = std::ceil(x0 / xs) * xs; v <= x1 + 1e-9; v += xs) {
    const int p = static_cast<int>(std::lround(px(v)));
    cv::line(img, {p, top}, {p, bottom}, grid, 1);
    cv::putText(img, fmt(v), {p - 10, bottom + 16}, font, 0.4, black, 1, cv::LINE_AA);
  }
  // (y position in the panel's units, label); log_y: the panel's units are log10 of the values.
  std::vector<std::pair<double, std::string>> yticks;
  for (double v = std::ceil(y0 / ysz) * ysz; v <= y1 + 1e-9; v += ysz) {
    char b[32];
    // Whole decades in full ("1000"), half decades to two digits ("3.2").
    if (log_y) std::snprintf(b, sizeof(b), "%.*g", std::abs(v - std::round(v)) < 1e-9 ? 6 : 2, std::pow(10.0, v));
    yticks.emplace_back(v, log_y ? std::string(b) : fmt(v));
  }
  if (log_y && yticks.size() < 2) {
    // Under about a decade no whole or half decade may fall inside: ticks at round values instead
    // (placed at their log10), so the panel always has labels.
    yticks.clear();
    const double lo = std::pow(10.0, y0), hi = std::pow(10.0, y1), st = nice_step(hi - lo, 4);
    for (double v = std::ceil(lo / st) * st; v <= hi * (1 + 1e-12); v += st)
      if (v > 0) yticks.emplace_back(std::log10(v), fmt(v));
  }
  for (const auto& [v, label] : yticks) {
    const int p = static_cast<int>(std::lround(py(v)));
    cv::line(img, {left, p}, {right, p}, grid, 1);
    cv::putText(img, label, {r.x + 5, p + 4}, font, 0.4, black, 1, cv::LINE_AA);
  }
  for (double m : marks)
    if (std::isfinite(m) && m >= x0 && m <= x1) {
      const int p = static_cast<int>(std::lround(px(m)));
      cv::line(img, {p, top}, {p, bottom}, cv::Scalar(200, 200, 230), 1);
    }
  cv::rectangle(img, {left, top}, {right, bottom}, black, 1);
  // The legend ends inside the frame, however long its labels: its left edge is set by the widest.
  int label_w = 0;
  for (const auto& l : c.labels)
    if (!l.empty()) label_w = std::max(label_w, cv::getTextSize(l, font, 0.45, 1, nullptr).width);
  const int legend_x = std::max(left + 5, right - 8 - label_w - 32);
  for (size_t k = 0; k < c.ys.size(); ++k) {
    const std::vector<double>& x = c.x(k);
    std::vector<cv::Point> pts;
    int drawn = 0;
    auto flush = [&]() {
      if (pts.size() >= 2) cv::polylines(img, pts, false, colors[k % colors.size()], 2, cv::LINE_AA);
      else if (pts.size() == 1) cv::circle(img, pts[0], 3, colors[k % colors.size()], cv::FILLED, cv::LINE_AA);
      drawn += static_cast<int>(pts.size());
      pts.clear();
    };
    for (size_t i = 0; i < x.size() && i < c.ys[k].size(); ++i) {
      if (!std::isfinite(c.ys[k][i]) || !std::isfinite(x[i])) {
        flush();
        continue;
      }
      pts.emplace_back(static_cast<int>(std::lround(px(x[i]))), static_cast<int>(std::lround(py(c.ys[k][i]))));
    }
    flush();
    if (k < c.labels.size() && !c.labels[k].empty()) {
      const int ly = top + 16 + 18 * static_cast<int>(k);
      cv::line(img, {legend_x, ly - 4}, {legend_x + 25, ly - 4}, colors[k % colors.size()], 2, cv::LINE_AA);
      cv::putText(img, c.labels[k], {legend_x + 32, ly}, font, 0.45, black, 1, cv::LINE_AA);
    }
  }
  cv::putText(img, title, {left, r.y + 20}, font, 0.55, black, 1, cv::LINE_AA);
  cv::putText(img, xlabel, {(left + right) / 2 - 30, bottom + 34}, font, 0.45, black, 1, cv::LINE_AA);
  if (!ylabel.empty()) cv::putText(img, ylabel, {r.x + 5, top - 8}, font, 0.45, black, 1, cv::LINE_AA);
}

// The plots are drawn in OpenCV's BGR order (kColors, cv::Scalar); they leave RGB, as every image.
at::Tensor to_tensor(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8).clone();
}

std::vector<cv::Scalar> palette() { return std::vector<cv::Scalar>(std::begin(kColors), std::end(kColors)); }

void check_series(const at::Tensor& x, const std::vector<at::Tensor>& ys, const char* what) {
  SMPLCAP_CHECK(x.defined() && x.dim() == 1 && x.size(0) >= 1, ConfigError, what, ": x should be [T]");
  for (const auto& y : ys)
    SMPLCAP_CHECK(y.defined() && y.dim() == 1 && y.size(0) == x.size(0), ConfigError, what,
                  ": every curve should be [T] with T = ", x.size(0), y.defined() ? smplcap::str(", got ", y.sizes()) : "");
}
}  // namespace

at::Tensor plot_curves(const at::Tensor& x, const std::vector<at::Tensor>& ys, const std::vector<std::string>& labels,
                       const PlotOptions& o) {
  check_series(x, ys, "plot_curves");
  SMPLCAP_CHECK(o.width() >= 200 && o.height() >= 150, ConfigError, "plot: size should be at least 200×150");
  cv::Mat img(o.height(), o.width(), CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<std::vector<double>> yv;
  for (const auto& y : ys) yv.push_back(to_vec(y));
  panel(img, {0, 0, o.width(), o.height()}, {{to_vec(x)}, yv, labels}, o.title(), o.xlabel(), o.ylabel(), palette(), false,
        o.log_y(), o.marks());
  return to_tensor(img);
}

at::Tensor plot_comparison(const at::Tensor& x, const at::Tensor& ours, const at::Tensor& reference, const PlotOptions& o) {
  check_series(x, {ours, reference}, "plot_comparison");
  SMPLCAP_CHECK(o.width() >= 200 && o.height() >= 200, ConfigError, "plot: size should be at least 200×200");
  cv::Mat img(o.height(), o.width(), CV_8UC3, cv::Scalar(255, 255, 255));
  const int top_h = o.height() * 3 / 5;
  at::Tensor d = (ours.to(torch::kDouble) - reference.to(torch::kDouble)).abs();
  at::Tensor fin = d.masked_select(torch::isfinite(d));
  SMPLCAP_CHECK(fin.numel() > 0, ConfigError, "plot_comparison: no finite difference");
  panel(img, {0, 0, o.width(), top_h}, {{to_vec(x)}, {to_vec(ours), to_vec(reference)}, {"ours", "reference"}}, o.title(),
        o.xlabel(), o.ylabel(), palette());
  char stats[160];
  std::snprintf(stats, sizeof(stats), "|difference|   max %.2f   mean %.2f   var %.2f", fin.max().item<double>(),
                fin.mean().item<double>(), fin.var(false).item<double>());
  panel(img, {0, top_h, o.width(), o.height() - top_h}, {{to_vec(x)}, {to_vec(d)}, {""}}, stats, o.xlabel(), o.ylabel(),
        {cv::Scalar(40, 160, 40)}, true);
  return to_tensor(img);
}

at::Tensor plot_trajectories(const at::Tensor& t, const at::Tensor& positions, const std::vector<int64_t>& joints,
                             const std::vector<std::string>& names, const PlotOptions& o) {
  SMPLCAP_CHECK(positions.dim() == 3 && positions.size(2) == 3 && t.dim() == 1 && t.size(0) == positions.size(0),
                ConfigError, "plot_trajectories: positions should be [T, J, 3] and t [T], got ", positions.sizes(), " and ",
                t.sizes());
  SMPLCAP_CHECK(o.width() >= 200 && o.height() >= 300, ConfigError, "plot: size should be at least 200×300");
  cv::Mat img(o.height(), o.width(), CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<std::string> labels;
  for (int64_t j : joints) {
    SMPLCAP_CHECK(j >= 0 && j < positions.size(1), ConfigError, "plot_trajectories: joint ", j, " out of range");
    labels.push_back(j < static_cast<int64_t>(names.size()) ? names[static_cast<size_t>(j)] : smplcap::str("joint ", j));
  }
  const int h = o.height() / 3;
  const char* axis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    std::vector<std::vector<double>> ys;
    for (int64_t j : joints) ys.push_back(to_vec(positions.select(1, j).select(1, a)));
    panel(img, {0, a * h, o.width(), h}, {{to_vec(t)}, ys, labels}, smplcap::str(o.title(), o.title().empty() ? "" : ": ", axis[a]),
          o.xlabel(), o.ylabel(), palette());
  }
  return to_tensor(img);
}

at::Tensor plot_series(const std::vector<Series>& series, const PlotOptions& o) {
  SMPLCAP_CHECK(o.width() >= 200 && o.height() >= 150, ConfigError, "plot: size should be at least 200×150");
  Curves c;
  for (const auto& s : series) {
    SMPLCAP_CHECK(s.x.size() == s.y.size(), ConfigError, "plot_series: '", s.label, "' has ", s.x.size(), " x and ",
                  s.y.size(), " y values");
    c.xs.push_back(s.x);
    c.ys.push_back(s.y);
    c.labels.push_back(s.label);
  }
  cv::Mat img(o.height(), o.width(), CV_8UC3, cv::Scalar(255, 255, 255));
  if (c.xs.empty()) c.xs.emplace_back();
  panel(img, {0, 0, o.width(), o.height()}, c, o.title(), o.xlabel(), o.ylabel(), palette(), false, o.log_y(), o.marks(),
        /*allow_empty=*/true);
  return to_tensor(img);
}

at::Tensor plot_stacked(const at::Tensor& x, const std::vector<at::Tensor>& ys, const std::vector<std::string>& titles,
                        const PlotOptions& o) {
  check_series(x, ys, "plot_stacked");
  SMPLCAP_CHECK(!ys.empty() && titles.size() == ys.size(), ConfigError, "plot_stacked: ", ys.size(), " curves but ",
                titles.size(), " titles");
  const int h = o.height() / static_cast<int>(ys.size());
  SMPLCAP_CHECK(o.width() >= 200 && h >= 100, ConfigError, "plot_stacked: panels should be at least 200×100, got ",
                o.width(), "×", h);
  cv::Mat img(o.height(), o.width(), CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t k = 0; k < ys.size(); ++k)
    panel(img, {0, static_cast<int>(k) * h, o.width(), h}, {{to_vec(x)}, {to_vec(ys[k])}, {""}}, titles[k], o.xlabel(),
          o.ylabel(), {kColors[0]}, false, o.log_y(), o.marks(), /*allow_empty=*/true);
  return to_tensor(img);
}

}  // namespace smplcap::render
