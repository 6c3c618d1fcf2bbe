// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/body/joint_sets.h"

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
