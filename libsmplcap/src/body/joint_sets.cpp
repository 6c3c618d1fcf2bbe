// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/body/joint_sets.h"

#include <torch/types.h>

#include "smplcap/core/error.h"

namespace smplcap::body {

const std::vector<std::string>& smpl_joint_names() {
  static const std::vector<std::string> names = {
      "pelvis",     "left_hip",       "right_hip",      "spine1",      "left_knee",   "right_knee",
      "spine2",     "left_ankle",     "right_ankle",    "spine3",      "left_foot",   "right_foot",
      "neck",       "left_collar",    "right_collar",   "head",        "left_shoulder", "right_shoulder",
      "left_elbow", "right_elbow",    "left_wrist",     "right_wrist", "left_hand",   "right_hand"};
  return names;
}

const std::vector<int64_t>& smpl_parents() {
  static const std::vector<int64_t> p = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8,
                                         9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
  return p;
}

const std::vector<std::string>& keypoint_names() {
  static const std::vector<std::string> names = {
      "right_ankle", "right_knee", "right_hip",      "left_hip",  "left_knee",  "left_ankle", "right_wrist",
      "right_elbow", "right_shoulder", "left_shoulder", "left_elbow", "left_wrist", "neck",    "head_top",
      "nose",        "left_eye",   "right_eye",      "left_ear",  "right_ear"};
  return names;
}

const std::vector<int64_t>& keypoint_flip_permutation() {
  static const std::vector<int64_t> p = {5, 4, 3, 2, 1, 0, 11, 10, 9, 8, 7, 6, 12, 13, 14, 16, 15, 18, 17};
  return p;
}

const std::vector<int64_t>& smpl_flip_permutation() {
  static const std::vector<int64_t> p = {0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10,
                                         12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};
  return p;
}

at::Tensor lsp14_from_smpl(const at::Tensor& joints, const at::Tensor& keypoints) {
  SMPLCAP_CHECK(joints.defined() && keypoints.defined() && joints.dim() >= 2 && joints.size(-2) == kNumSmplJoints &&
                    joints.size(-1) == 3 && keypoints.dim() == joints.dim() && keypoints.size(-2) == kNumKeypoints &&
                    keypoints.size(-1) == 3,
                ConfigError, "lsp14_from_smpl: joints [..., 24, 3] and keypoints [..., 19, 3], got ",
                joints.defined() ? smplcap::str(joints.sizes()) : std::string("undefined"), " and ",
                keypoints.defined() ? smplcap::str(keypoints.sizes()) : std::string("undefined"));
  std::vector<at::Tensor> parts;
  for (int k = 0; k < kNumLsp; ++k)
    parts.push_back(kLspFromSmpl[k] >= 0 ? joints.select(-2, kLspFromSmpl[k]) : keypoints.select(-2, keypoint::kHeadTop));
  return at::stack(parts, -2);
}

const std::vector<std::array<int, 2>>& lsp_bones() {
  // 0 right_ankle, 1 right_knee, 2 right_hip, 3 left_hip, 4 left_knee, 5 left_ankle, 6 right_wrist,
  // 7 right_elbow, 8 right_shoulder, 9 left_shoulder, 10 left_elbow, 11 left_wrist, 12 neck, 13 head_top.
  static const std::vector<std::array<int, 2>> b = {{0, 1}, {1, 2}, {3, 4}, {4, 5}, {6, 7},  {7, 8},   {9, 10},
                                                    {10, 11}, {2, 3}, {8, 9}, {2, 8}, {3, 9}, {8, 12}, {9, 12},
                                                    {12, 13}};
  return b;
}

namespace {
// The table documented in joint_sets.h; keep the two in step.
const std::vector<JointMap>& table() {
  static const std::vector<JointMap> t = {
      {"lsp", 14, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, -1, -1, -1, -1, -1}},
      {"mpii", 16, {0, 1, 2, 3, 4, 5, 10, 11, 12, 13, 14, 15, 8, 9, -1, -1, -1, -1, -1}},
      {"coco", 17, {16, 14, 12, 11, 13, 15, 10, 8, 6, 5, 7, 9, -1, -1, 0, 1, 2, 3, 4}},
      {"spin24", 24, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 19, 20, 21, 22, 23}},
      {"3dhp28", 28, {25, 24, 23, 18, 19, 20, 16, 15, 14, 9, 10, 11, 5, 7, -1, -1, -1, -1, -1}},
      {"3dhp17", 17, {10, 9, 8, 11, 12, 13, 4, 3, 2, 5, 6, 7, 1, 0, -1, -1, -1, -1, -1}},
      {"h36m17", 17, {3, 2, 1, 4, 5, 6, 16, 15, 14, 11, 12, 13, 8, 10, -1, -1, -1, -1, -1}},
      {"body25", 25, {11, 10, 9, 12, 13, 14, 4, 3, 2, 5, 6, 7, 1, -1, 0, 16, 15, 18, 17}},
      {"coco18", 18, {10, 9, 8, 11, 12, 13, 4, 3, 2, 5, 6, 7, 1, -1, 0, 15, 14, 17, 16}},
      {"keypoints", 19, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18}},
  };
  return t;
}
}  // namespace

