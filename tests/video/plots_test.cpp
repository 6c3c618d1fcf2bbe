// SPDX-License-Identifier: BSD-3-Clause
// video::write_loss_plot on render's stacked plot: one panel per loss term (its own band of the
// picture), windows concatenated, an all-zero term named as such.
#include "smplcap/video/plots.h"

#include <gtest/gtest.h>
#include <torch/types.h>

#include <map>

#include "smplcap/core/error.h"
#include "smplcap/io/image.h"
#include "test_util.h"

using namespace smplcap;

TEST(LossPlot, OnePanelPerTerm) {
  const std::string dir = smplcap::testing::temp_dir("loss_plot");
  // 3 windows × 40 iterations each; "height" is all zero (no height given).
  const at::Tensor it = torch::arange(40, torch::kDouble);
  std::map<std::string, at::Tensor> curves{{"2d", torch::stack({torch::exp(-0.05 * it) * 10, torch::exp(-0.05 * it) * 8,
                                                                torch::exp(-0.05 * it) * 6})},
                                           {"height", torch::zeros({3, 40}, torch::kDouble)},
                                           {"total", torch::stack({it + 1, it + 2, it + 3})}};
  const std::string png = dir + "/loss_curves.png";
  video::write_loss_plot(png, curves);
  const at::Tensor img = io::read_image(png);
  ASSERT_EQ(img.sizes(), (std::vector<int64_t>{3 * 160, 900, 3}));
  // The curve colour, RGB (20, 90, 200), in the first and third bands, not in the all-zero one.
  auto curve_pixels = [&](int64_t band) {
    const at::Tensor b = img.narrow(0, band * 160, 160).to(torch::kInt);
    return (b.select(2, 0).eq(20) & b.select(2, 1).eq(90) & b.select(2, 2).eq(200)).sum().item<int64_t>();
  };
  EXPECT_GT(curve_pixels(0), 50);
  EXPECT_EQ(curve_pixels(1), 0);
  EXPECT_GT(curve_pixels(2), 50);
  EXPECT_THROW(video::write_loss_plot(dir + "/none.png", {}), ConfigError);
}
