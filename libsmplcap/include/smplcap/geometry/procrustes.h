// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Similarity (Procrustes) alignment used by PA-MPJPE.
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
/// `target` of the same shape. Reflections are excluded. Differentiable.
SimilarityTransform procrustes_align(const at::Tensor& source, const at::Tensor& target);

}  // namespace smplcap::geometry
