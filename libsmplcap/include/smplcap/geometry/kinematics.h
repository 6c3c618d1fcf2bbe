// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Kinematic trees as pure tensor functions: rigid 4 × 4 transforms and their composition along a
/// tree of joints (the forward kinematics of BVH skeletons, body/bvh_kinematics.h, and of the
/// reference SMPL chain, body/lbs.h). dtype and device follow the inputs; autograd flows.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

namespace smplcap::geometry {

/// Rigid transforms [..., 4, 4] from rotations `R` [..., 3, 3] and translations `t` [..., 3]
/// (bottom row 0, 0, 0, 1).
at::Tensor rigid_transform(const at::Tensor& R, const at::Tensor& t);

/// The global transforms of a kinematic tree: G_j = G_parent(j) · L_j, and G_j = L_j for a root.
/// `local` [..., J, 4, 4]; `parents` has J entries, each a joint before it (parents[j] < j) or −1 for
/// a root. → [..., J, 4, 4]. ConfigError for a parents list of another length or out of order.
at::Tensor chain_transforms(const at::Tensor& local, const std::vector<int64_t>& parents);

}  // namespace smplcap::geometry
