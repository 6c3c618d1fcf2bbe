// SPDX-License-Identifier: BSD-3-Clause
// Private: the buffers SMPL holds, including the precomputed products used by the fast paths.
#pragma once

#include <torch/types.h>

#include <memory>
#include <mutex>
#include <string>

#include "body/kernels.h"
#include "smplcap/body/smpl.h"

namespace smplcap::body {

struct SMPL::Impl {
  c10::ScalarType dtype = c10::kFloat;
  c10::Device device = c10::kCPU;
  int64_t N = 0, J = 0, S = 0;
  std::vector<int64_t> parents;
  std::string source;
  bool kp_from_file = false;
  /// SMPL::hash(), computed on first use; shared by the copies to() makes (the hash is of float32
  /// values, the same in every dtype).
  struct HashCache {
    std::once_flag once;
    std::string hex;
  };
  std::shared_ptr<HashCache> hash_cache = std::make_shared<HashCache>();

  // Model buffers, smplx layout.
  at::Tensor v_template;   // [N, 3]
  at::Tensor shapedirs;    // [N, 3, S]
  at::Tensor posedirs;     // [P, 3N]
  at::Tensor J_regressor;  // [J, N]
  at::Tensor lbs_weights;  // [N, J]
  at::Tensor faces;        // [F, 3] int64
  at::Tensor kp_regressor; // [19, N] (fallback: one-hot rows on vertices; joint rows zero)

  // Precomputed (exact algebraic rewrites of the reference computation):
  at::Tensor blend_dirs;     // [S + P, 3N]: shape and pose directions stacked, so one GEMM does both
  at::Tensor v_flat;         // [3N] v_template flattened
  at::Tensor J_template;     // [J, 3]  J_regressor · v_template
  at::Tensor J_shapedirs;    // [S, 3J] J_regressor · shapedirs (joints of the shaped template are
                             //          linear in β, so the joints-only path never touches vertices)
  // Keypoints = KJ · joints + KV · (posed support vertices). The support is the set of vertices
  // with a nonzero keypoint weight, so the joints-only path skins only those.
  at::Tensor KJ;             // [19, J]
  at::Tensor KV;             // [19, M]
  at::Tensor sub_blend_dirs; // [S + P, 3M]
  at::Tensor sub_v_flat;     // [3M]
  at::Tensor sub_weights;    // [M, J]
  kernels::SkinWeights skin_full, skin_sub;  // lbs_weights / sub_weights in CSR form
  at::Tensor kp_rowsum;     // [19] row sums of [KJ | KV]
  at::Tensor kp_jrowsum;    // [19] row sums of KJ
  at::Tensor height_y;       // [N] rest template y
  at::Tensor height_dirs;    // [S, N] y rows of shapedirs
};

}  // namespace smplcap::body
