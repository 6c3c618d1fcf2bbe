// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Video refinement in the generator's latent space (SPEC.md §6, paper Section 2.2, Eq. 11–17).
///
/// Every frame is encoded once, Z = {z_1..z_N} (z_t ∈ R^F, F = 2048 for ResNet-50). With every
/// network weight frozen, Z is optimised by SGD so that the decoded Θ_t = f_d(z_t) explains the
/// 2D detections while staying close to the initial decoding and smooth in time:
///
///   loss = w_2d·loss_2d + w_init·loss_3d_init + w_smooth·loss_smooth + 1_h·w_h·loss_height   (Eq. 17)
///   loss_2d      = Σ_t Σ_j c_tj·|x̂_tj − Π[J_j(f_d(z_t))]|₁                                (Eq. 11)
///   loss_3d_init = Σ_t w_t·‖R(θ̂_t) − R([f_d(z_t)]_θ)‖²                                    (Eq. 12)
///     with w_t = exp(−δ_t), δ_t = Σ_j c_tj·‖x̂_tj − Π J_j(f_d(ẑ_t))‖²                       (Eq. 13–14)
///   loss_smooth  = Σ_t Σ_j ‖J_j(f_d(z_t)) − J_j(f_d(z_{t+1}))‖²                              (Eq. 15)
///   loss_height  = (f_h(β(f_d(z_tpose))) − height*)², Δh in cm (losses::height, Eq. 7)      (Eq. 16)
///
/// J_j are the 19 keypoints (LSP-14 + 5 face) of the joints-only SMPL path (no full mesh), Π the
/// weak-perspective camera of Eq. (3), R(·) Rodrigues' rotation matrices of the 24 joints.
///
/// Speed (docs/video.md): the first regressor layer's encoder part W_z·z + b is computed once per
/// optimisation iteration and shared by the three regressor iterations; weights are detached
/// copies (no weight gradients); joints and keypoints come without vertices.
///
/// Example:
/// \code
///   smplcap::nets::Hmr hmr = ...;                 // trained generator
///   smplcap::body::SMPL body("SMPL_NEUTRAL.pkl");
///   smplcap::video::VideoRefiner refiner(hmr, body, smplcap::video::RefineOptions().height(1.75).tpose_frame(0));
///   auto res = refiner.refine(z, keypoints, confidences);   // z [N, 2048], keypoints [N, 19, 2], conf [N, 19]
///   res.theta;   // [N, 85] refined; res.theta_init the single-frame decoding
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>
#include <torch/arg.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/camera/projection.h"
#include "smplcap/nets/hmr.h"

