// SPDX-License-Identifier: BSD-3-Clause
// SMPL forward against independent expectations: the template at zero input, the regressor on the
// shaped template, rigid subtree motion, finite differences, the reference lbs() decomposition.
#include <gtest/gtest.h>
#include <torch/autograd.h>
#include <torch/types.h>

#include "body/body_fixture.h"
#include "smplcap/body/lbs.h"
#include "smplcap/body/smpl.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"

using namespace smplcap;
using smplcap::testing::random_betas;
using smplcap::testing::random_pose;
using smplcap::testing::synthetic_model;

namespace {

double max_abs(const at::Tensor& a, const at::Tensor& b) { return (a - b).abs().max().item<double>(); }

body::SMPL model64() { return body::SMPL(synthetic_model(), 10, torch::kDouble); }

}  // namespace

TEST(Lbs, ZeroPoseAndBetasGiveTheTemplate) {
  auto smpl = model64();
  auto out = smpl.forward({});
  ASSERT_EQ(out.vertices.sizes(), (std::vector<int64_t>{1, synthetic_model().num_vertices(), 3}));
  EXPECT_LT(max_abs(out.vertices[0], synthetic_model().v_template), 1e-12);
  // Transforms are identity at rest.
  EXPECT_LT(max_abs(out.transforms[0], torch::eye(4, torch::kDouble).expand({24, 4, 4})), 1e-12);
}

TEST(Lbs, RestJointsAreTheRegressorOnTheShapedTemplate) {
  const auto& m = synthetic_model();
  auto smpl = model64();
  auto betas = random_betas(3, 10, 1);
  auto out = smpl.forward({betas});
  // Independent: shaped template T + S·β, then the regressor as a plain matrix product.
  for (int64_t b = 0; b < 3; ++b) {
    auto shaped = m.v_template + torch::matmul(m.shapedirs, betas[b]);  // [N, 3]
    auto expect = torch::matmul(m.J_regressor, shaped);
    EXPECT_LT(max_abs(out.joints[b], expect), 1e-10) << "batch " << b;
  }
}

TEST(Lbs, RotatingOneJointMovesItsSubtreeRigidly) {
  // With pose blend shapes zeroed, a rotation at the left elbow (18) must move every vertex skinned
  // only to the elbow's subtree (18, 20, 22) rigidly about the elbow and leave the rest in place.
  body::ModelData m = synthetic_model();
  m.posedirs = torch::zeros_like(m.posedirs);
  body::SMPL smpl(m, 10, torch::kDouble);
  auto pose = torch::zeros({1, 24, 3}, torch::kDouble);
  pose[0][18] = torch::tensor({0.3, -1.1, 0.5}, torch::kDouble);
  auto rest = smpl.forward({});
  auto out = smpl.forward({{}, {}, {}, {}, pose});
  auto R = geometry::batch_rodrigues(pose[0][18]);
  auto j = rest.joints[0][18];
  auto sub = m.weights.index({torch::indexing::Slice(), torch::tensor({18, 20, 22})}).sum(1);
  auto in_sub = sub > 1 - 1e-12;
  auto outside = sub < 1e-12;
  ASSERT_GT(in_sub.sum().item<int64_t>(), 50);
  ASSERT_GT(outside.sum().item<int64_t>(), 1000);
  auto v0 = rest.vertices[0].index({in_sub});
  auto expect = torch::matmul(v0 - j, R.t()) + j;  // parent chain is at rest, so world = local
  EXPECT_LT(max_abs(out.vertices[0].index({in_sub}), expect), 1e-10);
  EXPECT_LT(max_abs(out.vertices[0].index({outside}), rest.vertices[0].index({outside})), 1e-12);
  // The wrist joint moved the same way.
  auto w = rest.joints[0][20];
  EXPECT_LT(max_abs(out.joints[0][20], torch::matmul(R, w - j) + j), 1e-10);
}

TEST(Lbs, MatchesTheReferenceDecomposition) {
  const auto& m = synthetic_model();
  auto smpl = model64();
  auto betas = random_betas(4, 10, 2);
  auto pose = random_pose(4, 0.8, 3);
  auto out = smpl.forward({betas, {}, {}, {}, pose});
  auto rot = geometry::batch_rodrigues(pose);
  auto posedirs = m.posedirs.reshape({-1, 207}).t().contiguous();
  auto [v, j, A] = body::lbs(betas, rot, m.v_template, m.shapedirs, posedirs, m.J_regressor, m.parents(), m.weights);
  EXPECT_LT(max_abs(out.vertices, v), 1e-10);
  EXPECT_LT(max_abs(out.joints, j), 1e-10);
  EXPECT_LT(max_abs(out.transforms, A), 1e-10);
  // Keypoints: the file's regressor applied to the posed mesh.
  EXPECT_LT(max_abs(out.keypoints, torch::matmul(m.cocoplus_regressor, v)), 1e-10);
}

