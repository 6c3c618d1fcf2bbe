// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/refiner.h"

using namespace smplcap;

namespace {

const body::SMPL& test_body() {
  static const body::SMPL b(body::make_synthetic_model(), 10, torch::kFloat);
  return b;
}

/// A small generator (ResNet-18 features, F = 512) with a stronger last layer than the default
/// initialisation, so that Θ actually depends on z.
nets::Hmr test_hmr() {
  torch::manual_seed(3);
  nets::Hmr hmr(nets::HmrOptions().depth(18).input_size(64));
  {
    torch::NoGradGuard g;
    hmr->regressor->fc3->weight.mul_(10.0);
  }
  hmr->eval();
  return hmr;
}

/// Features that vary smoothly over time (like a video's), [N, 512].
at::Tensor smooth_features(int64_t n, uint64_t seed = 1) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  auto a = torch::randn({1, 512}, gen), b = torch::randn({1, 512}, gen);
  auto t = torch::linspace(0, 1, n).view({n, 1});
  return (a + (b - a) * t + 0.05 * torch::randn({n, 512}, gen)).relu();
}

/// 2D targets = the initial decoding's projections shifted by a smooth drift, so the refinement
/// has something to do.
std::pair<at::Tensor, at::Tensor> targets_for(const video::VideoRefiner& r, const at::Tensor& z) {
  video::VideoRefiner r0 = r;
  r0.options().iterations(0).progress(false);
  auto init = r0.refine(z, torch::zeros({z.size(0), 19, 2}), torch::zeros({z.size(0), 19}));
  const auto n = z.size(0);
  auto t = torch::linspace(0, 3.0, n).view({n, 1, 1});
  auto x = init.keypoints_2d_init + 0.05 * torch::cat({torch::sin(t), torch::cos(t)}, 2);
  return {x, torch::ones({n, 19})};
}

double max_abs(const at::Tensor& a, const at::Tensor& b) { return (a - b).abs().max().item<double>(); }

}  // namespace

TEST(VideoRefiner, WindowsCoverEveryFrame) {
  auto w = video::make_windows(10, 1000, 100);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].first, 0);
  EXPECT_EQ(w[0].second, 10);
  w = video::make_windows(50, 20, 5);  // starts 0, 15, then the last one shifted to end at 50
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[1].first, 15);
  EXPECT_EQ(w[2].first, 30);
  EXPECT_EQ(w[2].second, 50);
  EXPECT_THROW(video::make_windows(50, 20, 20), ConfigError);
}

TEST(VideoRefiner, SharedFirstLayerMatchesTheRegressor) {
  auto hmr = test_hmr();
  auto z = smooth_features(6);
  video::VideoRefiner fast(hmr, test_body()), plain(hmr, test_body(), video::RefineOptions().shared_first_layer(false));
  torch::NoGradGuard g;
  auto expect = hmr->decode(z).theta;  // the module's own forward (eval mode: no dropout)
  EXPECT_LT(max_abs(fast.decode(z), expect), 1e-5);
  EXPECT_LT(max_abs(plain.decode(z), expect), 1e-5);
}

TEST(VideoRefiner, OnlyZChangesAndLossesFall) {
  auto hmr = test_hmr();
  std::vector<at::Tensor> before;
  for (const auto& p : hmr->parameters()) before.push_back(p.clone());
  for (const auto& b : hmr->buffers()) before.push_back(b.clone());
  const int64_t n = 12;
  auto z = smooth_features(n);
  video::VideoRefiner r(hmr, test_body(), video::RefineOptions().iterations(15).lr(0.01).progress(false));
  auto [x, c] = targets_for(r, z);
  auto res = r.refine(z, x, c);
  // Weights and buffers bit-identical; no gradient was accumulated into them.
  size_t i = 0;
  for (const auto& p : hmr->parameters()) {
    EXPECT_TRUE(torch::equal(p, before[i++]));
    EXPECT_FALSE(p.grad().defined());
  }
  for (const auto& b : hmr->buffers()) EXPECT_TRUE(torch::equal(b, before[i++]));
  EXPECT_GT(max_abs(res.z, res.z_init), 0.0);
  EXPECT_TRUE(torch::equal(res.z_init, z));
  // The total falls, the 2D term with it; the loss record has one row per window.
  ASSERT_EQ(res.losses.total.sizes(), (at::IntArrayRef{1, 15}));
  EXPECT_LT(res.losses.total[0][14].item<double>(), res.losses.total[0][0].item<double>());
  EXPECT_LT(res.losses.loss_2d[0][14].item<double>(), res.losses.loss_2d[0][0].item<double>());
  // The recorded first value is the loss of the initial decoding: recompute loss_2d independently.
  auto l2d = (c.unsqueeze(-1) * (x - res.keypoints_2d_init).abs()).sum().item<double>();
  EXPECT_NEAR(res.losses.loss_2d[0][0].item<double>(), l2d, 1e-3 * l2d);
  // Outputs are consistent: Θ splits into poses/betas/cameras; 2D = Eq. (3) projection.
  EXPECT_TRUE(torch::equal(res.poses, res.theta.narrow(1, 3, 72)));
  auto proj = res.cameras.narrow(1, 0, 1).unsqueeze(-1) * res.keypoints.narrow(2, 0, 2) +
              res.cameras.narrow(1, 1, 2).unsqueeze(1);
  EXPECT_LT(max_abs(proj, res.keypoints_2d), 1e-5);
  EXPECT_EQ(res.joints.sizes(), (at::IntArrayRef{n, 24, 3}));
  EXPECT_FALSE(res.vertices.defined());
}

