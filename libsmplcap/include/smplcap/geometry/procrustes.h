// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Similarity (Procrustes) alignment: the one Umeyama fit of the project (eval's PA-MPJPE uses it).
#pragma once

#include <ATen/core/Tensor.h>

namespace smplcap::geometry {

/// Result of aligning `source` onto `target`: aligned = scale · source · Rᵀ + t.
struct SimilarityTransform {
  at::Tensor scale;        ///< [B]
  at::Tensor rotation;     ///< [B, 3, 3], det = +1
  at::Tensor translation;  ///< [B, 3]
  at::Tensor aligned;      ///< [B, P, 3] the transformed source
};

/// Least-squares similarity transform (Umeyama 1991) taking `source` [B, P, 3] (or [P, 3]) onto
/// `target` of the same shape: minimises Σ_p w_p ‖s·R·x_p + t − y_p‖² with det R = +1 (reflections
/// excluded). `weights` [B, P] (or [P]; undefined = all 1) are non-negative point weights, e.g. a
/// 0/1 mask of the points that have a target (points of weight 0 are still transformed). The
/// transform follows the inputs' dtype and device. Differentiable.
SimilarityTransform procrustes_align(const at::Tensor& source, const at::Tensor& target, const at::Tensor& weights = {});

}  // namespace smplcap::geometry

namespace smplcap::geometry {

/// Result of heading_align: aligned = source · Rᵀ + t with R a rotation about the y axis.
struct HeadingTransform {
  double angle = 0;        ///< radians, R = R_y(angle) (right-handed: +x turns towards −z)
  at::Tensor rotation;     ///< [3, 3]
  at::Tensor translation;  ///< [3] (t_y = 0 when vertical_translation is false)
  at::Tensor aligned;      ///< the transformed source, source's shape
};

/// Least-squares rotation about the vertical (y) axis and translation taking `source` onto
/// `target` (both [..., 3] of one shape, all leading dimensions flattened into points): minimises
/// Σ_p w_p ‖R_y(θ)·x_p + t − y_p‖² in closed form: with both centred on their weighted means,
/// θ = atan2(Σ w (q_x p_z − q_z p_x), Σ w (q_x p_x + q_z p_z)) and t = ȳ − R·x̄. With
/// `vertical_translation` false, t_y = 0 (heights kept, e.g. when both are measured from their
/// floors). `weights` has the points' shape (source without its last dimension), non-negative;
/// undefined = all 1. The two world frames of a capture and its reference differ by exactly such
/// a transform when both are y-up: this is compare's alignment (mocap/compare.h).
HeadingTransform heading_align(const at::Tensor& source, const at::Tensor& target, const at::Tensor& weights = {},
                               bool vertical_translation = true);

}  // namespace smplcap::geometry
