// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The HMR-style generator G (SPEC.md §3, paper Figure 3): encoder E (ResNet) → Z [B, F] →
/// decoder f_d (3-iteration regressor) → Θ [B, 85], plus single-image inference (SPEC.md §5).
///
/// The encode/decode split is what the video refinement (Section 2.2) needs: it encodes every
/// frame once and then optimises Z through decode() with all weights frozen.
///
/// Example:
/// \code
///   smplcap::nets::Hmr hmr(smplcap::nets::HmrOptions().encoder_weights("resnet50.pth"));
///   hmr->eval();
///   auto z = hmr->encode(images);         // [B, 2048]; images as a torchvision ResNet takes them
///   auto theta = hmr->decode(z).theta;    // [B, 85]
///   smplcap::body::SMPL smpl("SMPL_NEUTRAL.pkl");
///   auto res = hmr->predict({image}, smpl, smplcap::nets::PersonHint::from_box(x0, y0, x1, y1));
/// \endcode
/// `Hmr` is a `ModuleHolder` (a shared pointer): copying it shares the weights.
///
/// Threads: in eval mode without autograd, encode(), decode(), forward() and predict() may be
/// called from several threads at once on one network (the folded-encoder cache is locked);
/// training, train()/eval() switches and weight updates must not run concurrently with them.
#pragma once

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/camera/crop.h"
#include "smplcap/camera/projection.h"
#include "smplcap/nets/regressor.h"
#include "smplcap/nets/resnet.h"
#include "smplcap/nets/theta.h"

namespace smplcap::nets {

struct HmrOptions {
  /// ResNet depth of the encoder: 18, 34 or 50.
  TORCH_ARG(int64_t, depth) = 50;
  /// Network input size (square crop), 224 as in the paper.
  TORCH_ARG(int64_t, input_size) = 224;
  /// Regressor iterations (3 in the paper).
  TORCH_ARG(int64_t, iterations) = 3;
  /// Mean parameters file (see load_mean_theta); empty = the documented default.
  TORCH_ARG(std::string, mean_params) = "";
  /// A torchvision ResNet state dict (`.pth`, or `.npz` / `.pt` written by import-weights) to
  /// initialise the encoder with; empty = random (torchvision's initialisation).
  TORCH_ARG(std::string, encoder_weights) = "";
  /// In eval mode without autograd, run the encoder's batch-norm-folded channels-last copy.
  TORCH_ARG(bool, fused_inference) = true;
  /// Camera form used by predict() (SPEC.md §2 decision).
  TORCH_ARG(camera::WeakPerspective, projection) = camera::WeakPerspective::Paper;
};

/// Where the person is in an image, for predict(): a box, or 2D keypoints whose bounding box is
/// used (SPEC.md §5).
struct PersonHint {
  /// [4] = x0, y0, x1, y1 in image pixels; or undefined.
  at::Tensor box;
  /// [J, 2] or [J, 3] (x, y[, confidence]) in image pixels; points with confidence ≤ 0 or at
  /// (0, 0) are ignored.
  at::Tensor keypoints;
  static PersonHint from_box(double x0, double y0, double x1, double y1);
  static PersonHint from_keypoints(const at::Tensor& keypoints);
};

/// Crop settings of predict(): the one crop of camera/crop.h (SPEC.md §5 preprocessing), the same
/// that training uses (data::SampleOptions::crop).
using CropOptions = camera::CropOptions;

/// What predict() computes besides Θ.
struct PredictOptions {
  /// The body model for joints, keypoints (3D and projected) and vertices; none: Θ and the crop only.
  using BodyModel = const body::SMPL*;
  TORCH_ARG(BodyModel, smpl) = nullptr;
  /// Also the mesh [B, N, 3] (needs `smpl`).
  TORCH_ARG(bool, vertices) = false;
  /// The crop (its side is always the network's input size; see crop_options()).
  TORCH_ARG(CropOptions, crop) = {};
};

/// The network input for one image and where it came from (crop_image()).
struct Crop {
  at::Tensor image;                 ///< [3, S, S] float32 RGB, ImageNet-normalised (per the options)
  camera::CropTransform transform;  ///< image pixels → crop pixels
  at::Tensor center;                ///< [2] float64 box centre in image pixels
  double scale = 1;                 ///< image → crop scale factor
};

/// Everything predict() returns, batched over the images.
struct Prediction {
  at::Tensor theta;           ///< [B, 85]
  at::Tensor cam;             ///< [B, 3] = s, tx, ty (normalised crop coordinates)
  at::Tensor pose;            ///< [B, 72] axis-angle, global orientation first
  at::Tensor betas;           ///< [B, 10]
  at::Tensor joints;          ///< [B, 24, 3] SMPL joints (undefined without a body model)
  at::Tensor keypoints3d;     ///< [B, 19, 3] LSP-14 + 5 face
  at::Tensor keypoints_crop;  ///< [B, 19, 2] projected, normalised crop coordinates in [−1, 1]
  at::Tensor keypoints2d;     ///< [B, 19, 2] projected, original image pixels
  at::Tensor vertices;        ///< [B, N, 3] when requested
  at::Tensor crops;           ///< [B, 3, S, S] the network input (ImageNet-normalised)
  at::Tensor crop_center;     ///< [B, 2] box centre in image pixels
  at::Tensor crop_scale;      ///< [B] image → crop scale factor
  at::Tensor crop_to_image;   ///< [B, 2, 3] float64 normalised crop → image pixels: x = M[:, :2]·n + M[:, 2]
};

/// What a checkpoint says it was trained on: the trainer records it in every checkpoint
/// (meta "trained_on", nets/checkpoint.h's training_record); HmrImpl::load() fills
/// HmrImpl::trained_on. Capture warns with it (video/capture.h).
struct TrainingRecord {
  bool known = false;                   ///< false: the checkpoint records nothing (older, or not a trainer's)
  std::string checkpoint;               ///< the file it was read from
  std::string body_model;               ///< the training's body model (file, or "synthetic")
  std::string body_model_hash;          ///< its body::SMPL::hash()
  bool synthetic_renders_only = false;  ///< every training image set was make-synthetic-data's renders
};

class HmrImpl : public torch::nn::Cloneable<HmrImpl> {
 public:
  explicit HmrImpl(const HmrOptions& options = {});
  void reset() override;

