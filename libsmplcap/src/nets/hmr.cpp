// SPDX-License-Identifier: BSD-3-Clause
// The generator G = f_d ∘ E (SPEC.md §3) and single-image inference (SPEC.md §5).
#include "smplcap/nets/hmr.h"

#include <torch/torch.h>

#include <cmath>

#include "smplcap/core/allocator.h"
#include "smplcap/core/error.h"
#include "smplcap/nets/weights.h"

namespace smplcap::nets {

PersonHint PersonHint::from_box(double x0, double y0, double x1, double y1) {
  PersonHint h;
  h.box = torch::tensor({x0, y0, x1, y1}, torch::kDouble);
  return h;
}

PersonHint PersonHint::from_keypoints(const at::Tensor& keypoints) {
  PersonHint h;
  h.keypoints = keypoints;
  return h;
}

HmrImpl::HmrImpl(const HmrOptions& options_) : options(options_) {
  enable_caching_allocator_by_default();  // the fast path by default (core/allocator.h)
  reset();
}

void HmrImpl::reset() {
  encoder = register_module("encoder", ResNet(ResNetOptions().depth(options.depth()).input_size(options.input_size())));
  regressor = register_module(
      "regressor", Regressor(RegressorOptions().feature_dim(encoder->feature_dim()).iterations(options.iterations())));
  regressor->set_mean(load_mean_theta(options.mean_params()));
  if (!options.encoder_weights().empty()) load_encoder_weights(options.encoder_weights());
  fused_ = FusedResNet();
  fused_key_ = -1;
}

void HmrImpl::load_encoder_weights(const std::string& path) {
  auto dict = read_state_dict(path);
  load_state_dict(*encoder, dict, /*strict=*/true, {"fc."}, path);
  fused_key_ = -1;
}

int64_t HmrImpl::weights_key() const {
  // Tensor version counters change on every in-place update (optimiser steps, load_state_dict,
  // copy_), so their sum plus the storage address of the first weight identifies the weights.
  int64_t key = reinterpret_cast<int64_t>(encoder->conv1->weight.data_ptr());
  for (const auto& p : encoder->parameters()) key += int64_t(p._version());
  for (const auto& b : encoder->buffers()) key += int64_t(b._version());
  return key;
}

at::Tensor HmrImpl::encode(const at::Tensor& images) {
  SMPLCAP_CHECK(images.dim() == 4 && images.size(1) == 3, ConfigError,
                "encode() takes images [B, 3, H, W], got ", images.sizes());
  const bool no_grad = c10::InferenceMode::is_enabled() || !at::GradMode::is_enabled();
  if (options.fused_inference() && !is_training() && no_grad &&
      images.device() == encoder->conv1->weight.device() &&
      images.scalar_type() == encoder->conv1->weight.scalar_type()) {
    const auto key = weights_key();
    if (fused_.empty() || key != fused_key_) {
      fused_ = encoder->fuse(/*channels_last=*/true);
      fused_key_ = key;
    }
    return fused_.forward(images);
  }
  return encoder->forward(images);
}

RegressorOutput HmrImpl::decode(const at::Tensor& z, const at::Tensor& init) { return regressor->forward(z, init); }

at::Tensor HmrImpl::forward(const at::Tensor& images) { return decode(encode(images)).theta; }

// --- inference -----------------------------------------------------------------------------------

namespace {
/// Float RGB [3, H, W] in [0, 1] from uint8 BGR [H, W, 3] or float [3, H, W].
at::Tensor to_rgb_float(const at::Tensor& image) {
  if (image.scalar_type() == torch::kUInt8) {
    SMPLCAP_CHECK(image.dim() == 3 && image.size(2) == 3, ConfigError,
                  "uint8 images must be [H, W, 3] BGR, got ", image.sizes());
    return image.flip({2}).permute({2, 0, 1}).to(torch::kFloat).div_(255.0);
  }
  SMPLCAP_CHECK(image.dim() == 3 && image.size(0) == 3, ConfigError,
                "float images must be [3, H, W] RGB in [0, 1], got ", image.sizes());
  return image.to(torch::kFloat);
}
}  // namespace

at::Tensor HmrImpl::crop_image(const at::Tensor& image_in, const PersonHint& hint, at::Tensor& center,
                               double& scale, const CropOptions& crop) const {
  auto image = to_rgb_float(image_in.cpu());
  const auto H = image.size(1), W = image.size(2);
  double x0, y0, x1, y1;
  if (hint.box.defined()) {
    auto b = hint.box.to(torch::kDouble).reshape({-1});
    SMPLCAP_CHECK(b.numel() == 4, ConfigError, "a person box is [x0, y0, x1, y1], got ", hint.box.sizes());
    x0 = b[0].item<double>(), y0 = b[1].item<double>(), x1 = b[2].item<double>(), y1 = b[3].item<double>();
  } else {
    SMPLCAP_CHECK(hint.keypoints.defined() && hint.keypoints.dim() == 2 && hint.keypoints.size(1) >= 2,
                  ConfigError, "predict() needs a box [4] or keypoints [J, 2|3] per image");
    auto k = hint.keypoints.to(torch::kDouble);
    auto xy = k.narrow(1, 0, 2);
    auto valid = (xy.abs().sum(1) > 0);
    if (k.size(1) >= 3) valid = valid & (k.select(1, 2) > 0);
    auto pts = xy.index({valid});
    SMPLCAP_CHECK(pts.size(0) >= 2, ConfigError, "predict() needs at least 2 visible keypoints, got ",
                  pts.size(0));
    auto lo = std::get<0>(pts.min(0)), hi = std::get<0>(pts.max(0));
    x0 = lo[0].item<double>(), y0 = lo[1].item<double>(), x1 = hi[0].item<double>(), y1 = hi[1].item<double>();
  }
  const double diag = std::hypot(x1 - x0, y1 - y0);
  SMPLCAP_CHECK(diag > 1e-6, ConfigError, "the person box is empty");
  // SPEC.md §5: scale so the box diagonal is 150 px, crop S × S around the box centre, aspect kept.
  scale = crop.target_diagonal() / diag;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  center = torch::tensor({cx, cy}, torch::kDouble);
  const auto S = crop.crop_size();
  // Continuous pixel coordinates (pixel i covers [i, i+1)): crop u = (x − cx)·scale + S/2.
  auto u = torch::arange(S, torch::kDouble) + 0.5;
  auto gx = ((u - S / 2.0) / scale + cx) / double(W) * 2.0 - 1.0;
  auto gy = ((u - S / 2.0) / scale + cy) / double(H) * 2.0 - 1.0;
  auto grid = torch::stack({gx.view({1, S}).expand({S, S}), gy.view({S, 1}).expand({S, S})}, -1)
                  .unsqueeze(0)
                  .to(torch::kFloat);
  namespace F = torch::nn::functional;
  auto out = F::grid_sample(image.unsqueeze(0), grid,
                            F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kZeros).align_corners(false))
                 .squeeze(0);
  auto mean = torch::tensor({kImagenetMean[0], kImagenetMean[1], kImagenetMean[2]}).view({3, 1, 1});
  auto std = torch::tensor({kImagenetStd[0], kImagenetStd[1], kImagenetStd[2]}).view({3, 1, 1});
  return (out - mean) / std;
}

