// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Forward kinematics of BVH skeletons (io/bvh.h; FORMATS.md §8) on geometry's kinematic chain.
///
/// The local transform of joint j is T(offset_j + position channels) · R_j, where R_j is the
/// product of its rotation channels in the order listed (`Zrotation Xrotation Yrotation` →
/// R = Rz·Rx·Ry acting on column vectors, geometry::axis_rotation), angles in degrees;
/// global_j = global_parent(j) · local_j (geometry::chain_transforms). Position channels are *added*
/// to the OFFSET; files whose root OFFSET is 0 (CMU, the exporters seen) read the same under the
/// "position replaces offset" reading of other tools. Every result is float64 in file units.
///
/// Example:
/// \code
///   smplcap::io::Bvh walk = smplcap::io::read_bvh("cmu_12_01_walk.bvh");
///   at::Tensor p = smplcap::body::bvh_global_positions(walk);  // [524, 31, 3] file units
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include "smplcap/io/bvh.h"

namespace smplcap::body {

/// Local 4×4 transform of every joint in every frame [F, J, 4, 4] float64. ConfigError when
/// bvh.validate() fails.
at::Tensor bvh_local_transforms(const io::Bvh& bvh);
/// Global 4×4 transform of every joint in every frame [F, J, 4, 4] float64 (file units).
at::Tensor bvh_global_transforms(const io::Bvh& bvh);
/// Global joint positions [F, J, 3] float64 (file units).
at::Tensor bvh_global_positions(const io::Bvh& bvh);
/// Global end-site positions [F, E, 3] float64, in the order of Bvh::end_sites.
at::Tensor bvh_end_site_positions(const io::Bvh& bvh);

}  // namespace smplcap::body
