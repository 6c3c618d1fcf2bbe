// SPDX-License-Identifier: BSD-3-Clause
// Latent-space video refinement (SPEC.md §6, paper Section 2.2, Eq. 11–17).
#include "smplcap/video/refiner.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/progress.h"
#include "smplcap/losses/losses.h"
#include "smplcap/nets/theta.h"

namespace smplcap::video {

namespace {

/// Detached copies (views) of the regressor's weights on the refinement device: gradients can
/// never reach the module's parameters, and the module's requires_grad flags are untouched.
struct DecoderWeights {
  at::Tensor w1z, w1t, b1, w2, b2, w3, b3, mean;
  int64_t iterations = 3;
  int64_t feature_dim = 0;
};

DecoderWeights decoder_weights(const nets::Hmr& hmr, c10::Device device) {
  const auto& reg = hmr->regressor;
  DecoderWeights d;
  auto cv = [&](const at::Tensor& t) { return t.detach().to(device, torch::kFloat); };
  d.feature_dim = reg->options.feature_dim();
  d.iterations = reg->options.iterations();
  auto w1 = cv(reg->fc1->weight);  // [H, F + 85]
  d.w1z = w1.narrow(1, 0, d.feature_dim);
  d.w1t = w1.narrow(1, d.feature_dim, camera::kThetaDim);
  d.b1 = cv(reg->fc1->bias);
  d.w2 = cv(reg->fc2->weight);
  d.b2 = cv(reg->fc2->bias);
  d.w3 = cv(reg->fc3->weight);
  d.b3 = cv(reg->fc3->bias);
  d.mean = cv(reg->mean_theta).view({1, camera::kThetaDim});
  return d;
}

/// f_d(z) in eval mode (dropout off). shared: W_z·z + b₁ once for the 3 iterations (it depends on
/// z only); otherwise the plain [z ‖ Θ] concatenation every iteration.
at::Tensor decode_with(const DecoderWeights& d, const at::Tensor& z, bool shared) {
  const auto B = z.size(0);
  at::Tensor theta = d.mean.expand({B, camera::kThetaDim});
  at::Tensor a;
  at::Tensor w1;
  if (shared) a = torch::addmm(d.b1, z, d.w1z.t());  // [B, H]
  else w1 = torch::cat({d.w1z, d.w1t}, 1);
  for (int64_t i = 0; i < d.iterations; ++i) {
    at::Tensor h = shared ? torch::relu(a + torch::mm(theta, d.w1t.t()))
                          : torch::relu(torch::addmm(d.b1, torch::cat({z, theta}, 1), w1.t()));
    h = torch::relu(torch::addmm(d.b2, h, d.w2.t()));
    theta = theta + torch::addmm(d.b3, h, d.w3.t());  // Θ_t = Θ_{t−1} + ΔΘ
  }
  return theta;
}

struct Decoded {
  at::Tensor theta, cam, pose, betas, joints, keypoints, kp2d, rot, vertices;
};

Decoded body_of(const body::SMPL& body, const at::Tensor& theta, camera::WeakPerspective form,
                bool vertices = false, bool joints = false) {
  Decoded o;
  o.theta = theta;
  o.cam = theta.narrow(1, camera::kCamOffset, camera::kCamDim);
  o.pose = theta.narrow(1, camera::kPoseOffset, camera::kPoseDim);
  o.betas = theta.narrow(1, camera::kBetasOffset, camera::kBetasDim);
  body::SMPLOutputOptions what;
  what.vertices(vertices);
  what.keypoints(true);
  what.transforms(false);
  body::SMPLInput in;
  in.betas = o.betas;
  in.pose = o.pose;
  auto out = body.forward(in, what);
  o.joints = out.joints;
  o.keypoints = out.keypoints;
  o.rot = out.rot_mats;
  o.vertices = out.vertices;
  o.kp2d = camera::weak_perspective_project(o.keypoints, o.cam, form);
  return o;
}

/// δ_t = Σ_j c_tj·‖x̂_tj − Π J_j‖² (Eq. 14) → w_t = exp(−δ_t) (Eq. 13), without gradient.
at::Tensor frame_weights(const at::Tensor& kp2d, const at::Tensor& x, const at::Tensor& c) {
  auto delta = (c * (kp2d.detach() - x).pow(2).sum(-1)).sum(-1);
  return torch::exp(-delta);
}

void check_inputs(const at::Tensor& z, const at::Tensor& x, const at::Tensor& c, int64_t F) {
  SMPLCAP_CHECK(z.defined() && z.dim() == 2 && z.size(1) == F, ConfigError,
                "refine: features must be [N, ", F, "] (the regressor's feature size), got ",
                z.defined() ? z.sizes() : at::IntArrayRef{});
  const auto N = z.size(0);
  SMPLCAP_CHECK(N >= 1, ConfigError, "refine: no frames");
  SMPLCAP_CHECK(x.defined() && x.dim() == 3 && x.size(0) == N && x.size(1) == 19 && x.size(2) == 2, ConfigError,
                "refine: keypoints must be [N, 19, 2] with N = ", N, " (the features' frames), got ",
                x.defined() ? x.sizes() : at::IntArrayRef{});
  SMPLCAP_CHECK(c.defined() && c.dim() == 2 && c.size(0) == N && c.size(1) == 19, ConfigError,
                "refine: confidences must be [N, 19] with N = ", N, ", got ",
                c.defined() ? c.sizes() : at::IntArrayRef{});
  auto bad_frame = [](const at::Tensor& ok) -> int64_t {
    auto bad = (~ok).nonzero();
    return bad.size(0) ? bad[0][0].item<int64_t>() : -1;
  };
  auto xf = x.to(torch::kFloat), cf = c.to(torch::kFloat);
  const auto fx = bad_frame(torch::isfinite(xf).all(-1).all(-1));
  SMPLCAP_CHECK(fx < 0, ConfigError, "refine: keypoints of frame ", fx,
                " are not finite (NaN or inf); mark undetected joints with confidence 0 instead");
  const auto fc = bad_frame((torch::isfinite(cf) & (cf >= 0)).all(-1));
  SMPLCAP_CHECK(fc < 0, ConfigError, "refine: confidences of frame ", fc, " must be finite and >= 0");
  const auto fz = bad_frame(torch::isfinite(z.to(torch::kFloat)).all(-1));
  SMPLCAP_CHECK(fz < 0, ConfigError, "refine: features of frame ", fz, " are not finite");
  // Units: the keypoints are normalised crop coordinates, where the crop spans [-1, 1]. A detected
  // joint (confidence > 0) beyond kMaxCropCoordinate crop half-widths is not in those units: almost
  // surely image pixels passed straight in (read_openpose gives pixels).
  constexpr double kMaxCropCoordinate = 8;
  const auto far = (xf.abs() > kMaxCropCoordinate).any(-1) & (cf > 0);  // [N, 19]
  const auto ff = bad_frame(~far.any(-1));
  if (ff >= 0) {
    const auto j = far[ff].nonzero()[0][0].item<int64_t>();
    throw ConfigError(str("refine: keypoint ", j, " of frame ", ff, " is at (", xf[ff][j][0].item<float>(), ", ",
                          xf[ff][j][1].item<float>(),
                          "): the keypoints are normalised crop coordinates (the crop spans [-1, 1]), not image "
                          "pixels. Map pixel keypoints with their crop transforms first (camera::image_to_crop_points("
                          "pixels, crop_to_image); Python's refine_video(..., crop_to_image=A) takes pixels)"));
  }
}

/// Linear cross-fade weight of frame f in window [s, e) of an n-frame sequence.
double ramp(int64_t f, int64_t s, int64_t e, int64_t n, int64_t overlap) {
  const double o = double(overlap + 1);
  double w = 1.0;
  if (s > 0) w = std::min(w, double(f - s + 1) / o);
  if (e < n) w = std::min(w, double(e - f) / o);
  return std::max(w, 1e-6);
}

}  // namespace

std::vector<std::pair<int64_t, int64_t>> make_windows(int64_t n, int64_t window, int64_t overlap) {
  SMPLCAP_CHECK(window >= 2, ConfigError, "refine: window must be >= 2 frames, got ", window);
  SMPLCAP_CHECK(overlap >= 0 && overlap < window, ConfigError, "refine: overlap must be in [0, window), got ",
                overlap, " with window ", window);
  std::vector<std::pair<int64_t, int64_t>> w;
  if (n <= window) {
    w.emplace_back(0, n);
    return w;
  }
  const int64_t step = window - overlap;
  for (int64_t s = 0;; s += step) {
    if (s + window >= n) {
      w.emplace_back(n - window, n);
      break;
    }
    w.emplace_back(s, s + window);
  }
  return w;
}

VideoRefiner::VideoRefiner(nets::Hmr hmr, body::SMPL body, RefineOptions options)
    : hmr_(std::move(hmr)), body_(std::move(body)), options_(std::move(options)) {
  SMPLCAP_CHECK(!hmr_.is_empty(), ConfigError, "VideoRefiner: no generator");
}

at::Tensor VideoRefiner::decode(const at::Tensor& z) const {
  auto d = decoder_weights(hmr_, z.device());
  return decode_with(d, z.to(torch::kFloat), options_.shared_first_layer());
}

at::Tensor VideoRefiner::encode(const at::Tensor& frames) const {
  SMPLCAP_CHECK(frames.dim() == 4 && frames.size(1) == 3, ConfigError,
                "encode: frames must be [N, 3, S, S] (ImageNet-normalised crops), got ", frames.sizes());
  const int64_t N = frames.size(0), bs = std::max<int64_t>(1, options_.encode_batch());
  nets::Hmr hmr = hmr_;  // shares the module (a ModuleHolder copy)
  const bool was_training = hmr->is_training();
  hmr->eval();
  torch::NoGradGuard ng;
  const auto dev = hmr->encoder->conv1->weight.device();
  std::vector<at::Tensor> out;
  std::unique_ptr<Progress> progress;
  if (options_.progress()) progress = std::make_unique<Progress>("encoding", N, "frame");
  for (int64_t s = 0; s < N; s += bs) {
    const auto n = std::min(bs, N - s);
    out.push_back(hmr->encode(frames.narrow(0, s, n).to(dev, torch::kFloat)).to(torch::kCPU));
    if (progress) progress->advance(n);
  }
  if (progress) progress->finish();
  if (was_training) hmr->train();
  return torch::cat(out, 0);
}

RefineResult VideoRefiner::refine_frames(const at::Tensor& frames, const at::Tensor& keypoints,
                                         const at::Tensor& confidences) const {
  return refine(encode(frames), keypoints, confidences);
}

RefineResult VideoRefiner::refine(const at::Tensor& z_in, const at::Tensor& keypoints,
                                  const at::Tensor& confidences) const {
  const auto& o = options_;
  const int prev_threads = num_threads();
  if (o.threads() > 0) set_num_threads(int(o.threads()));
  struct Restore {
    int n;
    bool active;
    ~Restore() {
      if (active) set_num_threads(n);
    }
  } restore{prev_threads, o.threads() > 0};

  const auto dev = o.device();
  auto d = decoder_weights(hmr_, dev);
  check_inputs(z_in, keypoints, confidences, d.feature_dim);
  SMPLCAP_CHECK(o.iterations() >= 0, ConfigError, "refine: iterations must be >= 0, got ", o.iterations());
  SMPLCAP_CHECK(o.lr() > 0 && std::isfinite(o.lr()), ConfigError, "refine: lr must be > 0, got ", o.lr());
  const int64_t N = z_in.size(0);
  const bool use_height = std::isfinite(o.height()) && o.tpose_frame() >= 0;
  SMPLCAP_CHECK(o.tpose_frame() < N, ConfigError, "refine: tpose_frame ", o.tpose_frame(), " is outside the ", N,
                " frames");
  SMPLCAP_CHECK(std::isnan(o.height()) || (std::isfinite(o.height()) && o.height() > 0), ConfigError,
                "refine: height must be a finite number > 0 metres (or NaN: unknown), got ", o.height());
  const auto form = o.projection();
  auto body = body_.device() == dev && body_.dtype() == torch::kFloat ? body_ : body_.to(dev, torch::kFloat);

  auto z0 = z_in.detach().to(dev, torch::kFloat).contiguous();
  auto x = keypoints.detach().to(dev, torch::kFloat).contiguous();
  auto c = confidences.detach().to(dev, torch::kFloat).contiguous();

  // Initial (single-frame) decoding ẑ → Θ̂, its rotations and the frame weights w_t.
  Decoded init;
  at::Tensor R0, w0;
  {
    torch::NoGradGuard ng;
    init = body_of(body, decode_with(d, z0, o.shared_first_layer()), form);
    R0 = init.rot.clone();
    w0 = frame_weights(init.kp2d, x, c);
  }

  RefineResult res;
  res.windows = make_windows(N, o.window(), std::min(o.overlap(), o.window() - 1));
  const auto W = int64_t(res.windows.size()), T = o.iterations();
  auto curves = torch::zeros({W, T, 5}, torch::kDouble);
  auto z_sum = torch::zeros_like(z0);
  auto w_sum = torch::zeros({N, 1}, z0.options());
  auto z_cur = z0.clone();
  std::unique_ptr<Progress> progress;
  if (o.progress()) progress = std::make_unique<Progress>("refining", W * T, "it");
  for (int64_t wi = 0; wi < W; ++wi) {
    const auto [s, e] = res.windows[wi];
    const auto n = e - s;
    auto xw = x.narrow(0, s, n), cw = c.narrow(0, s, n), R0w = R0.narrow(0, s, n);
    auto ww = w0.narrow(0, s, n);
    const int64_t tpose = use_height && o.tpose_frame() >= s && o.tpose_frame() < e ? o.tpose_frame() - s : -1;
    // Frames shared with the previous window start from its refined codes (z_cur), so the two
    // windows agree closely there before the cross-fade.
    auto z = z_cur.narrow(0, s, n).clone().requires_grad_(true);
    torch::optim::SGD sgd({z}, torch::optim::SGDOptions(o.lr()).momentum(o.momentum()));
    std::vector<at::Tensor> rows;
    rows.reserve(size_t(T));
    for (int64_t it = 0; it < T; ++it) {
      sgd.zero_grad();
      auto dec = body_of(body, decode_with(d, z, o.shared_first_layer()), form);
      if (o.recompute_weights()) ww = frame_weights(dec.kp2d, xw, cw);
      // Eq. (11): confidence-weighted L1 reprojection error.
      auto l2d = (cw.unsqueeze(-1) * (xw - dec.kp2d).abs()).sum();
      // Eq. (12): stay near the initial decoding's rotations, weighted by w_t (Eq. 13-14): trusted where
      // it fitted the 2D well.
      auto linit = (ww.view({n, 1, 1, 1}) * (dec.rot - R0w).pow(2)).sum();
      // Eq. (15): 3D keypoints smooth in time.
      auto lsmooth = n > 1 ? (dec.keypoints.narrow(0, 1, n - 1) - dec.keypoints.narrow(0, 0, n - 1)).pow(2).sum()
                           : torch::zeros({}, z.options());
      // Eq. (16): height of the T-pose frame's shape, Eq. (7)'s loss (the difference in cm; heights
      // are given in metres). In m² the paper's weight 25 made the term ~1e4 times weaker than the
      // 2D term and it moved f_h by < 0.1 mm; in cm² it brings f_h within 0.2 cm of the given
      // height (bench/video_accuracy.py, docs/video.md).
      auto lh = tpose >= 0 ? losses::height(body.height(dec.betas.narrow(0, tpose, 1)).reshape({1}),
                                            torch::full({1}, o.height(), z.options()))
                                 .sum()
                           : torch::zeros({}, z.options());
      auto total = o.weight_2d() * l2d + o.weight_init() * linit + o.weight_smooth() * lsmooth;
      if (tpose >= 0) total = total + o.weight_height() * lh;
      rows.push_back(torch::stack({l2d, linit, lsmooth, lh, total}).detach());
      total.backward();
      sgd.step();
      if (progress) progress->advance();
    }
    if (T > 0) curves[wi].copy_(torch::stack(rows).to(torch::kCPU, torch::kDouble));
    // Cross-fade the windows' Z over their overlaps (no seam), then decode once.
    std::vector<float> ramp_w(static_cast<size_t>(n));
    for (int64_t f = 0; f < n; ++f) ramp_w[size_t(f)] = float(ramp(s + f, s, e, N, o.overlap()));
    auto rw = torch::tensor(ramp_w).to(dev).view({n, 1});
    z_sum.narrow(0, s, n).add_(z.detach() * rw);
    z_cur.narrow(0, s, n).copy_(z.detach());
    w_sum.narrow(0, s, n).add_(rw);
  }
  if (progress) progress->finish();
  auto zr = z_sum / w_sum;

  torch::NoGradGuard ng;
  auto fin = body_of(body, decode_with(d, zr, o.shared_first_layer()), form, o.vertices());
  auto cpu = [](const at::Tensor& t) { return t.defined() ? t.detach().to(torch::kCPU).contiguous() : t; };
  res.theta = cpu(fin.theta);
  res.theta_init = cpu(init.theta);
  res.poses = cpu(fin.pose);
  res.poses_init = cpu(init.pose);
  res.betas = cpu(fin.betas);
  res.betas_init = cpu(init.betas);
  res.cameras = cpu(fin.cam);
  res.cameras_init = cpu(init.cam);
  res.joints = cpu(fin.joints);
  res.joints_init = cpu(init.joints);
  res.keypoints = cpu(fin.keypoints);
  res.keypoints_init = cpu(init.keypoints);
  res.keypoints_2d = cpu(fin.kp2d);
  res.keypoints_2d_init = cpu(init.kp2d);
  res.vertices = cpu(fin.vertices);
  res.z = cpu(zr);
  res.z_init = cpu(z0);
  res.frame_weights = cpu(w0);
  auto col = [&](int k) { return curves.select(2, k).to(torch::kFloat).contiguous(); };
  res.losses = {col(0), col(1), col(2), col(3), col(4)};
  if (o.tpose_frame() >= 0) {
    res.height_init = body.height(init.betas.narrow(0, o.tpose_frame(), 1)).item<double>();
    res.height_refined = body.height(fin.betas.narrow(0, o.tpose_frame(), 1)).item<double>();
  }
  return res;
}

}  // namespace smplcap::video
