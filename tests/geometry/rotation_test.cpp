// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/autograd.h>
#include <torch/types.h>

#include <cmath>

#include "smplcap/camera/projection.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/procrustes.h"
#include "smplcap/geometry/rotation.h"

using namespace smplcap;

namespace {
double max_abs(const at::Tensor& a, const at::Tensor& b) { return (a - b).abs().max().item<double>(); }
}  // namespace

TEST(Rodrigues, ClosedFormRotations) {
  // 90° about z maps x to y.
  auto R = geometry::batch_rodrigues(torch::tensor({0.0, 0.0, M_PI / 2}, torch::kDouble));
  auto expect = torch::tensor({{0.0, -1.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}}, torch::kDouble);
  EXPECT_LT(max_abs(R, expect), 1e-12);
  // Random rotations are orthonormal with det +1 and rotate about their own axis.
  auto w = torch::randn({100, 3}, torch::kDouble) * 2;
  auto Rs = geometry::batch_rodrigues(w);
  EXPECT_LT(max_abs(torch::matmul(Rs, Rs.transpose(1, 2)), torch::eye(3, torch::kDouble).expand({100, 3, 3})), 1e-12);
  EXPECT_LT(max_abs(torch::det(Rs), torch::ones({100}, torch::kDouble)), 1e-12);
  EXPECT_LT(max_abs(torch::matmul(Rs, w.unsqueeze(-1)).squeeze(-1), w), 1e-12);
  // Against the unit-axis formula of SPEC.md §1.
  auto th = w.norm(2, 1, true).unsqueeze(-1);
  auto K = geometry::skew(w / w.norm(2, 1, true));
  auto ref = torch::eye(3, torch::kDouble) + th.sin() * K + (1 - th.cos()) * torch::matmul(K, K);
  EXPECT_LT(max_abs(Rs, ref), 1e-12);
}

TEST(Rodrigues, StableAndDifferentiableAtZero) {
  auto w = torch::zeros({1, 3}, torch::kDouble).set_requires_grad(true);
  auto R = geometry::batch_rodrigues(w);
  EXPECT_LT(max_abs(R[0], torch::eye(3, torch::kDouble)), 1e-15);
  // dR/dω_x at 0 is the generator skew(e_x): check d R[2][1] / dω_x = 1.
  auto g = torch::autograd::grad({R[0][2][1]}, {w})[0];
  EXPECT_NEAR(g[0][0].item<double>(), 1.0, 1e-12);
  EXPECT_NEAR(g[0][1].item<double>(), 0.0, 1e-12);
  // Tiny angles in float32 stay orthonormal and finite.
  auto small = geometry::batch_rodrigues(torch::full({4, 3}, 1e-6f));
  EXPECT_TRUE(torch::isfinite(small).all().item<bool>());
}

TEST(AxisAngle, InvertsRodriguesIncludingZeroAndPi) {
  auto w = torch::randn({200, 3}, torch::kDouble);
  w = w / w.norm(2, 1, true) * torch::rand({200, 1}, torch::kDouble) * (M_PI - 1e-3);
  auto extra = torch::tensor({{0.0, 0.0, 0.0}, {1e-9, 0.0, 0.0}, {M_PI - 1e-7, 0.0, 0.0}, {0.0, 0.0, M_PI - 1e-6}},
                             torch::kDouble);
  w = torch::cat({w, extra});
  auto back = geometry::rotation_matrix_to_axis_angle(geometry::batch_rodrigues(w));
  EXPECT_LT(max_abs(geometry::batch_rodrigues(back), geometry::batch_rodrigues(w)), 1e-9);
  EXPECT_LT(max_abs(back.narrow(0, 0, 200), w.narrow(0, 0, 200)), 1e-9);
}

TEST(Procrustes, RecoversAKnownSimilarity) {
  auto X = torch::randn({3, 20, 3}, torch::kDouble);
  auto R = geometry::batch_rodrigues(torch::randn({3, 3}, torch::kDouble));
  auto s = torch::tensor({0.5, 2.0, 1.3}, torch::kDouble);
  auto t = torch::randn({3, 3}, torch::kDouble);
  auto Y = s.view({3, 1, 1}) * torch::matmul(X, R.transpose(1, 2)) + t.unsqueeze(1);
  auto res = geometry::procrustes_align(X, Y);
  EXPECT_LT(max_abs(res.aligned, Y), 1e-10);
  EXPECT_LT(max_abs(res.scale, s), 1e-10);
  EXPECT_LT(max_abs(res.rotation, R), 1e-10);
  EXPECT_LT(max_abs(res.translation, t), 1e-10);
}

TEST(Procrustes, ExcludesReflections) {
  auto X = torch::randn({1, 30, 3}, torch::kDouble);
  auto mirror = X.clone();
  mirror.select(2, 0).mul_(-1);
  auto res = geometry::procrustes_align(X, mirror);
  EXPECT_NEAR(torch::det(res.rotation[0]).item<double>(), 1.0, 1e-10);
}

