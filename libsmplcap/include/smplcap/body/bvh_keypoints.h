// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Mocap skeletons (BVH, io/bvh.h) → the 19 training keypoints of joint_sets.h, by joint name.
///
/// Names are compared after normalisation: lower case, letters and digits only, and the rig
/// prefixes `mixamorig:`, `Bip01 `, `m_avg_` / `f_avg_` (the SMPL FBX rig) dropped; so `LeftUpLeg`,
/// `left_up_leg` and `mixamorig:LeftUpLeg` are one name. For each keypoint the accepted names are
/// tried in the order below and the first joint found wins (order matters where rigs disagree: CMU
/// and Mixamo `RightShoulder` is the clavicle and `RightArm` the shoulder, iPi's and SMPL's
/// `RShoulder` / `R_Shoulder` is the shoulder; SMPL's `R_Foot` is the toe joint, `R_Ankle` the ankle):
///
/// | keypoint   | accepted joint names (priority order)                                     |
/// |------------|---------------------------------------------------------------------------|
/// | R ankle    | RAnkle, RightAnkle, RFoot, RightFoot                                      |
/// | R knee     | RKnee, RightKnee, RShin, RightShin, RightLeg, RCalf, RLowerLeg, RightLowerLeg |
/// | R hip      | RHip, RightHip, RThigh, RightThigh, RightUpLeg, RUpLeg, RUpperLeg, RightUpperLeg |
/// | R wrist    | RWrist, RightWrist, RHand, RightHand                                      |
/// | R elbow    | RElbow, RightElbow, RForearm, RightForeArm, RLowerArm, RightLowerArm      |
/// | R shoulder | RightArm, RUpperArm, RightUpperArm, RUpArm, RShoulder, RightShoulder      |
/// | (left)     | the same with L / Left                                                    |
/// | Neck       | Neck, LowerNeck, Neck1                                                    |
/// | Head top   | HeadTop, HeadEnd, HeadTopEnd, HeadNub, HeadSite, else the first End Site of the joint named Head |
/// | face       | Nose, LEye/LeftEye, REye/RightEye, LEar/LeftEar, REar/RightEar (optional) |
///
/// The 14 LSP keypoints are required; the 5 face points are optional (visibility 0 when absent).
/// Covered skeletons: iPi Mocap Studio (Hip, LThigh, LShin, LFoot, LShoulder, LForearm, LHand, Neck,
/// Head + End Site), CMU / Mixamo (Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftArm, LeftForeArm,
/// LeftHand), SMPL exporters (Left_hip / L_Hip, Left_knee, Left_ankle, Left_shoulder, Left_elbow,
/// Left_wrist), 3ds Max Biped (Bip01 L Thigh, L Calf, L UpperArm, HeadNub).
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <string>
#include <vector>

#include "smplcap/body/joint_sets.h"
#include "smplcap/io/bvh.h"

namespace smplcap::body {

/// The accepted joint names of each of the 19 keypoints (table above), in priority order. Head top's
/// list holds only the explicit names; the head's End Site is the fallback.
const std::array<std::vector<std::string>, kNumKeypoints>& bvh_keypoint_aliases();

/// The normalised form names are compared in (lower case, alphanumerics only, rig prefixes removed).
std::string normalize_joint_name(const std::string& name);

/// Where each keypoint comes from in one skeleton: a joint, an end site, or nothing.
struct BvhKeypointMap {
  std::array<int, kNumKeypoints> joint;     ///< joint index into Bvh::joints, or -1
  std::array<int, kNumKeypoints> end_site;  ///< index into Bvh::end_sites, or -1
  bool has(int k) const { return joint[static_cast<size_t>(k)] >= 0 || end_site[static_cast<size_t>(k)] >= 0; }
};

/// Resolves the keypoints of `bvh`. FormatError naming `what` (the file), every required keypoint
/// that has no joint with the names it accepts, and the skeleton's joint names.
BvhKeypointMap resolve_bvh_keypoints(const io::Bvh& bvh, const std::string& what);

/// World positions of the 19 keypoints in every frame [F, 19, 4] float64: x, y, z in file units ×
/// `unit` (e.g. 0.01 for a file in cm → metres) and visibility 1 where the map has the keypoint
/// (0 and zeros otherwise).
at::Tensor bvh_keypoints(const io::Bvh& bvh, const BvhKeypointMap& map, double unit);

}  // namespace smplcap::body
