// SPDX-License-Identifier: BSD-3-Clause
// Metrics against closed forms: a known offset, a known similarity transform, points at known
// distances, and a trajectory with a known second difference.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>
#include <limits>

#include "smplcap/core/error.h"
#include "smplcap/eval/metrics.h"
#include "smplcap/geometry/procrustes.h"
#include "smplcap/geometry/rotation.h"

namespace ev = smplcap::eval;

TEST(Eval, MpjpeOfAConstantOffsetIsItsLength) {
  torch::manual_seed(0);
  auto gt = torch::randn({4, 14, 3}, torch::kFloat64);
  auto offset = torch::tensor({0.03, -0.04, 0.12}, torch::kFloat64);  // |offset| = 0.13
  auto e = ev::mpjpe(gt + offset, gt);
  ASSERT_EQ(e.sizes(), (std::vector<int64_t>{4}));
  EXPECT_TRUE(torch::allclose(e, torch::full({4}, 0.13, torch::kFloat64), 1e-12, 1e-12));
  // Root alignment removes a per-sample translation entirely.
  auto aligned = ev::mpjpe(gt + offset, gt, ev::MetricOptions().root_joints(ev::kLspMidHip));
  EXPECT_LT(aligned.abs().max().item<double>(), 1e-12);
  // Unbatched input gives a scalar.
  EXPECT_EQ(ev::mpjpe(gt[0] + offset, gt[0]).dim(), 0);
}

TEST(Eval, MpjpeWithMaskIgnoresMissingJoints) {
  auto gt = torch::zeros({1, 3, 3}, torch::kFloat64);
  auto pred = gt.clone();
  pred[0][0][0] = 1.0;   // error 1 on joint 0
  pred[0][2][1] = 10.0;  // error 10 on joint 2, which is masked out
  auto mask = torch::tensor({{1.0, 1.0, 0.0}}, torch::kFloat64);
  EXPECT_NEAR(ev::mpjpe(pred, gt, ev::MetricOptions().mask(mask)).item<double>(), 0.5, 1e-12);
  EXPECT_NEAR(ev::mpjpe(pred, gt).item<double>(), 11.0 / 3.0, 1e-12);
}

TEST(Eval, PaMpjpeRemovesASimilarityTransform) {
  torch::manual_seed(1);
  auto gt = torch::randn({3, 17, 3}, torch::kFloat64);
  auto R = smplcap::geometry::batch_rodrigues(torch::tensor({{0.3, -1.2, 2.0}, {3.0, 0.1, 0.0}, {0.0, 0.0, 0.5}},
                                                            torch::kFloat64));
  auto s = torch::tensor({0.5, 2.0, 1.3}, torch::kFloat64).view({3, 1, 1});
  auto pred = s * torch::matmul(gt, R.transpose(1, 2)) + torch::tensor({1.0, 2.0, -3.0}, torch::kFloat64);
  EXPECT_LT(ev::pa_mpjpe(pred, gt).max().item<double>(), 1e-9);
  EXPECT_GT(ev::mpjpe(pred, gt).min().item<double>(), 0.1);
}

TEST(Eval, PaMpjpeAgreesWithGeometryProcrustesAndHonoursTheMask) {
  torch::manual_seed(2);
  auto gt = torch::randn({5, 14, 3}, torch::kFloat64);
  auto pred = gt + 0.1 * torch::randn({5, 14, 3}, torch::kFloat64);
  // A second implementation: geometry::procrustes_align (unweighted) then the plain mean distance.
  auto ref = (smplcap::geometry::procrustes_align(pred, gt).aligned - gt).norm(2, -1).mean(1);
  EXPECT_TRUE(torch::allclose(ev::pa_mpjpe(pred, gt), ref, 1e-10, 1e-12));
  // A joint with garbage ground truth, masked out, changes nothing against the fit on the others.
  auto bad = gt.clone();
  bad.select(1, 13).fill_(100.0);
  auto mask = torch::ones({5, 14}, torch::kFloat64);
  mask.select(1, 13).zero_();
  auto sub = ev::pa_mpjpe(pred.slice(1, 0, 13), gt.slice(1, 0, 13));
  EXPECT_TRUE(torch::allclose(ev::pa_mpjpe(pred, bad, ev::MetricOptions().mask(mask)), sub, 1e-10, 1e-12));
}

