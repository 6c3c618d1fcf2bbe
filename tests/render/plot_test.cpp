// SPDX-License-Identifier: BSD-3-Clause
// render/plot.h: the plots are RGB (the first curve's colour is the palette's (20, 90, 200) RGB,
// OpenCV's (200, 90, 20) BGR), curves with their own x share one panel, log scale leaves
// non-positive values out, an empty plot says "no data" instead of failing, and stacked panels
// each hold their own curve.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <array>
#include <cmath>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/render/plot.h"

using namespace smplcap;

namespace {
// Pixels of exactly this RGB colour in rows [r0, r1) of `img` [H, W, 3].
int64_t count_colour(const at::Tensor& img, std::array<int, 3> rgb, int64_t r0 = 0, int64_t r1 = -1) {
  const at::Tensor band = img.narrow(0, r0, (r1 < 0 ? img.size(0) : r1) - r0).to(torch::kInt);
  at::Tensor m = torch::ones({band.size(0), band.size(1)}, torch::kBool);
  for (int c = 0; c < 3; ++c) m = m.logical_and(band.select(2, c) == rgb[c]);
  return m.sum().item<int64_t>();
}
constexpr std::array<int, 3> kFirst{20, 90, 200}, kSecond{220, 30, 30};
}  // namespace

TEST(Plot, CurvesAreRgb) {
  const at::Tensor x = torch::linspace(0, 1, 50, torch::kDouble);
  const at::Tensor img = render::plot_curves(x, {x * x}, {"x^2"});
  ASSERT_EQ(img.sizes(), (std::vector<int64_t>{540, 960, 3}));
  EXPECT_GT(count_colour(img, kFirst), 50);
  EXPECT_EQ(count_colour(img, {200, 90, 20}), 0) << "BGR colours leaked out";
}

TEST(Plot, SeriesWithTheirOwnXAndLogScale) {
  render::Series loss{"loss", {}, {}}, val{"val", {0, 50, 100}, {3.0, 2.0, 1.0}};
  for (int i = 0; i <= 100; ++i) {
    loss.x.push_back(i);
    loss.y.push_back(i == 10 ? -1.0 : std::exp(-0.03 * i));  // one non-positive value: left out on a log axis
  }
  const at::Tensor img = render::plot_series({loss, val}, render::PlotOptions().width(900).height(540).log_y(true));
  ASSERT_EQ(img.sizes(), (std::vector<int64_t>{540, 900, 3}));
  EXPECT_GT(count_colour(img, kFirst), 100);
  EXPECT_GT(count_colour(img, kSecond), 50);
  // Nothing drawable (an empty log, or only non-positive values on a log axis): a "no data" panel.
  const at::Tensor none = render::plot_series({}, render::PlotOptions().log_y(true));
  const at::Tensor zeros = render::plot_series({{"z", {0, 1}, {0.0, 0.0}}}, render::PlotOptions().log_y(true));
  EXPECT_EQ(count_colour(none, kFirst), 0);
  EXPECT_EQ(count_colour(zeros, kFirst), 0);
  EXPECT_TRUE(torch::equal(none, zeros));
  EXPECT_THROW(render::plot_series({{"bad", {0, 1}, {1.0}}}), ConfigError);
  // plot_curves keeps refusing a plot with nothing finite.
  EXPECT_THROW(render::plot_curves(torch::arange(3.0), {torch::full({3}, std::nan(""))}, {"nan"}), ConfigError);
}

TEST(Plot, StackedPanelsHoldTheirOwnCurve) {
  const at::Tensor x = torch::arange(60, torch::kDouble);
  // The middle curve is all zero: on a log axis its panel has no data.
  const at::Tensor img = render::plot_stacked(x, {torch::exp(-0.1 * x), torch::zeros({60}, torch::kDouble), x + 1},
                                              {"a", "b: all zero", "c"},
                                              render::PlotOptions().width(900).height(480).log_y(true).marks({19.5, 39.5}));
  ASSERT_EQ(img.sizes(), (std::vector<int64_t>{480, 900, 3}));
  EXPECT_GT(count_colour(img, kFirst, 0, 160), 50);
  EXPECT_EQ(count_colour(img, kFirst, 160, 320), 0);
  EXPECT_GT(count_colour(img, kFirst, 320, 480), 50);
  EXPECT_GT(count_colour(img, {230, 200, 200}, 0, 160), 20) << "window marks";
  EXPECT_THROW(render::plot_stacked(x, {x}, {"a", "b"}), ConfigError);
}
