// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The linear-blend-skinning decomposition researchers know from smplx's `lbs.py`, as pure tensor
/// functions (dtype and device follow the inputs; autograd flows through every tensor argument).
/// SMPL::forward composes these with fused fast paths that compute the same values.
#pragma once

#include <ATen/core/Tensor.h>

#include <tuple>
#include <vector>

namespace smplcap::body {

/// Shape (or pose) blend offsets: `coeffs` [B, S] · `dirs` [N, 3, S] → [B, N, 3].
at::Tensor blend_shapes(const at::Tensor& coeffs, const at::Tensor& dirs);

/// Joint regression: `J_regressor` [J, N] applied to `vertices` [B, N, 3] → [B, J, 3].
at::Tensor vertices2joints(const at::Tensor& J_regressor, const at::Tensor& vertices);

/// Rigid transforms along the kinematic tree.
/// `rot_mats` [B, J, 3, 3] local rotations, `joints` [B, J, 3] rest joints, `parents` (root −1,
/// every parent before its children). Returns (posed_joints [B, J, 3], A [B, J, 4, 4]) where A maps
/// rest-pose points to posed points for a point attached to each joint (smplx's `rel_transforms`).
std::tuple<at::Tensor, at::Tensor> batch_rigid_transform(const at::Tensor& rot_mats,
                                                         const at::Tensor& joints,
                                                         const std::vector<int64_t>& parents);

/// The whole of smplx's `lbs()` (reference implementation, no fused kernels): returns
/// (vertices [B, N, 3], posed joints [B, J, 3], A [B, J, 4, 4]).
/// `betas` [B, S], `rot_mats` [B, J, 3, 3], `v_template` [N, 3], `shapedirs` [N, 3, S],
/// `posedirs` [9(J−1), 3N] (smplx layout), `J_regressor` [J, N], `lbs_weights` [N, J].
std::tuple<at::Tensor, at::Tensor, at::Tensor> lbs(const at::Tensor& betas, const at::Tensor& rot_mats,
                                                   const at::Tensor& v_template, const at::Tensor& shapedirs,
                                                   const at::Tensor& posedirs, const at::Tensor& J_regressor,
                                                   const std::vector<int64_t>& parents,
                                                   const at::Tensor& lbs_weights);

}  // namespace smplcap::body