TEST(Eval, PaMpjpeOfANonFiniteSampleIsNaNAndLeavesTheOthers) {
  // A diverged network (NaN predictions) must not fail the whole batch in the SVD: that sample's
  // error is NaN, like mpjpe's, the others are what they are alone; a NaN at a masked-out joint
  // changes nothing.
  torch::manual_seed(3);
  auto gt = torch::randn({3, 14, 3}, torch::kFloat64);
  auto pred = gt + 0.1 * torch::randn({3, 14, 3}, torch::kFloat64);
  const auto alone = ev::pa_mpjpe(pred, gt);
  auto bad = pred.clone();
  bad[1][4][0] = std::numeric_limits<double>::quiet_NaN();
  bad[2][13][1] = std::numeric_limits<double>::infinity();
  auto mask = torch::ones({3, 14}, torch::kFloat64);
  mask[2][13] = 0;
  const auto e = ev::pa_mpjpe(bad, gt, ev::MetricOptions().mask(mask));
  EXPECT_NEAR(e[0].item<double>(), alone[0].item<double>(), 1e-12);
  EXPECT_TRUE(std::isnan(e[1].item<double>()));
  EXPECT_NEAR(e[2].item<double>(), ev::pa_mpjpe(pred[2].slice(0, 0, 13), gt[2].slice(0, 0, 13)).item<double>(), 1e-10);
  EXPECT_TRUE(std::isnan(ev::mpjpe(bad, gt)[1].item<double>()));
}

TEST(Eval, PckCountsJointsWithinTheHeadFraction) {
  // LSP-14: neck (12) at the origin, head top (13) at (0, 2): head size 2, threshold 0.5 -> 1 px.
  auto gt = torch::zeros({1, 14, 2});
  gt[0][13][1] = 2.0;
  auto pred = gt.clone();
  for (int j = 0; j < 12; ++j) pred[0][j][0] = (j < 6) ? 0.9f : 1.1f;  // 6 within 1 px, 6 outside
  auto p = ev::pck(pred, gt);
  EXPECT_NEAR(p.item<double>(), 8.0 / 14.0, 1e-6);  // joints 12 and 13 are exact
  auto vis = torch::ones({1, 14});
  vis.slice(1, 6, 12).zero_();
  EXPECT_NEAR(ev::pck(pred, gt, vis).item<double>(), 1.0, 1e-6);
  // An explicit reference length: 0.5 * 4 = 2 px covers every joint.
  EXPECT_NEAR(ev::pck(pred, gt, {}, 0.5, torch::full({1}, 4.0)).item<double>(), 1.0, 1e-6);
  EXPECT_THROW(ev::pck(pred.slice(1, 0, 5), gt.slice(1, 0, 5)), smplcap::ConfigError);
}

TEST(Eval, AccelErrorOfAQuadraticIsTwiceItsCoefficient) {
  const int64_t T = 10;
  auto t = torch::arange(T, torch::kFloat64).view({T, 1, 1});
  auto gt = torch::ones({T, 2, 3}, torch::kFloat64) * t * 0.1;  // linear: zero acceleration
  auto c = torch::tensor({0.3, 0.0, 0.4}, torch::kFloat64);      // |c| = 0.5
  auto pred = gt + c * t * t;                                     // second difference 2c
  auto e = ev::accel_error(pred, gt);
  ASSERT_EQ(e.size(0), T - 2);
  EXPECT_TRUE(torch::allclose(e, torch::full({T - 2}, 1.0, torch::kFloat64), 1e-9, 1e-9));
  auto valid = torch::ones({T}, torch::kBool);
  valid[4] = false;  // entries 2, 3, 4 (frames 3, 4, 5) touch frame 4
  auto m = ev::accel_error(pred, gt, valid);
  EXPECT_TRUE(std::isnan(m[2].item<double>()) && std::isnan(m[3].item<double>()) && std::isnan(m[4].item<double>()));
  EXPECT_NEAR(m[5].item<double>(), 1.0, 1e-9);
  EXPECT_NEAR(ev::finite_mean(m), 1.0, 1e-9);
}

TEST(Eval, AccelErrorOverAGapInFrameIndexIsNaN) {
  const int64_t T = 8;
  auto t = torch::arange(T, torch::kFloat64).view({T, 1, 1});
  auto gt = torch::zeros({T, 1, 3}, torch::kFloat64);
  auto pred = gt + torch::tensor({0.0, 0.5, 0.0}, torch::kFloat64) * t * t;  // |2c| = 1
  // Frames 0..3 then 10..13: entries 2 (frames 2, 3, 10) and 3 (3, 10, 11) straddle the gap.
  auto fidx = torch::tensor({0, 1, 2, 3, 10, 11, 12, 13}, torch::kLong);
  auto e = ev::accel_error(pred, gt, {}, fidx);
  for (int64_t k = 0; k < T - 2; ++k) {
    if (k == 2 || k == 3)
      EXPECT_TRUE(std::isnan(e[k].item<double>())) << k;
    else
      EXPECT_NEAR(e[k].item<double>(), 1.0, 1e-9) << k;
  }
  EXPECT_THROW(ev::accel_error(pred, gt, {}, fidx.narrow(0, 0, 5)), smplcap::ConfigError);
}