TEST(Procrustes, ZeroWeightsLeaveThosePointsOut) {
  // Points of weight 0 (here: corrupted) do not move the fit: it equals the fit of the others.
  auto X = torch::randn({2, 12, 3}, torch::kDouble);
  auto R = geometry::batch_rodrigues(torch::randn({2, 3}, torch::kDouble));
  auto Y = 1.7 * torch::matmul(X, R.transpose(1, 2)) + 0.3;
  auto w = torch::ones({2, 12}, torch::kDouble);
  w.narrow(1, 8, 4).zero_();
  auto Yc = Y.clone();
  Yc.narrow(1, 8, 4).add_(5.0);
  auto res = geometry::procrustes_align(X, Yc, w);
  auto ref = geometry::procrustes_align(X.narrow(1, 0, 8), Y.narrow(1, 0, 8));
  EXPECT_LT(max_abs(res.rotation, ref.rotation), 1e-10);
  EXPECT_LT(max_abs(res.scale, ref.scale), 1e-10);
  EXPECT_LT(max_abs(res.aligned, Y), 1e-10);  // every point transformed, the left-out ones too
  // Uniform weights are the unweighted fit.
  EXPECT_LT(max_abs(geometry::procrustes_align(X, Y, 3.0 * torch::ones({2, 12}, torch::kDouble)).aligned,
                    geometry::procrustes_align(X, Y).aligned), 1e-10);
}

TEST(HeadingAlign, RecoversATurnAboutTheVerticalAndAShift) {
  // Y = R_y(0.9)·X + t, plus noise of zero weight on some points; and against a brute-force search.
  auto X = torch::randn({5, 14, 3}, torch::kDouble);
  const double a = 0.9;
  auto R = torch::tensor({std::cos(a), 0.0, std::sin(a), 0.0, 1.0, 0.0, -std::sin(a), 0.0, std::cos(a)}, torch::kDouble).view({3, 3});
  auto t = torch::tensor({0.4, -0.2, 1.5}, torch::kDouble);
  auto Y = torch::matmul(X, R.t()) + t;
  auto h = geometry::heading_align(X, Y);
  EXPECT_NEAR(h.angle, a, 1e-12);
  EXPECT_LT(max_abs(h.translation, t), 1e-12);
  EXPECT_LT(max_abs(h.aligned, Y), 1e-12);
  auto flat = geometry::heading_align(X, Y, {}, /*vertical_translation=*/false);
  EXPECT_NEAR(flat.translation[1].item<double>(), 0.0, 0.0);
  EXPECT_NEAR(flat.translation[0].item<double>(), 0.4, 1e-12);
  // Noisy target with a tilt the fit cannot follow: the closed form is the best angle of a fine grid.
  auto Yn = torch::matmul(X, geometry::batch_rodrigues(torch::tensor({0.1, 0.9, -0.05}, torch::kDouble)).t()) + t +
            0.05 * torch::randn({5, 14, 3}, torch::kDouble);
  auto hn = geometry::heading_align(X, Yn);
  auto cost = [&](double th) {
    auto Rt = torch::tensor({std::cos(th), 0.0, std::sin(th), 0.0, 1.0, 0.0, -std::sin(th), 0.0, std::cos(th)}, torch::kDouble).view({3, 3});
    auto P = torch::matmul(X, Rt.t());
    auto tt = (Yn - P).reshape({-1, 3}).mean(0);
    return (P + tt - Yn).pow(2).sum().item<double>();
  };
  double best = 0, best_cost = 1e300;
  for (int k = 0; k < 20000; ++k) {
    const double th = -M_PI + 2 * M_PI * k / 20000.0;
    if (cost(th) < best_cost) best_cost = cost(th), best = th;
  }
  EXPECT_NEAR(hn.angle, best, 2 * M_PI / 20000.0);
  EXPECT_LE(cost(hn.angle), best_cost + 1e-9);
  // Zero weights leave points out.
  auto w = torch::ones({5, 14}, torch::kDouble);
  w.narrow(1, 10, 4).zero_();
  auto Yc = Y.clone();
  Yc.narrow(1, 10, 4).add_(3.0);
  EXPECT_NEAR(geometry::heading_align(X, Yc, w).angle, a, 1e-12);
  EXPECT_THROW(geometry::heading_align(X, Y.narrow(1, 0, 3)), ConfigError);
}

