// SPDX-License-Identifier: BSD-3-Clause
// Private: the hot steps of SMPL::forward. Each computes exactly what the reference lbs() step
// computes (tests compare them), with fused CPU loops where that pays off.
#pragma once

#include <torch/types.h>

#include <tuple>
#include <vector>

namespace smplcap::body::kernels {

/// Axis-angle [B, K, 3] → rotation matrices [B, K, 3, 3].
at::Tensor rodrigues(const at::Tensor& aa);

/// (R_k − I) for joints 1..J−1, flattened: [B, J, 3, 3] → [B, 9(J−1)].
at::Tensor pose_feature(const at::Tensor& rot_mats);

/// Kinematic chain: (posed joints [B, J, 3], A [B, J, 4, 4]) from local rotations and rest joints.
std::tuple<at::Tensor, at::Tensor> rigid_transform(const at::Tensor& rot_mats, const at::Tensor& joints,
                                                   const std::vector<int64_t>& parents);

/// Skinning weights [M, J] with their nonzeros in CSR form (built once per model).
struct SkinWeights {
  at::Tensor dense;          ///< [M, J]
  at::Tensor ptr, idx, val;  ///< CPU CSR: int64 [M+1], int64 [nnz], dtype [nnz]
};
SkinWeights make_skin_weights(const at::Tensor& weights);

/// Linear blend skinning of `v_posed` [B, M, 3] with weights [M, J] and `A` [B, J, 4, 4], plus an
/// optional translation [B, 3]: v_i = Σ_k w_ik A_k·[v_i; 1] + t. Fused CPU kernel with a
/// hand-written backward (to v_posed, A and t). `in_place`: when no gradient is needed, write the
/// result over `v_posed` (which must then be a temporary the caller owns).
at::Tensor skin(const at::Tensor& v_posed, const SkinWeights& weights, const at::Tensor& A,
                const at::Tensor& transl = {}, bool in_place = false);

/// Blend shapes plus template, `base` [D] + `coeffs` [B, K] · `dirs` [K, D] → [B, D] (addmm). For
/// small batches on CPU a fused kernel streams `dirs` once with both cores; otherwise addmm.
at::Tensor blend(const at::Tensor& base, const at::Tensor& coeffs, const at::Tensor& dirs);

}  // namespace smplcap::body::kernels
