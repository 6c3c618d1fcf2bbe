// SPDX-License-Identifier: BSD-3-Clause
// BVH skeleton → 19 keypoints by joint name (the table in bvh_keypoints.h).
#include "smplcap/body/bvh_keypoints.h"

#include <torch/types.h>

#include <cctype>

#include "smplcap/body/bvh_kinematics.h"
#include "smplcap/core/error.h"

namespace smplcap::body {

const std::array<std::vector<std::string>, kNumKeypoints>& bvh_keypoint_aliases() {
  // Keep in step with the table in bvh_keypoints.h.
  static const std::array<std::vector<std::string>, kNumKeypoints> a = {{
      {"RAnkle", "RightAnkle", "RFoot", "RightFoot"},
      {"RKnee", "RightKnee", "RShin", "RightShin", "RightLeg", "RCalf", "RLowerLeg", "RightLowerLeg"},
      {"RHip", "RightHip", "RThigh", "RightThigh", "RightUpLeg", "RUpLeg", "RUpperLeg", "RightUpperLeg"},
      {"LHip", "LeftHip", "LThigh", "LeftThigh", "LeftUpLeg", "LUpLeg", "LUpperLeg", "LeftUpperLeg"},
      {"LKnee", "LeftKnee", "LShin", "LeftShin", "LeftLeg", "LCalf", "LLowerLeg", "LeftLowerLeg"},
      {"LAnkle", "LeftAnkle", "LFoot", "LeftFoot"},
      {"RWrist", "RightWrist", "RHand", "RightHand"},
      {"RElbow", "RightElbow", "RForearm", "RightForeArm", "RLowerArm", "RightLowerArm"},
      {"RightArm", "RUpperArm", "RightUpperArm", "RUpArm", "RShoulder", "RightShoulder"},
      {"LeftArm", "LUpperArm", "LeftUpperArm", "LUpArm", "LShoulder", "LeftShoulder"},
      {"LElbow", "LeftElbow", "LForearm", "LeftForeArm", "LLowerArm", "LeftLowerArm"},
      {"LWrist", "LeftWrist", "LHand", "LeftHand"},
      {"Neck", "LowerNeck", "Neck1"},
      {"HeadTop", "HeadEnd", "HeadTopEnd", "HeadNub", "HeadSite"},
      {"Nose"},
      {"LEye", "LeftEye"},
      {"REye", "RightEye"},
      {"LEar", "LeftEar"},
      {"REar", "RightEar"},
  }};
  return a;
}

std::string normalize_joint_name(const std::string& name) {
  std::string n;
  for (char c : name)
    if (std::isalnum(static_cast<unsigned char>(c)))
      n += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* prefix : {"mixamorig", "bip01", "mavg", "favg"}) {
    const std::string p(prefix);
    if (n.size() > p.size() && n.compare(0, p.size(), p) == 0) {
      n.erase(0, p.size());
      break;
    }
  }
  return n;
}

BvhKeypointMap resolve_bvh_keypoints(const io::Bvh& bvh, const std::string& what) {
  BvhKeypointMap map;
  map.joint.fill(-1);
  map.end_site.fill(-1);
  std::vector<std::string> normalized;
  for (const auto& j : bvh.joints) normalized.push_back(normalize_joint_name(j.name));
  auto find = [&](const std::string& alias) {
    const std::string a = normalize_joint_name(alias);
    for (size_t j = 0; j < normalized.size(); ++j)
      if (normalized[j] == a) return static_cast<int>(j);
    return -1;
  };
  const auto& aliases = bvh_keypoint_aliases();
  for (int k = 0; k < kNumKeypoints; ++k) {
    for (const auto& alias : aliases[static_cast<size_t>(k)]) {
      const int j = find(alias);
      if (j >= 0) {
        map.joint[static_cast<size_t>(k)] = j;
        break;
      }
    }
  }
  // Head top: without a joint of its own, the head's End Site (iPi, CMU, SMPL exporters).
  constexpr int kHeadTop = 13;
  if (map.joint[kHeadTop] < 0) {
    const int head = find("Head");
    for (size_t e = 0; head >= 0 && e < bvh.end_sites.size(); ++e)
      if (bvh.end_sites[e].parent == head) {
        map.end_site[kHeadTop] = static_cast<int>(e);
        break;
      }
  }
  std::string missing;
  for (int k = 0; k < kNumLspJoints; ++k) {
    if (map.has(k)) continue;
    missing += ::smplcap::str(missing.empty() ? "" : "; ", keypoint_names()[static_cast<size_t>(k)], " (accepted: ");
    const auto& names = aliases[static_cast<size_t>(k)];
    for (size_t i = 0; i < names.size(); ++i) missing += (i ? ", " : "") + names[i];
    missing += k == kHeadTop ? ", or an End Site of Head)" : ")";
  }
  if (!missing.empty()) {
    std::string have;
    for (size_t j = 0; j < bvh.joints.size(); ++j) have += (j ? ", " : "") + bvh.joints[j].name;
    throw FormatError(::smplcap::str(what, ": the skeleton lacks joints the keypoints need: ", missing,
                                     ". Joints in the file: ", have));
  }
  return map;
}

at::Tensor bvh_keypoints(const io::Bvh& bvh, const BvhKeypointMap& map, double unit) {
  at::Tensor joints = body::bvh_global_positions(bvh);   // [F, J, 3]
  at::Tensor sites = body::bvh_end_site_positions(bvh);  // [F, E, 3]
  const int64_t F = bvh.num_frames;
  at::Tensor out = torch::zeros({F, kNumKeypoints, 4}, torch::kDouble);
  for (int k = 0; k < kNumKeypoints; ++k) {
    const int j = map.joint[static_cast<size_t>(k)], e = map.end_site[static_cast<size_t>(k)];
    if (j < 0 && e < 0) continue;
    at::Tensor p = j >= 0 ? joints.select(1, j) : sites.select(1, e);
    out.select(1, k).narrow(1, 0, 3).copy_(p * unit);
    out.select(1, k).select(1, 3).fill_(1);
  }
  return out;
}

}  // namespace smplcap::body
