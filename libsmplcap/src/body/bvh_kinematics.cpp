// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/body/bvh_kinematics.h"

#include <torch/types.h>

#include <vector>

#include "smplcap/geometry/kinematics.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::body {

at::Tensor bvh_local_transforms(const io::Bvh& bvh) {
  bvh.validate(bvh.source.empty() ? "bvh" : bvh.source);
  const int64_t F = bvh.num_frames, J = static_cast<int64_t>(bvh.joints.size()), C = bvh.num_channels();
  const at::Tensor motion = bvh.motion.defined() ? bvh.motion.to(torch::kCPU, torch::kDouble).contiguous()
                                                 : torch::zeros({F, C}, torch::kDouble);
  const std::vector<int64_t> first = bvh.channel_offsets();
  const auto f64 = torch::TensorOptions().dtype(torch::kDouble);
  std::vector<at::Tensor> local;
  local.reserve(static_cast<size_t>(J));
  for (int64_t j = 0; j < J; ++j) {
    const io::BvhJoint& joint = bvh.joints[static_cast<size_t>(j)];
    at::Tensor t = torch::tensor({joint.offset[0], joint.offset[1], joint.offset[2]}, f64).expand({F, 3}).clone();
    at::Tensor R;
    // validate() leaves only canonical names: "Xposition" ... "Zrotation".
    for (size_t c = 0; c < joint.channels.size(); ++c) {
      const std::string& name = joint.channels[c];
      const at::Tensor v = motion.select(1, first[static_cast<size_t>(j)] + static_cast<int64_t>(c));
      if (name[1] == 'p') {
        t.select(1, name[0] - 'X') += v;
      } else {
        const at::Tensor r = geometry::axis_rotation(v, name[0]);
        R = R.defined() ? at::matmul(R, r) : r;
      }
    }
    if (!R.defined()) R = torch::eye(3, f64).expand({F, 3, 3});
    local.push_back(geometry::rigid_transform(R, t));
  }
  return torch::stack(local, 1);
}

at::Tensor bvh_global_transforms(const io::Bvh& bvh) {
  const at::Tensor local = bvh_local_transforms(bvh);
  std::vector<int64_t> parents;
  for (const auto& j : bvh.joints) parents.push_back(j.parent);
  return geometry::chain_transforms(local, parents);
}

at::Tensor bvh_global_positions(const io::Bvh& bvh) {
  return bvh_global_transforms(bvh).narrow(-2, 0, 3).select(-1, 3).contiguous();
}

at::Tensor bvh_end_site_positions(const io::Bvh& bvh) {
  const at::Tensor G = bvh_global_transforms(bvh);  // [F, J, 4, 4]
  const int64_t F = bvh.num_frames, E = static_cast<int64_t>(bvh.end_sites.size());
  if (E == 0) return torch::zeros({F, 0, 3}, torch::kDouble);
  std::vector<int64_t> parent;
  std::vector<double> offset;
  for (const auto& s : bvh.end_sites) {
    parent.push_back(s.parent);
    offset.insert(offset.end(), s.offset.begin(), s.offset.end());
  }
  const at::Tensor Gp = G.index_select(1, torch::tensor(parent, torch::kLong));  // [F, E, 4, 4]
  const at::Tensor o = torch::tensor(offset, torch::kDouble).view({E, 3, 1});
  const at::Tensor p = at::matmul(Gp.narrow(-2, 0, 3).narrow(-1, 0, 3), o).squeeze(-1) + Gp.narrow(-2, 0, 3).select(-1, 3);
  return p.contiguous();
}

}  // namespace smplcap::body