const JointMap& joint_map(const std::string& name) {
  for (const auto& m : table())
    if (m.name == name) return m;
  throw ConfigError(str("unknown joint map '", name, "'"));
}

std::vector<std::string> joint_map_names() {
  std::vector<std::string> out;
  for (const auto& m : table()) out.push_back(m.name);
  return out;
}

at::Tensor map_joints(const at::Tensor& source, const JointMap& map) {
  SMPLCAP_CHECK(source.dim() >= 2 && source.size(-2) == map.num_source_joints, ConfigError, "map_joints(",
                map.name, "): expected [..., ", map.num_source_joints, ", C], got ", source.sizes());
  auto sizes = source.sizes().vec();
  sizes[sizes.size() - 2] = kNumKeypoints;
  at::Tensor out = torch::zeros(sizes, source.options());
  for (int k = 0; k < kNumKeypoints; ++k)
    if (map.index[k] >= 0) out.select(-2, k).copy_(source.select(-2, map.index[k]));
  return out;
}

at::Tensor unmap_joints(const at::Tensor& keypoints, const JointMap& map) {
  SMPLCAP_CHECK(keypoints.dim() >= 2 && keypoints.size(-2) == kNumKeypoints, ConfigError, "unmap_joints(", map.name,
                "): expected [..., ", kNumKeypoints, ", C], got ", keypoints.sizes());
  auto sizes = keypoints.sizes().vec();
  sizes[sizes.size() - 2] = map.num_source_joints;
  at::Tensor out = torch::zeros(sizes, keypoints.options());
  for (int k = 0; k < kNumKeypoints; ++k)
    if (map.index[k] >= 0) out.select(-2, map.index[k]).copy_(keypoints.select(-2, k));
  return out;
}

at::Tensor flip_keypoints(const at::Tensor& kp, double width) {
  SMPLCAP_CHECK(kp.dim() >= 2 && kp.size(-2) == kNumKeypoints, ConfigError,
                "flip_keypoints: expected [..., 19, C], got ", kp.sizes());
  at::Tensor idx = torch::tensor(keypoint_flip_permutation(), torch::kLong);
  at::Tensor out = kp.index_select(-2, idx).clone();
  at::Tensor missing = (out == 0).all(-1);  // [..., 19]
  at::Tensor x = out.select(-1, 0);
  if (width > 0)
    x.copy_(torch::where(missing, x, (width - 1) - x));
  else
    x.neg_();
  return out;
}

at::Tensor flip_smpl_pose(const at::Tensor& pose) {
  SMPLCAP_CHECK(pose.dim() >= 1 && pose.size(-1) == 72, ConfigError, "flip_smpl_pose: expected [..., 72], got ",
                pose.sizes());
  auto shape = pose.sizes().vec();
  shape.back() = 24;
  shape.push_back(3);
  at::Tensor j = pose.reshape(shape);
  at::Tensor idx = torch::tensor(smpl_flip_permutation(), torch::kLong);
  at::Tensor out = j.index_select(-2, idx).clone();
  out.select(-1, 1).neg_();
  out.select(-1, 2).neg_();
  return out.reshape(pose.sizes());
}

std::vector<KeypointSource> fallback_keypoint_sources(int64_t num_vertices) {
  // LSP-14 body points from SMPL joints (right = subject's right).
  std::vector<KeypointSource> s = {{8, -1},  {5, -1},  {2, -1},  {1, -1},  {4, -1},  {7, -1},  {21, -1},
                                   {19, -1}, {17, -1}, {16, -1}, {18, -1}, {20, -1}, {12, -1}};
  if (num_vertices == 6890) {
    // SMPL topology vertex ids (smplx vertex_ids.py; head top 411 as used by common SMPL tools).
    for (int64_t v : {411, 332, 2800, 6260, 583, 4071}) s.push_back({-1, v});
  } else {
    for (int i = 0; i < 6; ++i) s.push_back({15, -1});
  }
  return s;
}

}  // namespace smplcap::body