TEST(Lbs, JointsOnlyPathEqualsFullForward) {
  auto smpl = model64();
  auto betas = random_betas(5, 10, 4);
  auto pose = random_pose(5, 1.0, 5);
  auto transl = torch::randn({5, 3}, torch::kDouble);
  auto full = smpl.forward({betas, {}, {}, transl, pose});
  auto jo = smpl.forward_joints({betas, {}, {}, transl, pose});
  EXPECT_FALSE(jo.vertices.defined());
  EXPECT_LT(max_abs(full.joints, jo.joints), 1e-12);
  EXPECT_LT(max_abs(full.keypoints, jo.keypoints), 1e-10);
  EXPECT_LT(max_abs(full.transforms, jo.transforms), 1e-12);
}

TEST(Lbs, InferencePathsEqualTheAutogradPath) {
  // Without autograd the forward skins in place and, for up to 4 bodies, blends with its own loop
  // instead of addmm; with autograd it takes the Function path. Both must equal the reference.
  const auto& m = synthetic_model();
  auto smpl = model64();
  auto posedirs = m.posedirs.reshape({-1, 207}).t().contiguous();
  for (int64_t B : {1, 3, 8}) {
    auto betas = random_betas(B, 10, 20 + B);
    auto pose = random_pose(B, 0.9, 30 + B);
    auto transl = torch::randn({B, 3}, torch::kDouble);
    body::SMPLOutput fast;
    {
      torch::NoGradGuard ng;
      fast = smpl.forward({betas, {}, {}, transl, pose});
    }
    auto bg = betas.clone().set_requires_grad(true), pg = pose.clone().set_requires_grad(true),
         tg = transl.clone().set_requires_grad(true);
    auto slow = smpl.forward({bg, {}, {}, tg, pg});
    ASSERT_TRUE(slow.vertices.requires_grad());
    auto [v, j, A] = body::lbs(betas, geometry::batch_rodrigues(pose), m.v_template, m.shapedirs, posedirs,
                               m.J_regressor, m.parents(), m.weights);
    auto t = transl.unsqueeze(1);
    EXPECT_LT(max_abs(fast.vertices, v + t), 1e-10) << "B " << B;
    EXPECT_LT(max_abs(slow.vertices.detach(), v + t), 1e-10) << "B " << B;
    EXPECT_LT(max_abs(fast.keypoints, torch::matmul(m.cocoplus_regressor, v) + t), 1e-10) << "B " << B;
    EXPECT_LT(max_abs(slow.keypoints.detach(), fast.keypoints), 1e-10) << "B " << B;
    EXPECT_LT(max_abs(fast.joints, j + t), 1e-10) << "B " << B;
    // The fused translation's gradient: d(sum of vertices)/dt = N per component.
    slow.vertices.sum().backward();
    EXPECT_LT(max_abs(tg.grad(), torch::full({B, 3}, double(m.num_vertices()), torch::kDouble)), 1e-9);
  }
}

TEST(Lbs, InputFormsAgree) {
  auto smpl = model64();
  auto pose = random_pose(2, 1.0, 6);
  auto a = smpl.forward({{}, {}, {}, {}, pose});
  auto b = smpl.forward({{}, pose.narrow(1, 1, 23).reshape({2, 69}), pose.select(1, 0), {}, {}});
  auto c = smpl.forward({{}, geometry::batch_rodrigues(pose.narrow(1, 1, 23)), geometry::batch_rodrigues(pose.narrow(1, 0, 1)), {}, {}});
  auto d = smpl.forward({{}, {}, {}, {}, pose.reshape({2, 72})});
  EXPECT_LT(max_abs(a.vertices, b.vertices), 1e-12);
  EXPECT_LT(max_abs(a.vertices, c.vertices), 1e-12);
  EXPECT_LT(max_abs(a.vertices, d.vertices), 1e-12);
  // Short betas are zero-padded.
  auto e = smpl.forward({torch::ones({1, 3}, torch::kDouble)});
  auto f = smpl.forward({torch::cat({torch::ones({1, 3}), torch::zeros({1, 7})}, 1).to(torch::kDouble)});
  EXPECT_LT(max_abs(e.vertices, f.vertices), 1e-12);
}

TEST(Lbs, TranslationShiftsEverything) {
  auto smpl = model64();
  auto pose = random_pose(2, 0.5, 7);
  auto t = torch::tensor({{0.1, -0.2, 3.0}, {1.0, 2.0, -1.0}}, torch::kDouble);
  auto a = smpl.forward({{}, {}, {}, {}, pose});
  auto b = smpl.forward({{}, {}, {}, t, pose});
  EXPECT_LT(max_abs(b.vertices, a.vertices + t.unsqueeze(1)), 1e-12);
  EXPECT_LT(max_abs(b.joints, a.joints + t.unsqueeze(1)), 1e-12);
  EXPECT_LT(max_abs(b.keypoints, a.keypoints + t.unsqueeze(1)), 1e-10);
}

TEST(Lbs, Float32AgreesWithFloat64) {
  auto s64 = model64();
  body::SMPL s32(synthetic_model(), 10, torch::kFloat);
  auto betas = random_betas(3, 10, 8);
  auto pose = random_pose(3, 1.0, 9);
  auto a = s64.forward({betas, {}, {}, {}, pose});
  auto b = s32.forward({betas.to(torch::kFloat), {}, {}, {}, pose.to(torch::kFloat)});
  EXPECT_EQ(b.vertices.scalar_type(), torch::kFloat);
  EXPECT_LT(max_abs(a.vertices, b.vertices.to(torch::kDouble)), 2e-5);
}

