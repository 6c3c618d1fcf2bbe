// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The data module's names for the joint table, which lives in body/joint_sets.h (one table:
/// keypoint names, orders, every dataset's joint map, flip permutations). Kept so code written
/// against smplcap::data:: still builds; new code uses smplcap::body:: directly.
#pragma once

#include <cstdint>
#include <vector>

#include "smplcap/body/joint_sets.h"

namespace smplcap::data {

using body::flip_keypoints;
using body::flip_smpl_pose;
using body::joint_map;
using body::joint_map_names;
using body::JointMap;
using body::keypoint_names;
using body::kNumKeypoints;
using body::kNumLspJoints;
using body::map_joints;
using body::smpl_flip_permutation;

/// body::keypoint_flip_permutation() under the data module's older name.
inline const std::vector<int64_t>& flip_permutation() { return body::keypoint_flip_permutation(); }

}  // namespace smplcap::data
