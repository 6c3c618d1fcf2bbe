// SPDX-License-Identifier: BSD-3-Clause
// Export bone names and the T-pose (body/joint_sets.h).
#include <torch/types.h>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::body {

const std::vector<std::string>& bone_names(const std::string& naming) {
  static const std::vector<std::string> mixamo = {
      "mixamorig:Hips",         "mixamorig:LeftUpLeg",      "mixamorig:RightUpLeg",    "mixamorig:Spine",
      "mixamorig:LeftLeg",      "mixamorig:RightLeg",       "mixamorig:Spine1",        "mixamorig:LeftFoot",
      "mixamorig:RightFoot",    "mixamorig:Spine2",         "mixamorig:LeftToeBase",   "mixamorig:RightToeBase",
      "mixamorig:Neck",         "mixamorig:LeftShoulder",   "mixamorig:RightShoulder", "mixamorig:Head",
      "mixamorig:LeftArm",      "mixamorig:RightArm",       "mixamorig:LeftForeArm",   "mixamorig:RightForeArm",
      "mixamorig:LeftHand",     "mixamorig:RightHand",      "mixamorig:LeftHandMiddle1", "mixamorig:RightHandMiddle1"};
  if (naming == "smpl") return smpl_joint_names();
  if (naming == "mixamo") return mixamo;
  throw ConfigError(smplcap::str("naming should be \"smpl\" or \"mixamo\", got \"", naming, "\""));
}

at::Tensor smpl_tpose_rotations(const at::Tensor& rest_joints) {
  SMPLCAP_CHECK(rest_joints.defined() && rest_joints.dim() == 2 && rest_joints.size(0) == kNumSmplJoints &&
                    rest_joints.size(1) == 3,
                ConfigError, "T-pose: rest joints should be [24, 3]");
  at::Tensor r = rest_joints.to(torch::kCPU, torch::kDouble);
  at::Tensor local = torch::eye(3, torch::kDouble).expand({kNumSmplJoints, 3, 3}).clone();
  namespace sj = smpl_joint;
  const std::array<std::array<int, 4>, 2> arms = {{{sj::kLeftShoulder, sj::kLeftElbow, sj::kLeftWrist, sj::kLeftHand},
                                                   {sj::kRightShoulder, sj::kRightElbow, sj::kRightWrist, sj::kRightHand}}};
  for (size_t side = 0; side < 2; ++side) {
    const auto& a = arms[side];
    at::Tensor target = torch::tensor({side == 0 ? 1.0 : -1.0, 0.0, 0.0}, torch::kDouble);
    at::Tensor Q = torch::eye(3, torch::kDouble);  // global rotation of the joint's parent (collars at rest)
    for (size_t k = 0; k + 1 < a.size(); ++k) {
      at::Tensor d = torch::matmul(Q, r[a[k + 1]] - r[a[k]]);  // the bone as posed so far
      at::Tensor G = geometry::rotation_between(d / d.norm(), target);
      local[a[k]] = torch::matmul(torch::matmul(Q.t(), G), Q);  // global G·Q = Q·local
      Q = torch::matmul(G, Q);
    }
  }
  return local;
}

}  // namespace smplcap::body