TEST(VideoRefiner, RejectsNonFiniteKeypointsNamingTheFrame) {
  auto hmr = test_hmr();
  auto z = smooth_features(5);
  video::VideoRefiner r(hmr, test_body(), video::RefineOptions().iterations(1).progress(false));
  auto x = torch::zeros({5, 19, 2}), c = torch::ones({5, 19});
  x[3][7][1] = std::numeric_limits<float>::quiet_NaN();
  try {
    r.refine(z, x, c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3"), std::string::npos) << e.what();
  }
  x[3][7][1] = 0;
  x[1][0][0] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(r.refine(z, x, c), ConfigError);
  EXPECT_THROW(r.refine(z, torch::zeros({5, 14, 2}), c), ConfigError);
  EXPECT_THROW(r.refine(z.narrow(1, 0, 100), torch::zeros({5, 19, 2}), c), ConfigError);
}

TEST(VideoRefiner, RejectsNonFiniteFeaturesConfidencesAndHeight) {
  auto hmr = test_hmr();
  auto z = smooth_features(5);
  video::VideoRefiner r(hmr, test_body(), video::RefineOptions().iterations(1).progress(false));
  const auto x = torch::zeros({5, 19, 2}), c = torch::ones({5, 19});
  auto message = [&](const at::Tensor& zz, const at::Tensor& xx, const at::Tensor& cc) -> std::string {
    try {
      r.refine(zz, xx, cc);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  auto zb = z.clone();
  zb[2][40] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(message(zb, x, c).find("features of frame 2"), std::string::npos);
  zb[2][40] = std::numeric_limits<float>::infinity();
  EXPECT_NE(message(zb, x, c).find("features of frame 2"), std::string::npos);
  auto cb = c.clone();
  cb[4][0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(message(z, x, cb).find("confidences of frame 4"), std::string::npos);
  cb[4][0] = -0.5;
  EXPECT_NE(message(z, x, cb).find("confidences of frame 4"), std::string::npos);
  for (double h : {std::numeric_limits<double>::infinity(), -1.7, 0.0}) {
    video::VideoRefiner rh(hmr, test_body(), video::RefineOptions().iterations(1).progress(false).height(h).tpose_frame(0));
    try {
      rh.refine(z, x, c);
      ADD_FAILURE() << "height " << h << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("height"), std::string::npos) << e.what();
    }
  }
}

TEST(VideoRefiner, RefusesPixelKeypointsNamingTheFrame) {
  // Keypoints in image pixels (hundreds) where normalised crop coordinates ([-1, 1]) belong: an
  // error naming the frame and the units, not a silently huge 2D loss.
  auto hmr = test_hmr();
  auto z = smooth_features(4);
  video::VideoRefiner r(hmr, test_body(), video::RefineOptions().iterations(1).progress(false));
  auto x = torch::rand({4, 19, 2}) * 0.8 - 0.4, c = torch::ones({4, 19});
  EXPECT_NO_THROW(r.refine(z, x, c));
  x[2][5][0] = 312.5;
  try {
    r.refine(z, x, c);
    FAIL() << "pixel keypoints accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("frame 2"), std::string::npos) << m;
    EXPECT_NE(m.find("normalised crop coordinates"), std::string::npos) << m;
    EXPECT_NE(m.find("image_to_crop_points"), std::string::npos) << m;
  }
  // An undetected joint (confidence 0) may hold anything.
  c[2][5] = 0;
  EXPECT_NO_THROW(r.refine(z, x, c));
}

TEST(VideoRefiner, UndetectedFramesAreCarriedBySmoothnessAndInit) {
  auto hmr = test_hmr();
  const int64_t n = 12;
  auto z = smooth_features(n, 5);
  video::VideoRefiner r(hmr, test_body(), video::RefineOptions().iterations(10).lr(0.01).progress(false));
  auto [x, c] = targets_for(r, z);
  c.narrow(0, 4, 3).zero_();  // frames 4..6 not detected
  x.narrow(0, 4, 3).zero_();
  auto res = r.refine(z, x, c);
  EXPECT_TRUE(torch::isfinite(res.theta).all().item<bool>());
  // No 2D evidence: δ_t = 0, so w_t = 1 (fully held by the initial state) ...
  EXPECT_NEAR(res.frame_weights[5].item<double>(), 1.0, 1e-6);
  // ... yet they still move, pulled by their neighbours through the smoothness term.
  EXPECT_GT(max_abs(res.z[5], res.z_init[5]), 0.0);
  // Without smoothness (and no 2D), the init term alone has zero gradient at the start: they stay.
  video::VideoRefiner r2(hmr, test_body(),
                         video::RefineOptions().iterations(10).lr(0.01).weight_smooth(0).progress(false));
  auto res2 = r2.refine(z, x, c);
  EXPECT_EQ(max_abs(res2.z[5], res2.z_init[5]), 0.0);
}

TEST(VideoRefiner, WindowsJoinWithoutASeam) {
  auto hmr = test_hmr();
  const int64_t n = 24;
  auto z = smooth_features(n, 9);
  auto opts = video::RefineOptions().iterations(10).lr(0.01).window(12).overlap(4).progress(false);
  video::VideoRefiner r(hmr, test_body(), opts);
  auto [x, c] = targets_for(r, z);
  auto res = r.refine(z, x, c);
  ASSERT_GE(res.windows.size(), 3u);
  // The same motion refined in one window: the reference for how fast the joints move there.
  video::VideoRefiner whole(hmr, test_body(), video::RefineOptions(opts).window(1000));
  auto ref = whole.refine(z, x, c);
  auto speed = [&](const at::Tensor& j) {  // [n-1] joint speed per frame step, mean over joints
    return (j.narrow(0, 1, n - 1) - j.narrow(0, 0, n - 1)).norm(2, -1).mean(-1);
  };
  auto v = speed(res.joints), v_ref = speed(ref.joints);
  std::vector<bool> join(size_t(n - 1), false);
  for (size_t w = 1; w < res.windows.size(); ++w) {
    // Steps inside the overlap of windows w-1 and w, plus one on each side.
    const int64_t s = res.windows[w].first, e = res.windows[w - 1].second;
    for (int64_t t = std::max<int64_t>(0, s - 1); t < std::min<int64_t>(n - 1, e + 1); ++t) join[size_t(t)] = true;
  }
  double vmax_join = 0, vmax_ref = v_ref.max().item<double>();
  for (int64_t t = 0; t < n - 1; ++t)
    if (join[size_t(t)]) {
      vmax_join = std::max(vmax_join, v[t].item<double>());
      // No seam: at every join step the joints move no faster than in the one-window result.
      EXPECT_LE(v[t].item<double>(), 1.1 * v_ref[t].item<double>() + 1e-4) << "step " << t;
    }
  EXPECT_GT(vmax_ref, 0.0);
  EXPECT_LE(vmax_join, vmax_ref * 1.1) << "joins " << vmax_join << ", one-window maximum " << vmax_ref;
  // Within the windowed result: relative to the motion's own speed (the one-window result), the
  // joints move no faster across the joins than anywhere else in the sequence. (The raw speed is
  // not comparable: this motion is faster in the middle, where the joins are.) Measured when
  // written: 1.053 across the joins (the cross-fade of Z through the non-linear decoder), 1.002
  // elsewhere.
  double rmax_join = 0, rmax_else = 0;
  for (int64_t t = 0; t < n - 1; ++t) {
    const double r = v[t].item<double>() / std::max(v_ref[t].item<double>(), 1e-9);
    (join[size_t(t)] ? rmax_join : rmax_else) = std::max(join[size_t(t)] ? rmax_join : rmax_else, r);
  }
  EXPECT_GT(rmax_else, 0.0);
  EXPECT_LE(rmax_join, 1.1 * rmax_else) << "speed / one-window speed: joins " << rmax_join << ", elsewhere " << rmax_else;
  EXPECT_LT(max_abs(res.joints, ref.joints), 0.05);
}

TEST(VideoRefiner, HeightTermPullsTheTPoseFrameToTheGivenHeight) {
  auto hmr = test_hmr();
  const int64_t n = 6;
  auto z = smooth_features(n, 11);
  auto opts = video::RefineOptions().iterations(25).lr(0.01).weight_2d(0).weight_smooth(0).progress(false);
  video::VideoRefiner r0(hmr, test_body(), video::RefineOptions(opts).iterations(0));
  auto base = r0.refine(z, torch::zeros({n, 19, 2}), torch::zeros({n, 19}));
  ASSERT_TRUE(std::isnan(base.height_init));
  video::VideoRefiner r(hmr, test_body(), video::RefineOptions(opts).tpose_frame(2).iterations(0));
  auto h0 = r.refine(z, torch::zeros({n, 19, 2}), torch::zeros({n, 19})).height_init;
  const double target = h0 + 0.05;
  r.options().height(target).iterations(25);
  auto res = r.refine(z, torch::zeros({n, 19, 2}), torch::zeros({n, 19}));
  EXPECT_LT(std::abs(res.height_refined - target), std::abs(res.height_init - target));
  EXPECT_GT(res.losses.loss_height[0][0].item<double>(), res.losses.loss_height[0][24].item<double>());
}