namespace {
// Central-difference check of d(sum(w ⊙ f(x)))/dx for one input.
void check_gradient(const std::function<at::Tensor(const at::Tensor&)>& f, at::Tensor x, double tol) {
  x = x.clone().set_requires_grad(true);
  auto y0 = f(x);
  auto w = torch::randn(y0.sizes(), torch::kDouble);
  auto loss = (y0 * w).sum();
  auto g = torch::autograd::grad({loss}, {x})[0];
  const double h = 1e-6;
  auto xf = x.detach().reshape({-1});
  auto gf = g.reshape({-1});
  for (int64_t i = 0; i < xf.numel(); i += std::max<int64_t>(1, xf.numel() / 24)) {
    auto xp = xf.clone(), xm = xf.clone();
    xp[i] += h;
    xm[i] -= h;
    double lp = (f(xp.view(x.sizes())) * w).sum().item<double>();
    double lm = (f(xm.view(x.sizes())) * w).sum().item<double>();
    double fd = (lp - lm) / (2 * h);
    EXPECT_NEAR(gf[i].item<double>(), fd, tol * std::max(1.0, std::abs(fd))) << "component " << i;
  }
}
}  // namespace

TEST(LbsGradients, BetasPoseTranslMatchFiniteDifferences) {
  auto smpl = model64();
  auto betas = random_betas(2, 10, 10);
  auto pose = random_pose(2, 0.9, 11);
  auto transl = torch::randn({2, 3}, torch::kDouble);
  check_gradient([&](const at::Tensor& b) { return smpl.forward({b, {}, {}, transl, pose}).vertices; }, betas, 1e-6);
  check_gradient([&](const at::Tensor& p) { return smpl.forward({betas, {}, {}, transl, p}).vertices; }, pose, 1e-6);
  check_gradient([&](const at::Tensor& t) { return smpl.forward({betas, {}, {}, t, pose}).vertices; }, transl, 1e-6);
  check_gradient([&](const at::Tensor& p) { return smpl.forward_joints({betas, {}, {}, transl, p}).keypoints; }, pose,
                 1e-6);
  check_gradient([&](const at::Tensor& b) { return smpl.forward_joints({b, {}, {}, transl, pose}).joints; }, betas,
                 1e-6);
  // Rotation-matrix input.
  auto R = geometry::batch_rodrigues(pose);
  check_gradient([&](const at::Tensor& r) { return smpl.forward({betas, {}, {}, transl, r}).vertices; }, R, 1e-6);
}

TEST(LbsGradients, FiniteAtZeroPose) {
  auto smpl = model64();
  auto pose = torch::zeros({1, 24, 3}, torch::kDouble).set_requires_grad(true);
  auto out = smpl.forward({{}, {}, {}, {}, pose});
  auto g = torch::autograd::grad({out.vertices.sum()}, {pose})[0];
  EXPECT_TRUE(torch::isfinite(g).all().item<bool>());
  check_gradient([&](const at::Tensor& p) { return smpl.forward({{}, {}, {}, {}, p}).vertices; },
                 torch::zeros({1, 24, 3}, torch::kDouble), 1e-6);
}

TEST(Height, IsTheRestExtentOfTheShapedTemplate) {
  const auto& m = synthetic_model();
  auto smpl = model64();
  auto betas = random_betas(3, 10, 12);
  auto h = smpl.height(betas);
  for (int64_t b = 0; b < 3; ++b) {
    auto y = (m.v_template + torch::matmul(m.shapedirs, betas[b])).select(1, 1);
    EXPECT_NEAR(h[b].item<double>(), (y.max() - y.min()).item<double>(), 1e-12);
  }
  auto up = torch::zeros({1, 10}, torch::kDouble);
  up[0][0] = 1.0;
  EXPECT_GT(smpl.height(up).item<double>(), smpl.height(torch::zeros({1, 10}, torch::kDouble)).item<double>());
  check_gradient([&](const at::Tensor& b) { return smpl.height(b); }, betas, 1e-6);
}

TEST(LbsErrors, BadInputsAreClearErrors) {
  auto smpl = model64();
  EXPECT_THROW(smpl.forward({torch::zeros({1, 11}, torch::kDouble)}), ConfigError);
  EXPECT_THROW(smpl.forward({{}, torch::zeros({1, 68}, torch::kDouble)}), ConfigError);
  EXPECT_THROW(smpl.forward({torch::zeros({2, 10}), torch::zeros({3, 69})}), ConfigError);
  EXPECT_THROW(smpl.forward({{}, {}, {}, torch::zeros({1, 2})}), ConfigError);
  try {
    smpl.forward({{}, torch::zeros({1, 5})});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("body_pose"), std::string::npos) << e.what();
  }
  EXPECT_THROW(body::SMPL(synthetic_model(), 11), ConfigError);
}
