// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/losses/losses.h"
#include "smplcap/nets/theta.h"

using namespace smplcap;
using namespace smplcap::losses;

TEST(Losses, ReprojectionHandComputed) {
  auto pred = torch::tensor({0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 1.f}).view({2, 2, 2});
  auto gt = torch::tensor({1.f, 0.f, 1.f, 3.f, 1.f, 0.f, 1.f, 3.f}).view({2, 2, 2});
  auto vis = torch::tensor({1.f, 1.f, 1.f, 0.f}).view({2, 2});
  auto l = reprojection(pred, gt, vis);
  EXPECT_FLOAT_EQ(l[0].item<float>(), 3.f);  // |0−1| + |0−0| + |1−1| + |1−3|
  EXPECT_FLOAT_EQ(l[1].item<float>(), 1.f);  // second point invisible
  EXPECT_THROW(reprojection(pred, gt, torch::ones({2, 3})), ConfigError);
}

TEST(Losses, Joints3dPelvisAligned) {
  auto gt = torch::zeros({1, 4, 3});
  auto pred = torch::zeros({1, 4, 3});
  pred[0][0][0] = 1.f;
  EXPECT_FLOAT_EQ(joints3d(pred, gt)[0].item<float>(), 1.f);
  pred[0][2][0] = 2.f;  // pelvis = mid-hip = (1, 0, 0): aligned x = (0, −1, 1, −1)
  EXPECT_FLOAT_EQ(joints3d(pred, gt)[0].item<float>(), 3.f);
  EXPECT_FLOAT_EQ(joints3d(pred, gt, {}, /*align=*/false)[0].item<float>(), 5.f);
  // Translation-invariant, and extra predicted joints (19 vs 14) are ignored.
  auto g = torch::randn({2, 14, 3});
  auto p = torch::cat({g + torch::tensor({0.3f, -1.f, 2.f}), torch::randn({2, 5, 3})}, 1);
  EXPECT_LT(joints3d(p, g).abs().max().item<float>(), 1e-5f);
  auto vis = torch::ones({1, 4});
  vis[0][1] = 0;
  EXPECT_FLOAT_EQ(joints3d(pred, gt, vis)[0].item<float>(), 2.f);
}

TEST(Losses, SmplParamsHandComputed) {
  auto pose = torch::zeros({1, 72}), betas = torch::zeros({1, 10});
  EXPECT_FLOAT_EQ(smpl_params(pose, betas, pose, betas)[0].item<float>(), 0.f);
  auto b2 = betas.clone();
  b2[0][3] = 1.f;
  EXPECT_FLOAT_EQ(smpl_params(pose, b2, pose, betas)[0].item<float>(), 1.f);
  auto p2 = pose.clone();
  p2[0][2] = float(M_PI / 2);  // R − I for 90° about z has squared norm 4
  EXPECT_NEAR(smpl_params(p2, betas, pose, betas)[0].item<float>(), 4.f, 1e-5);
  auto R = torch::eye(3).expand({1, 24, 3, 3});
  EXPECT_NEAR(smpl_params(p2, betas, R, betas)[0].item<float>(), 4.f, 1e-5);
}

TEST(Losses, HeightAndAdversarial) {
  // (Δh in cm)²: 10 cm → 100.
  EXPECT_NEAR(height(torch::tensor({1.7f}), torch::tensor({1.8f}))[0].item<float>(), 100.f, 1e-3);
  auto half = torch::full({3, 25}, 0.5f);
  EXPECT_FLOAT_EQ(generator_adversarial(half)[1].item<float>(), 6.25f);  // Eq. 9: 25 · 0.25
  EXPECT_FLOAT_EQ(discriminator_adversarial(torch::ones({6, 25}), torch::zeros({3, 25})).item<float>(), 0.f);
  EXPECT_FLOAT_EQ(discriminator_adversarial(half, half).item<float>(), 12.5f);  // Eq. 10
}