  /// images [B, 3, S, S] float RGB, ImageNet-normalised → Z [B, F] (F = 2048 for ResNet-50).
  /// In eval mode with autograd off (NoGradGuard / InferenceMode) and fused_inference, runs the
  /// batch-norm-folded copy of the encoder (rebuilt automatically when the weights change).
  at::Tensor encode(const at::Tensor& images);
  /// Z [B, F] → Θ after the regressor's iterations (and each iteration's Θ); `init` [B, 85]
  /// optionally replaces the mean as the starting point.
  RegressorOutput decode(const at::Tensor& z, const at::Tensor& init = {});
  /// decode(encode(images)).theta: [B, 3, S, S] → [B, 85].
  at::Tensor forward(const at::Tensor& images);

  /// Single-image inference (SPEC.md §5). `images`: each either uint8 [H, W, 3] RGB (as
  /// io::read_image and io::FrameReader give it; flip a cv::imread BGR matrix first) or float
  /// [3, H, W] RGB in [0, 1]. One hint per image.
  /// Runs in eval mode without autograd; the module's train/eval state is restored after. Crops
  /// at the network's input size (see crop_image()).
  Prediction predict(const std::vector<at::Tensor>& images, const std::vector<PersonHint>& hints,
                     const PredictOptions& options = {});

  /// Builds the network input for one image (same input forms as predict()): the person box of
  /// `hint` through camera::crop_transform_for_box and camera::crop_image, exactly the crop the
  /// training samples get (data/preprocess) for the same keypoints. The crop's side is always
  /// this network's `input_size` (a checkpoint trained at 128 px crops at 128 px);
  /// `crop.crop_size()` is not consulted, and an unset box diagonal is 150/224 of it (camera::box_diagonal_px).
  Crop crop_image(const at::Tensor& image, const PersonHint& hint, const CropOptions& crop = {}) const;
  /// `crop` with its side set to this network's input size: the crop options predict() and
  /// crop_image() use.
  CropOptions crop_options(CropOptions crop = {}) const;

  /// Loads a torchvision state dict into the encoder (see nets/weights.h).
  void load_encoder_weights(const std::string& path);

  /// Creates an Hmr from a checkpoint written by save_checkpoint() (nets/checkpoint.h).
  static std::shared_ptr<HmrImpl> load(const std::string& checkpoint_path);

  HmrOptions options;
  TrainingRecord trained_on;  ///< from the checkpoint load() read (not known for a network built in memory)
  ResNet encoder{nullptr};
  Regressor regressor{nullptr};

 private:
  int64_t weights_key() const;
  /// The batch-norm-folded encoder of the last weights seen, shared by concurrent encode() calls
  /// (the mutex guards the check and the rebuild; a copy — clone() — starts with an empty cache).
  struct FusedCache {
    std::mutex mutex;
    FusedResNet net;
    int64_t key = -1;
    FusedCache() = default;
    FusedCache(const FusedCache&) {}
    FusedCache& operator=(const FusedCache&) { return *this; }
  };
  FusedCache fused_;
};
TORCH_MODULE(Hmr);

/// ImageNet normalisation constants (RGB) used by torchvision (defined in camera/crop.h).
using camera::kImagenetMean;
using camera::kImagenetStd;

}  // namespace smplcap::nets
