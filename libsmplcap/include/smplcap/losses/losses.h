// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The training losses, paper Eq. (1)–(10) (SPEC.md §5), as functions on tensors (autograd flows
/// through every input) and as one object, HmrLoss, that applies per-sample masks and returns every
/// term and the weighted total.
///
/// Reductions: every term is first computed per sample ([B]: the paper's Σ over keypoints or
/// parameters), then averaged over the samples whose label exists (its mask is 1):
/// Σ_b m_b·L_b / max(1, Σ_b m_b). A term with no labelled sample in the batch is exactly 0 (and
/// gives zero gradients), so masks really switch terms off and weights do not depend on how the
/// batch is mixed.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include "smplcap/body/smpl.h"
#include "smplcap/camera/projection.h"

namespace smplcap::losses {

/// Eq. (2) per sample: Σ_i v_i·‖x_i − x̂_i‖₁. pred, gt [B, J, 2]; vis [B, J] (0/1 or confidences)
/// → [B].
at::Tensor reprojection(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& vis);

/// Index of LSP-14's right and left hip: the pelvis used for alignment is their midpoint
/// (SPEC.md §5 **decision**).
constexpr int64_t kLspRightHip = 2, kLspLeftHip = 3;

/// Eq. (5) per sample: Σ_i ‖X_i − X̂_i‖² after subtracting each set's pelvis (mid-hip of LSP-14)
/// when `align`. pred, gt [B, J, 3] with J ≥ 4 in LSP order (pred may have more joints than gt:
/// the first J are used); vis [B, J] optional (per-joint 0/1) → [B].
at::Tensor joints3d(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& vis = {}, bool align = true);

/// Eq. (6) per sample: ‖[β; R(θ)] − [β*; R(θ*)]‖² with θ as rotation matrices (all 24 joints).
/// Poses are [B, 72] axis-angle or [B, 24, 3, 3]; betas [B, 10] → [B].
at::Tensor smpl_params(const at::Tensor& pred_pose, const at::Tensor& pred_betas, const at::Tensor& gt_pose,
                       const at::Tensor& gt_betas);

/// Eq. (7) per sample: (f_h − height*)² with the difference in centimetres. pred, gt [B] in
/// metres → [B] in cm². **decision**: centimetres in training and in video (Eq. 16 is this same
/// function), so the paper's weights w_h = 100 (Eq. 1) and 25 (Eq. 17) act on one unit; in m² both
/// terms were too weak to move the height (docs/training.md "The height term's units").
at::Tensor height(const at::Tensor& pred, const at::Tensor& gt);

/// Eq. (9) per sample (least squares): Σ_i (D_i(G(I)) − 1)² over the K + 2 outputs.
/// d_fake [B, K + 2] → [B].
at::Tensor generator_adversarial(const at::Tensor& d_fake);

/// Eq. (10), summed over the K + 2 discriminators and averaged over each batch:
/// mean_b Σ_i (D_i(Θ*) − 1)² + mean_b Σ_i D_i(G(I))². d_real [B', K + 2], d_fake [B, K + 2] → scalar.
/// Pass d_fake computed from a detached Θ so only the discriminator learns from it.
at::Tensor discriminator_adversarial(const at::Tensor& d_real, const at::Tensor& d_fake);

/// Σ_b m_b·x_b / max(1, Σ_b m_b). values [B], mask [B] (undefined = all ones) → scalar.
at::Tensor masked_mean(const at::Tensor& values, const at::Tensor& mask = {});

/// Eq. (1)'s weights (SPEC.md §5 defaults).
struct LossWeights {
  double reproject = 60.0;    ///< w_r
  double three_d = 60.0;      ///< w_3d, applied to L_3d_joints and L_3d_smpl (Eq. 4)
  double adversarial = 1.0;   ///< w_a
  /// w_h on (Δh in cm)². **decision**: 1, not the paper's 100: in this loss scale (L_reproject sums
  /// the L1 error of 19 joints in crop units) 100 made the height term ~20× the rest and raised the
  /// validation MPJPE from 148 to 222 mm; 1 is the largest weight measured harmless
  /// (bench/height_units.py, docs/training.md "The height term's units").
  double height = 1.0;
};

/// Labels of one generator batch. Undefined tensors mean "no such label in this batch".
struct LossTargets {
  at::Tensor keypoints2d;  ///< [B, J, 2] normalised crop coordinates, or [B, J, 3] with visibility last
  at::Tensor visibility;   ///< [B, J] (when keypoints2d is [B, J, 2])
  at::Tensor joints3d;     ///< [B, J, 3] metres, LSP order
  at::Tensor joints3d_visibility;  ///< [B, J] optional
  at::Tensor pose;         ///< [B, 72] or [B, 24, 3, 3]
  at::Tensor betas;        ///< [B, 10]
  at::Tensor height;       ///< [B] metres
  at::Tensor has_3d;       ///< [B] 1_3d
  at::Tensor has_smpl;     ///< [B] 1_smpl
  at::Tensor has_height;   ///< [B] 1_height
};

/// Every term (batch-reduced scalars) and the weighted total of Eq. (1).
struct LossTerms {
  at::Tensor reproject, joints3d, smpl, height, adversarial, total;
};

struct HmrLossOptions {
  /// The terms' weights (Eq. 1).
  TORCH_ARG(LossWeights, weights) = {};
  /// 3D joint errors after aligning the pelvis (mid-hip) of prediction and target.
  TORCH_ARG(bool, align_pelvis) = true;
  /// The weak-perspective form of the reprojection term.
  TORCH_ARG(camera::WeakPerspective, projection) = camera::WeakPerspective::Paper;
};

/// The generator's loss, Eq. (1):
/// L = w_r·L_reproject + w_3d·(1_3d·L_3d_joints + 1_smpl·L_3d_smpl) + w_a·L_G + w_h·1_height·L_height.
/// Holds the body model (shared, not copied).
class HmrLoss {
 public:
  explicit HmrLoss(body::SMPL smpl, HmrLossOptions options = {});
  /// theta [B, 85] (nets/theta.h order); `d_fake` [B, K + 2] the discriminator's scores of theta
  /// (undefined = no adversarial term).
  LossTerms operator()(const at::Tensor& theta, const LossTargets& targets, const at::Tensor& d_fake = {}) const;
  const HmrLossOptions& options() const { return options_; }
  const body::SMPL& smpl() const { return smpl_; }

 private:
  body::SMPL smpl_;
  HmrLossOptions options_;
};

}  // namespace smplcap::losses
