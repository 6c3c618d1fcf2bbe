// SPDX-License-Identifier: BSD-3-Clause
// Quality without ground truth (issue 28): eval::jitter, foot_sliding_mm and below_floor_fraction
// against closed forms.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>

#include "smplcap/core/error.h"
#include "smplcap/eval/quality.h"

using namespace smplcap;

TEST(Quality, JitterIsTheThirdDifferenceInMetresPerSecondCubed) {
  // x(t) = a·t³ (t in s) has the third derivative 6a everywhere; sampled at fps its third
  // difference is exactly 6a / fps³, so the jitter is 6a m/s³ on every joint and axis direction.
  const double fps = 25, a = 0.7;
  const auto t = torch::arange(12, torch::kDouble) / fps;
  at::Tensor j = torch::zeros({12, 2, 3}, torch::kDouble);
  j.select(2, 0).copy_((a * t.pow(3)).unsqueeze(1).expand({12, 2}));
  EXPECT_NEAR(eval::jitter(j, fps), 6 * a, 1e-6);
  // A quadratic path has none; a constant-velocity one neither.
  j.select(2, 0).copy_((3.0 * t.pow(2) + t).unsqueeze(1).expand({12, 2}));
  EXPECT_NEAR(eval::jitter(j, fps), 0.0, 1e-6);
  // An alternating ±e jitter: Δ³ of (−1)^t·e is 8e in norm.
  j.zero_();
  j.select(2, 1).copy_((0.001 * (1 - 2 * (torch::arange(12, torch::kDouble).remainder(2)))).unsqueeze(1).expand({12, 2}));
  EXPECT_NEAR(eval::jitter(j, fps), 0.008 * fps * fps * fps, 1e-6);
  EXPECT_TRUE(std::isnan(eval::jitter(torch::zeros({3, 2, 3}), fps)));
  EXPECT_THROW(eval::jitter(torch::zeros({5, 2}), fps), ConfigError);
  EXPECT_THROW(eval::jitter(torch::zeros({5, 2, 3}), 0), ConfigError);
}

TEST(Quality, FootSlidingCountsHorizontalStepsInContactOnly) {
  // Foot 0 slides 3 mm/frame along x and bobs 10 mm/frame vertically, in contact in frames 0..4;
  // foot 1 moves 50 mm/frame but is never in contact.
  const int64_t T = 8;
  at::Tensor feet = torch::zeros({T, 2, 3}, torch::kDouble);
  const auto f = torch::arange(T, torch::kDouble);
  feet.select(1, 0).select(1, 0).copy_(0.003 * f);
  feet.select(1, 0).select(1, 1).copy_(0.01 * f.remainder(2));
  feet.select(1, 1).select(1, 2).copy_(0.05 * f);
  at::Tensor c = torch::zeros({T, 2}, torch::kLong);
  c.select(1, 0).narrow(0, 0, 5).fill_(1);
  EXPECT_NEAR(eval::foot_sliding_mm(feet, c), 3.0, 1e-9);  // 4 steps of 3 mm (the vertical removed)
  // Another up: z up, so the slide along x and the bob along y are both horizontal.
  EXPECT_NEAR(eval::foot_sliding_mm(feet, c, torch::tensor({0.0, 0.0, 2.0})), std::hypot(3.0, 10.0), 1e-9);
  EXPECT_TRUE(std::isnan(eval::foot_sliding_mm(feet, torch::zeros({T, 2}))));
  EXPECT_THROW(eval::foot_sliding_mm(feet, torch::zeros({T, 3})), ConfigError);
}

TEST(Quality, BelowFloorFractionCountsFramesWithAFootBelowTheTolerance) {
  at::Tensor h = torch::zeros({10, 2}, torch::kDouble);
  h[2][0] = -0.05;  // below
  h[5][1] = -0.03;  // below
  h[5][0] = -0.10;  // the same frame: counts once
  h[7][1] = -0.015;  // within the 2 cm tolerance
  EXPECT_NEAR(eval::below_floor_fraction(h), 0.2, 1e-12);
  EXPECT_NEAR(eval::below_floor_fraction(h, eval::QualityOptions().below_floor_m(0.01)), 0.3, 1e-12);
  EXPECT_TRUE(std::isnan(eval::below_floor_fraction(torch::zeros({0, 2}))));
}
