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
  std::lock_guard<std::mutex> lock(fused_.mutex);
  fused_.net = FusedResNet();
  fused_.key = -1;
}

void HmrImpl::load_encoder_weights(const std::string& path) {
  auto dict = read_state_dict(path);
  load_state_dict(*encoder, dict, /*strict=*/true, {"fc."}, path);
  std::lock_guard<std::mutex> lock(fused_.mutex);
  fused_.key = -1;
}

int64_t HmrImpl::weights_key() const {
  // Tensor version counters change on every in-place update (optimiser steps, load_state_dict,
  // copy_), so their sum plus the storage address of the first weight identifies the weights.
  int64_t key = reinterpret_cast<int64_t>(encoder->conv1->weight.data_ptr());
  for (const auto& p : encoder->parameters()) key += int64_t(p._version());
  for (const auto& b : encoder->buffers()) key += int64_t(b._version());
  return key;
}

namespace {
/// torch's Python name of a dtype ("float32", "uint8"), for messages Python users read.
std::string dtype_name(c10::ScalarType t) {
  switch (t) {
    case c10::kFloat: return "float32";
    case c10::kDouble: return "float64";
    case c10::kHalf: return "float16";
    case c10::kBFloat16: return "bfloat16";
    case c10::kByte: return "uint8";
    case c10::kChar: return "int8";
    case c10::kShort: return "int16";
    case c10::kInt: return "int32";
    case c10::kLong: return "int64";
    case c10::kBool: return "bool";
    default: return c10::toString(t);
  }
}
}  // namespace

at::Tensor HmrImpl::encode(const at::Tensor& images) {
  SMPLCAP_CHECK(images.defined() && images.dim() == 4 && images.size(1) == 3, ConfigError,
                "Hmr: the images argument is [B, 3, S, S] float RGB (ImageNet-normalised), got ",
                images.defined() ? smplcap::str(images.sizes()) : std::string("an undefined tensor"));
  const auto& w = encoder->conv1->weight;
  SMPLCAP_CHECK(images.is_floating_point(), ConfigError, "Hmr: the images argument is ", dtype_name(images.scalar_type()),
                "; the network takes ImageNet-normalised float RGB of its own dtype (", dtype_name(w.scalar_type()),
                "). For raw uint8 pictures use predict() or crop_image(), which crop and normalise them");
  SMPLCAP_CHECK(images.scalar_type() == w.scalar_type(), ConfigError, "Hmr: the images argument is ",
                dtype_name(images.scalar_type()), " but the network's weights are ", dtype_name(w.scalar_type()),
                ": convert the images (x.to(", dtype_name(w.scalar_type()), ")) or the network (.to(",
                dtype_name(images.scalar_type()), "))");
  SMPLCAP_CHECK(images.device() == w.device(), ConfigError, "Hmr: the images argument is on ", images.device(),
                " but the network is on ", w.device(), ": move one of them (.to(device))");
  const bool no_grad = c10::InferenceMode::is_enabled() || !at::GradMode::is_enabled();
  if (options.fused_inference() && !is_training() && no_grad) {
    FusedResNet net;
    {
      std::lock_guard<std::mutex> lock(fused_.mutex);
      const auto key = weights_key();
      if (fused_.net.empty() || key != fused_.key) {
        fused_.net = encoder->fuse(/*channels_last=*/true);
        fused_.key = key;
      }
      net = fused_.net;  // the tensors' handles: another thread may replace the cache meanwhile
    }
    return net.forward(images);
  }
  return encoder->forward(images);
}

RegressorOutput HmrImpl::decode(const at::Tensor& z, const at::Tensor& init) { return regressor->forward(z, init); }

at::Tensor HmrImpl::forward(const at::Tensor& images) { return decode(encode(images)).theta; }

// --- inference -----------------------------------------------------------------------------------


namespace {
/// Units of a person box: image pixels, (x0, y0) top-left, (x1, y1) bottom-right, on the W × H image.
void check_person_box(const camera::Box& b, int64_t W, int64_t H) {
  const std::string text = smplcap::str("person box (x0, y0, x1, y1) = (", b.x0, ", ", b.y0, ", ", b.x1, ", ", b.y1, ")");
  SMPLCAP_CHECK(std::isfinite(b.x0) && std::isfinite(b.y0) && std::isfinite(b.x1) && std::isfinite(b.y1), ConfigError,
                "predict(): the ", text, " is not finite");
  SMPLCAP_CHECK(b.x1 > b.x0 && b.y1 > b.y0, ConfigError, "predict(): the ", text,
                " is inverted or empty: it is (left, top, right, bottom) in image pixels, with x1 > x0 and y1 > y0");
  const bool fractions = b.x0 >= 0 && b.y0 >= 0 && b.x1 <= 1.0 && b.y1 <= 1.0;
  SMPLCAP_CHECK(!(fractions && W > 16 && H > 16), ConfigError, "predict(): the ", text,
                " looks like fractions of the image: boxes are image pixels (multiply by the image size, ", W, " x ", H,
                ")");
  SMPLCAP_CHECK(b.x1 > 0 && b.y1 > 0 && b.x0 < double(W) && b.y0 < double(H), ConfigError, "predict(): the ", text,
                " lies outside the ", W, " x ", H, " image (boxes are image pixels)");
}
}  // namespace