TEST(Losses, MaskedMean) {
  auto v = torch::tensor({1.f, 2.f, 3.f}).requires_grad_();
  EXPECT_FLOAT_EQ(masked_mean(v, torch::tensor({1.f, 0.f, 1.f})).item<float>(), 2.f);
  auto off = masked_mean(v, torch::zeros({3}));
  EXPECT_FLOAT_EQ(off.item<float>(), 0.f);
  off.backward();
  EXPECT_EQ(v.grad().abs().sum().item<float>(), 0.f);
  auto nan = torch::tensor({1.f, NAN});
  EXPECT_FLOAT_EQ(masked_mean(nan, torch::tensor({1.f, 0.f})).item<float>(), 1.f);
}

TEST(HmrLoss, TermsMasksAndTotal) {
  body::SMPL smpl(body::make_synthetic_model());
  HmrLoss loss(smpl);
  torch::manual_seed(0);
  const int64_t B = 3;
  auto theta = (torch::randn({B, 85}) * 0.1).requires_grad_();
  LossTargets t;
  t.keypoints2d = torch::cat({torch::randn({B, 14, 2}), torch::ones({B, 14, 1})}, 2);
  t.joints3d = torch::randn({B, 14, 3});
  t.pose = torch::randn({B, 72}) * 0.2;
  t.betas = torch::randn({B, 10});
  t.height = torch::full({B}, 1.75f);
  t.has_3d = torch::tensor({1.f, 0.f, 0.f});
  t.has_smpl = torch::tensor({0.f, 1.f, 0.f});
  t.has_height = torch::tensor({0.f, 0.f, 1.f});
  auto d_fake = torch::full({B, 25}, 0.5f);
  auto terms = loss(theta, t, d_fake);
  const auto& w = loss.options().weights();
  auto expect_total = w.reproject * terms.reproject + w.three_d * (terms.joints3d + terms.smpl) +
                      w.adversarial * terms.adversarial + w.height * terms.height;
  EXPECT_NEAR(terms.total.item<float>(), expect_total.item<float>(), 1e-3);
  EXPECT_FLOAT_EQ(terms.adversarial.item<float>(), 6.25f);

  // Each mask selects exactly its sample: the term equals the per-sample value of that sample.
  auto out = smpl.forward_joints({.betas = camera::theta_betas(theta), .pose = camera::theta_pose(theta)});
  EXPECT_NEAR(terms.joints3d.item<float>(), joints3d(out.keypoints, t.joints3d)[0].item<float>(), 1e-4);
  EXPECT_NEAR(terms.smpl.item<float>(),
              smpl_params(camera::theta_pose(theta), camera::theta_betas(theta), t.pose, t.betas)[1].item<float>(), 1e-4);
  auto h = smpl.height(camera::theta_betas(theta));
  EXPECT_NEAR(terms.height.item<float>(), std::pow(100.f * (h[2].item<float>() - 1.75f), 2.f),
              1e-4 * std::max(1.f, terms.height.item<float>()));

  // Masks off: terms are 0 and give no gradient.
  LossTargets off = t;
  off.has_3d = off.has_smpl = off.has_height = torch::zeros({B});
  off.keypoints2d = torch::cat({torch::randn({B, 14, 2}), torch::zeros({B, 14, 1})}, 2);
  auto z = loss(theta, off);
  EXPECT_EQ(z.joints3d.item<float>(), 0.f);
  EXPECT_EQ(z.smpl.item<float>(), 0.f);
  EXPECT_EQ(z.height.item<float>(), 0.f);
  EXPECT_EQ(z.reproject.item<float>(), 0.f);
  EXPECT_EQ(z.total.item<float>(), 0.f);
  z.total.backward();
  EXPECT_EQ(theta.grad().abs().sum().item<float>(), 0.f);

  // With labels, gradients reach Θ.
  theta.grad().zero_();
  terms = loss(theta, t, d_fake);
  terms.total.backward();
  EXPECT_GT(theta.grad().abs().sum().item<float>(), 0.f);
}