namespace smplcap::video {

/// Options of the refinement. Defaults are the paper's (SPEC.md §6).
struct RefineOptions {
  TORCH_ARG(double, weight_2d) = 10.0;      ///< w_2d of Eq. (17)
  TORCH_ARG(double, weight_init) = 100.0;   ///< w_init (loss_3d_init)
  TORCH_ARG(double, weight_smooth) = 25.0;  ///< w_smooth
  TORCH_ARG(double, weight_height) = 25.0;  ///< w_h (only when height and tpose_frame are given); on (Δh in cm)²
  TORCH_ARG(double, lr) = 1e-3;             ///< SGD learning rate
  TORCH_ARG(double, momentum) = 0.0;        ///< SGD momentum (the paper: plain SGD)
  TORCH_ARG(int64_t, iterations) = 100;     ///< optimisation iterations per window
  /// Frames per window (the paper optimises up to 1000 frames at once).
  TORCH_ARG(int64_t, window) = 1000;
  /// Frames shared by consecutive windows; their Z is cross-faded linearly (no seam). < window.
  TORCH_ARG(int64_t, overlap) = 100;
  /// false: w_t from the initial decoding, held fixed (SPEC.md decision); true: recomputed from
  /// the current decoding every iteration (still without gradient).
  TORCH_ARG(bool, recompute_weights) = false;
  /// Subject height in metres for loss_height; NaN = unknown (term off).
  TORCH_ARG(double, height) = std::numeric_limits<double>::quiet_NaN();
  /// The frame where the subject holds a T-pose (used by loss_height); −1 = none.
  TORCH_ARG(int64_t, tpose_frame) = -1;
  /// Camera form (SPEC.md §2): the paper's Eq. (3) or HMR's.
  TORCH_ARG(camera::WeakPerspective, projection) = camera::WeakPerspective::Paper;
  /// Device of the optimisation (weights are copied there, detached); results come back on the CPU.
  TORCH_ARG(c10::Device, device) = c10::kCPU;
  /// libtorch threads during refine(); 0 = leave the current setting.
  TORCH_ARG(int64_t, threads) = 0;
  /// Frames per encoder batch in encode().
  TORCH_ARG(int64_t, encode_batch) = 32;
  /// Also return the refined meshes [N, V, 3].
  TORCH_ARG(bool, vertices) = false;
  /// Shared W_z·z for the 3 regressor iterations (fast path); false = the plain concatenation
  /// [z ‖ Θ] through fc1 every iteration (same result to float rounding; for comparisons).
  TORCH_ARG(bool, shared_first_layer) = true;
  /// Progress lines (core/progress.h) while encoding and optimising.
  TORCH_ARG(bool, progress) = true;
};

/// Each term's value (unweighted) and the weighted total, before each SGD step:
/// [windows, iterations] each.
struct LossCurves {
  at::Tensor loss_2d, loss_3d_init, loss_smooth, loss_height, total;
};

/// Everything refine() returns (CPU float tensors). "_init" fields are the single-frame decoding
/// f_d(ẑ_t) of the unrefined features.
struct RefineResult {
  at::Tensor theta, theta_init;                ///< [N, 85] HMR order [s, tx, ty | pose 72 | betas 10]
  at::Tensor poses, poses_init;                ///< [N, 72] axis-angle, global orientation first
  at::Tensor betas, betas_init;                ///< [N, 10]
  at::Tensor cameras, cameras_init;            ///< [N, 3] s, tx, ty
  at::Tensor joints, joints_init;              ///< [N, 24, 3] SMPL joints (model frame, metres)
  at::Tensor keypoints, keypoints_init;        ///< [N, 19, 3] LSP-14 + 5 face, 3D
  at::Tensor keypoints_2d, keypoints_2d_init;  ///< [N, 19, 2] projected, normalised crop frame
  at::Tensor vertices;                         ///< [N, V, 3] refined meshes when requested
  at::Tensor z, z_init;                        ///< [N, F] refined and initial features
  at::Tensor frame_weights;                    ///< [N] w_t = exp(−δ_t) of the initial decoding
  LossCurves losses;
  /// [start, end) of each window.
  std::vector<std::pair<int64_t, int64_t>> windows;
  /// f_h at the T-pose frame before and after (NaN without a T-pose frame).
  double height_init = std::numeric_limits<double>::quiet_NaN();
  double height_refined = std::numeric_limits<double>::quiet_NaN();
};

/// The latent-space refiner. Holds (shares) the generator and the body model; never changes their
/// weights (they are read through detached views).
class VideoRefiner {
 public:
  VideoRefiner(nets::Hmr hmr, body::SMPL body, RefineOptions options = {});

  /// Refines per-frame features `z` [N, F] against 2D keypoints `keypoints` [N, 19, 2] (normalised
  /// crop coordinates) with confidences [N, 19] (0 = not detected). ConfigError for wrong shapes,
  /// or non-finite keypoints/confidences (naming the first such frame).
  RefineResult refine(const at::Tensor& z, const at::Tensor& keypoints, const at::Tensor& confidences) const;

  /// Encodes `frames` [N, 3, S, S] (ImageNet-normalised crops) once, in batches of encode_batch,
  /// without autograd → Z [N, F].
  at::Tensor encode(const at::Tensor& frames) const;

  /// encode() then refine().
  RefineResult refine_frames(const at::Tensor& frames, const at::Tensor& keypoints,
                             const at::Tensor& confidences) const;

  /// Decodes Z [B, F] → Θ [B, 85] with the (frozen) regressor, on the refiner's fast path;
  /// differentiable with respect to z only.
  at::Tensor decode(const at::Tensor& z) const;

  const RefineOptions& options() const { return options_; }
  RefineOptions& options() { return options_; }

 private:
  nets::Hmr hmr_;
  body::SMPL body_;
  RefineOptions options_;
};

/// The [start, end) windows used for `n` frames (each ≤ window frames, consecutive ones sharing
/// `overlap` frames; the last one is shifted back to end at n).
std::vector<std::pair<int64_t, int64_t>> make_windows(int64_t n, int64_t window, int64_t overlap);

}  // namespace smplcap::video