Prediction HmrImpl::predict(const std::vector<at::Tensor>& images, const std::vector<PersonHint>& hints,
                            const body::SMPL* smpl, bool vertices, const CropOptions& crop) {
  SMPLCAP_CHECK(!images.empty(), ConfigError, "predict() needs at least one image");
  SMPLCAP_CHECK(images.size() == hints.size(), ConfigError, "predict() needs one box or keypoint set per image (",
                images.size(), " images, ", hints.size(), " hints)");
  SMPLCAP_CHECK(crop.crop_size() == options.input_size(), ConfigError, "crop size ", crop.crop_size(),
                " differs from the network input size ", options.input_size());
  const bool was_training = is_training();
  eval();
  Prediction p;
  try {
    std::vector<at::Tensor> crops, centers;
    std::vector<double> scales;
    for (size_t i = 0; i < images.size(); ++i) {
      at::Tensor c;
      double s = 1;
      crops.push_back(crop_image(images[i], hints[i], c, s, crop));
      centers.push_back(c);
      scales.push_back(s);
    }
    c10::InferenceMode guard;
    const auto& w = encoder->conv1->weight;
    p.crops = torch::stack(crops).to(w.device(), w.scalar_type());
    p.crop_center = torch::stack(centers).to(torch::kFloat);
    p.crop_scale = torch::tensor(scales, torch::kDouble).to(torch::kFloat);
    p.theta = forward(p.crops).to(torch::kCPU, torch::kFloat);
    p.cam = theta_cam(p.theta);
    p.pose = theta_pose(p.theta);
    p.betas = theta_betas(p.theta);
    if (smpl) {
      body::SMPLInput in;
      in.pose = p.pose.to(smpl->device(), smpl->dtype());
      in.betas = p.betas.to(smpl->device(), smpl->dtype());
      body::SMPLOutputOptions what;
      what.vertices = vertices;
      what.transforms = false;
      auto out = smpl->forward(in, what);
      p.joints = out.joints.to(torch::kCPU, torch::kFloat);
      p.keypoints3d = out.keypoints.to(torch::kCPU, torch::kFloat);
      if (vertices) p.vertices = out.vertices.to(torch::kCPU, torch::kFloat);
      p.keypoints_crop = camera::weak_perspective_project(p.keypoints3d, p.cam, options.projection());
      // normalised crop [−1, 1] → crop pixels u = (n + 1)·S/2 → image x = (u − S/2)/scale + centre
      const double half = crop.crop_size() / 2.0;
      p.keypoints2d = p.keypoints_crop * half / p.crop_scale.view({-1, 1, 1}) + p.crop_center.unsqueeze(1);
    }
  } catch (...) {
    train(was_training);
    throw;
  }
  train(was_training);
  return p;
}

}  // namespace smplcap::nets