TEST(Eval, InteriorAngleIsTheClosedFormAngle) {
  // A right angle, a straight path, 60° in 3D and a zero-length segment.
  auto a = torch::tensor({{1.0, 0.0, 0.0}, {-2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}}, torch::kFloat64);
  auto b = torch::zeros({4, 3}, torch::kFloat64);
  auto c = torch::tensor({{0.0, 3.0, 0.0}, {5.0, 0.0, 0.0}, {0.5, 0.0, std::sqrt(0.75)}, {1.0, 1.0, 1.0}},
                         torch::kFloat64);
  auto deg = ev::interior_angle_deg(a + 7, b + 7, c + 7);  // translation does not matter
  EXPECT_NEAR(deg[0].item<double>(), 90.0, 1e-9);
  EXPECT_NEAR(deg[1].item<double>(), 180.0, 1e-6);
  EXPECT_NEAR(deg[2].item<double>(), 60.0, 1e-9);
  EXPECT_TRUE(std::isnan(deg[3].item<double>()));
  // 2D points: the angle at (0, 0) between (1, 0) and (1, 1) is 45°.
  EXPECT_NEAR(ev::interior_angle_deg(torch::tensor({1.0, 0.0}), torch::zeros({2}), torch::tensor({1.0, 1.0})).item<double>(),
              45.0, 1e-5);
  EXPECT_THROW(ev::interior_angle_deg(torch::zeros({2, 4}), torch::zeros({2, 4}), torch::zeros({2, 4})),
               smplcap::ConfigError);
}

TEST(Eval, FootSkatingCountsOnlyStepsWhereTheReferenceFootRests) {
  // Two joints used as ankles (0 and 1), five frames. Reference ankle 0 rests on the floor in
  // frames 0..2, then lifts (10 cm); ankle 1 is always up (20 cm above its lowest point but one frame).
  const int64_t T = 5;
  auto ref = torch::zeros({T, 2, 3}, torch::kFloat64);
  for (int64_t t = 3; t < T; ++t) ref[t][0][1] = 0.10;
  for (int64_t t = 0; t < T; ++t) ref[t][1][1] = t == 0 ? 0.0 : 0.20;
  // Ours: ankle 0 slides 3 mm in x and 4 mm in z per frame (5 mm/frame), ankle 1 slides too.
  auto ours = torch::zeros({T, 2, 3}, torch::kFloat64);
  for (int64_t t = 0; t < T; ++t) {
    ours[t][0][0] = 0.003 * double(t);
    ours[t][0][2] = 0.004 * double(t);
    ours[t][0][1] = 0.05 * double(t);  // vertical motion does not count
    ours[t][1][0] = 0.010 * double(t);
  }
  const auto opt = ev::FootSkatingOptions().ankles({0, 1});
  // Steps in contact: ankle 0, steps 0→1 and 1→2 (2→3 lifts by 10 cm: not still); ankle 1: none.
  auto s = ev::foot_skating(ours, ref, {}, opt);
  EXPECT_EQ(s.steps, 2);
  EXPECT_NEAR(s.mm_per_frame, 5.0, 1e-9);
  // A gap in frame_index between rows 1 and 2 removes that step.
  s = ev::foot_skating(ours, ref, torch::tensor({0, 1, 5, 6, 7}, torch::kLong), opt);
  EXPECT_EQ(s.steps, 1);
  // A height threshold of 25 cm: the still steps count at 10 and 20 cm too, ankle 0's 0→1, 1→2,
  // 3→4 (5 mm/frame) and ankle 1's 1→2, 2→3, 3→4 (10 mm/frame).
  s = ev::foot_skating(ours, ref, {}, ev::FootSkatingOptions(opt).contact_height_m(0.25));
  EXPECT_EQ(s.steps, 6);
  EXPECT_NEAR(s.mm_per_frame, (5.0 * 3 + 10.0 * 3) / 6.0, 1e-9);
  // Nobody rests: NaN and no steps.
  s = ev::foot_skating(ours, ref, {}, ev::FootSkatingOptions(opt).contact_still_m(0.0));
  EXPECT_EQ(s.steps, 0);
  EXPECT_TRUE(std::isnan(s.mm_per_frame));
  EXPECT_THROW(ev::foot_skating(ours, ref.narrow(0, 0, 4)), smplcap::ConfigError);
}

TEST(Eval, BadShapesAreConfigErrors) {
  EXPECT_THROW(ev::mpjpe(torch::zeros({2, 3, 3}), torch::zeros({2, 4, 3})), smplcap::ConfigError);
  EXPECT_THROW(ev::mpjpe(torch::zeros({2, 3, 2}), torch::zeros({2, 3, 2})), smplcap::ConfigError);
  EXPECT_THROW(ev::accel_error(torch::zeros({2, 3, 3}), torch::zeros({2, 3, 3})), smplcap::ConfigError);
  EXPECT_THROW(ev::mpjpe(torch::zeros({2, 3, 3}), torch::zeros({2, 3, 3}), ev::MetricOptions().root_joints({7})),
               smplcap::ConfigError);
}
