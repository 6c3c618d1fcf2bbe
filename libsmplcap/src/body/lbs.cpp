// SPDX-License-Identifier: BSD-3-Clause
// Reference LBS (smplx lbs.py) as plain tensor ops. SMPL::forward uses fused paths that compute the
// same values; tests compare the two.
#include "smplcap/body/lbs.h"

#include <torch/types.h>

#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::body {

at::Tensor blend_shapes(const at::Tensor& coeffs, const at::Tensor& dirs) {
  // [B, S] x [N, 3, S] -> [B, N, 3]
  return torch::einsum("bl,mkl->bmk", {coeffs, dirs});
}

at::Tensor vertices2joints(const at::Tensor& J_regressor, const at::Tensor& vertices) {
  return torch::einsum("bik,ji->bjk", {vertices, J_regressor});
}

std::tuple<at::Tensor, at::Tensor> batch_rigid_transform(const at::Tensor& rot_mats, const at::Tensor& joints,
                                                         const std::vector<int64_t>& parents) {
  const int64_t B = rot_mats.size(0), J = rot_mats.size(1);
  SMPLCAP_CHECK(static_cast<int64_t>(parents.size()) == J, ConfigError, "batch_rigid_transform: ", J,
                " rotations but ", parents.size(), " parents");
  auto j = joints.unsqueeze(-1);  // [B, J, 3, 1]
  std::vector<at::Tensor> rel(J);
  rel[0] = j.select(1, 0);
  for (int64_t i = 1; i < J; ++i) rel[i] = j.select(1, i) - j.select(1, parents[i]);
  auto rel_joints = torch::stack(rel, 1);                                                   // [B, J, 3, 1]
  auto top = torch::cat({rot_mats, rel_joints}, -1);                                        // [B, J, 3, 4]
  auto bottom = torch::zeros({B, J, 1, 4}, rot_mats.options());
  bottom.select(-1, 3).fill_(1);
  auto T = torch::cat({top, bottom}, -2);                                                   // [B, J, 4, 4]
  std::vector<at::Tensor> chain(J);
  chain[0] = T.select(1, 0);
  for (int64_t i = 1; i < J; ++i) chain[i] = torch::matmul(chain[parents[i]], T.select(1, i));
  auto G = torch::stack(chain, 1);                                                          // [B, J, 4, 4]
  auto posed_joints = G.narrow(-2, 0, 3).select(-1, 3);                                     // [B, J, 3]
  // A = G with translation t − R·j, so A·[x_rest; 1] moves a rest point rigidly with the joint.
  auto Rj = torch::matmul(G.narrow(-2, 0, 3).narrow(-1, 0, 3), j).squeeze(-1);             // [B, J, 3]
  auto t = posed_joints - Rj;
  auto A = torch::cat({torch::cat({G.narrow(-2, 0, 3).narrow(-1, 0, 3), t.unsqueeze(-1)}, -1),
                       G.narrow(-2, 3, 1)},
                      -2);
  return {posed_joints, A};
}

std::tuple<at::Tensor, at::Tensor, at::Tensor> lbs(const at::Tensor& betas, const at::Tensor& rot_mats,
                                                   const at::Tensor& v_template, const at::Tensor& shapedirs,
                                                   const at::Tensor& posedirs, const at::Tensor& J_regressor,
                                                   const std::vector<int64_t>& parents,
                                                   const at::Tensor& lbs_weights) {
  const int64_t B = betas.size(0), J = rot_mats.size(1), N = v_template.size(0);
  auto v_shaped = v_template.unsqueeze(0) + blend_shapes(betas, shapedirs);
  auto J_rest = vertices2joints(J_regressor, v_shaped);
  auto ident = torch::eye(3, rot_mats.options());
  auto pose_feature = (rot_mats.narrow(1, 1, J - 1) - ident).reshape({B, -1});
  auto pose_offsets = torch::matmul(pose_feature, posedirs).view({B, N, 3});
  auto v_posed = v_shaped + pose_offsets;
  auto [J_transformed, A] = batch_rigid_transform(rot_mats, J_rest, parents);
  auto T = torch::matmul(lbs_weights, A.view({B, J, 16})).view({B, N, 4, 4});
  auto homog = torch::cat({v_posed, torch::ones({B, N, 1}, v_posed.options())}, 2).unsqueeze(-1);
  auto verts = torch::matmul(T, homog).narrow(-2, 0, 3).squeeze(-1);
  return {verts, J_transformed, A};
}

}  // namespace smplcap::body