Crop HmrImpl::crop_image(const at::Tensor& image_in, const PersonHint& hint, const CropOptions& crop_in) const {
  const CropOptions crop = crop_options(crop_in);
  // uint8 RGB [H, W, 3] (the training path's pixels; io::read_image and io::FrameReader give it);
  // float [3, H, W] RGB as it is.
  at::Tensor image = image_in;
  if (image.scalar_type() == torch::kUInt8) {
    SMPLCAP_CHECK(image.dim() == 3 && image.size(2) == 3, ConfigError,
                  "uint8 images must be [H, W, 3] RGB, got ", image.sizes());
    image = image.cpu().contiguous();
  } else {
    SMPLCAP_CHECK(image.dim() == 3 && image.size(0) == 3, ConfigError,
                  "float images must be [3, H, W] RGB in [0, 1], got ", image.sizes());
  }
  camera::Box box;
  if (hint.box.defined()) {
    auto b = hint.box.to(torch::kCPU, torch::kDouble).reshape({-1});
    SMPLCAP_CHECK(b.numel() == 4, ConfigError, "a person box is [x0, y0, x1, y1], got ", hint.box.sizes());
    box = {b[0].item<double>(), b[1].item<double>(), b[2].item<double>(), b[3].item<double>()};
    check_person_box(box, image.scalar_type() == torch::kUInt8 ? image.size(1) : image.size(2),
                     image.scalar_type() == torch::kUInt8 ? image.size(0) : image.size(1));
  } else {
    SMPLCAP_CHECK(hint.keypoints.defined() && hint.keypoints.dim() == 2 && hint.keypoints.size(1) >= 2,
                  ConfigError, "predict() needs a box [4] or keypoints [J, 2|3] per image");
    auto kb = camera::keypoint_box(hint.keypoints);
    SMPLCAP_CHECK(kb.has_value(), ConfigError,
                  "predict() needs at least 2 visible keypoints (confidence > 0, not at (0, 0)) spanning a box");
    box = *kb;
  }
  // SPEC.md §5: scale so the box diagonal is 150/224 of S (150 px at 224), crop S × S around the box
  // centre, aspect kept (camera::box_diagonal_px).
  Crop out;
  out.transform = camera::crop_transform_for_box(box, crop);
  out.image = camera::crop_image(image, out.transform, crop);
  out.center = torch::tensor({0.5 * (box.x0 + box.x1), 0.5 * (box.y0 + box.y1)}, torch::kDouble);
  out.scale = out.transform.A[4];
  return out;
}

CropOptions HmrImpl::crop_options(CropOptions crop) const {
  crop.crop_size(options.input_size());
  return crop;
}

Prediction HmrImpl::predict(const std::vector<at::Tensor>& images, const std::vector<PersonHint>& hints,
                            const PredictOptions& o) {
  const body::SMPL* smpl = o.smpl();
  const bool vertices = o.vertices();
  SMPLCAP_CHECK(!vertices || smpl, ConfigError, "predict(): vertices need a body model (PredictOptions::smpl)");
  SMPLCAP_CHECK(!images.empty(), ConfigError, "predict() needs at least one image");
  SMPLCAP_CHECK(images.size() == hints.size(), ConfigError, "predict() needs one box or keypoint set per image (",
                images.size(), " images, ", hints.size(), " hints)");
  const bool was_training = is_training();
  eval();
  Prediction p;
  try {
    std::vector<at::Tensor> crops, centers;
    std::vector<double> scales;
    at::Tensor to_image = torch::empty({static_cast<int64_t>(images.size()), 2, 3}, torch::kDouble);
    for (size_t i = 0; i < images.size(); ++i) {
      Crop c = crop_image(images[i], hints[i], o.crop());
      crops.push_back(c.image);
      centers.push_back(c.center);
      scales.push_back(c.scale);
      const auto M = c.transform.normalized_to_image_matrix();
      for (int k = 0; k < 6; ++k) to_image[static_cast<int64_t>(i)][k / 3][k % 3] = M[static_cast<size_t>(k)];
    }
    p.crop_to_image = to_image;
    c10::InferenceMode guard;
    const auto& w = encoder->conv1->weight;
    p.crops = torch::stack(crops).to(w.device(), w.scalar_type());
    p.crop_center = torch::stack(centers).to(torch::kFloat);
    p.crop_scale = torch::tensor(scales, torch::kDouble).to(torch::kFloat);
    p.theta = forward(p.crops).to(torch::kCPU, torch::kFloat);
    p.cam = camera::theta_cam(p.theta);
    p.pose = camera::theta_pose(p.theta);
    p.betas = camera::theta_betas(p.theta);
    if (smpl) {
      body::SMPLInput in;
      in.pose = p.pose.to(smpl->device(), smpl->dtype());
      in.betas = p.betas.to(smpl->device(), smpl->dtype());
      body::SMPLOutputOptions what;
      what.vertices(vertices);
      what.transforms(false);
      auto out = smpl->forward(in, what);
      p.joints = out.joints.to(torch::kCPU, torch::kFloat);
      p.keypoints3d = out.keypoints.to(torch::kCPU, torch::kFloat);
      if (vertices) p.vertices = out.vertices.to(torch::kCPU, torch::kFloat);
      p.keypoints_crop = camera::weak_perspective_project(p.keypoints3d, p.cam, options.projection());
      // normalised crop [−1, 1] → image pixels through each crop's map (camera/crop.h).
      auto M = p.crop_to_image.to(torch::kFloat);
      p.keypoints2d = torch::matmul(p.keypoints_crop, M.narrow(2, 0, 2).transpose(1, 2)) + M.select(2, 2).unsqueeze(1);
    }
  } catch (...) {
    train(was_training);
    throw;
  }
  train(was_training);
  return p;
}

}  // namespace smplcap::nets