TEST(RotationBetween, TakesOneDirectionOntoAnother) {
  auto a = torch::randn({50, 3}, torch::kDouble), b = torch::randn({50, 3}, torch::kDouble);
  b[0] = -2.0 * a[0];                          // opposite
  b[1] = 3.0 * a[1];                           // equal
  b[2] = torch::tensor({-1.0, 0.0, 0.0}, torch::kDouble);  // opposite, along x
  a[2] = torch::tensor({2.0, 0.0, 0.0}, torch::kDouble);
  auto R = geometry::rotation_between(a, b);
  auto an = a / a.norm(2, -1, true), bn = b / b.norm(2, -1, true);
  EXPECT_LT(max_abs(torch::matmul(R, an.unsqueeze(2)).squeeze(2), bn), 1e-10);
  EXPECT_LT(max_abs(torch::matmul(R, R.transpose(1, 2)), torch::eye(3, torch::kDouble).expand({50, 3, 3})), 1e-10);
  EXPECT_LT(max_abs(torch::linalg_det(R), torch::ones({50}, torch::kDouble)), 1e-10);
  EXPECT_LT(max_abs(R[1], torch::eye(3, torch::kDouble)), 1e-10);
  // Smallest: the rotation angle is the angle between the two directions.
  auto angle = geometry::rotation_matrix_to_axis_angle(R).norm(2, -1);
  EXPECT_LT(max_abs(angle, torch::acos((an * bn).sum(-1).clamp(-1, 1))), 1e-6);
}

TEST(WeakPerspective, BothFormsMatchTheirClosedForms) {
  auto X = torch::randn({2, 5, 3}, torch::kDouble);
  auto cam = torch::tensor({{2.0, 0.1, -0.3}, {0.5, 1.0, 2.0}}, torch::kDouble);
  auto p = camera::weak_perspective_project(X, cam);
  auto h = camera::weak_perspective_project(X, cam, camera::WeakPerspective::Hmr);
  for (int b = 0; b < 2; ++b) {
    auto s = cam[b][0];
    auto t = cam[b].narrow(0, 1, 2);
    EXPECT_LT(max_abs(p[b], s * X[b].narrow(1, 0, 2) + t), 1e-14);
    EXPECT_LT(max_abs(h[b], s * (X[b].narrow(1, 0, 2) + t)), 1e-14);
  }
}

// The conversions sit on the refinement's gradient path, so their gradients must be finite
// everywhere, 180° included (torch::where differentiates both branches; the small-angle branch
// divided by w = 0 there), and agree with central finite differences.
TEST(AxisAngle, GradientFiniteAtPiAndMatchesFiniteDifferences) {
  torch::manual_seed(7);
  // Exactly 180° about x, y, z and an oblique axis; 0°; and generic rotations.
  auto axis = torch::tensor({1.0, 1.0, 0.0}, torch::kDouble) / std::sqrt(2.0);
  auto aa = torch::stack({torch::tensor({M_PI, 0.0, 0.0}, torch::kDouble), torch::tensor({0.0, M_PI, 0.0}, torch::kDouble),
                          torch::tensor({0.0, 0.0, M_PI}, torch::kDouble), axis * M_PI,
                          torch::zeros({3}, torch::kDouble), torch::tensor({0.3, -0.2, 0.5}, torch::kDouble),
                          torch::tensor({1.0, 2.0, -0.5}, torch::kDouble)});
  auto R = geometry::batch_rodrigues(aa).detach().requires_grad_(true);
  auto out = geometry::rotation_matrix_to_axis_angle(R);
  auto weights = torch::randn(out.sizes(), torch::kDouble);
  (out * weights).sum().backward();
  ASSERT_TRUE(torch::isfinite(R.grad()).all().item<bool>()) << R.grad();
  for (auto fa : {torch::kFloat, torch::kDouble}) {  // float too: its small-angle threshold differs
    auto Rf = geometry::batch_rodrigues(aa.to(fa)).detach().requires_grad_(true);
    geometry::rotation_matrix_to_axis_angle(Rf).sum().backward();
    EXPECT_TRUE(torch::isfinite(Rf.grad()).all().item<bool>());
  }
  // Finite differences of the whole round trip ω → R → ω at the generic rotations (away from the
  // branch switch at π, where the axis-angle itself jumps).
  auto w = torch::tensor({{0.3, -0.2, 0.5}, {1.0, 2.0, -0.5}, {0.0, 1e-3, 0.0}}, torch::kDouble).requires_grad_(true);
  auto f = [&](const at::Tensor& x) { return (geometry::rotation_matrix_to_axis_angle(geometry::batch_rodrigues(x)) * 
                                              torch::tensor({0.7, -1.3, 0.4}, torch::kDouble)).sum(); };
  f(w).backward();
  auto g = w.grad().clone();
  const double h = 1e-6;
  for (int64_t i = 0; i < w.size(0); ++i)
    for (int64_t k = 0; k < 3; ++k) {
      torch::NoGradGuard ng;
      auto wp = w.detach().clone(), wm = w.detach().clone();
      wp[i][k] += h;
      wm[i][k] -= h;
      const double fd = (f(wp).item<double>() - f(wm).item<double>()) / (2 * h);
      EXPECT_NEAR(g[i][k].item<double>(), fd, 1e-6) << i << "," << k;
    }
}
