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
