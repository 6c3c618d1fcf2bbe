// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Joint sets and their names: SMPL-24, LSP-14 + 5 face points ("cocoplus", 19), and the fallback
/// mapping used when a model file has no `cocoplus_regressor` (docs/body_model.md).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::body {

inline constexpr int kNumSmplJoints = 24;
inline constexpr int kNumLsp = 14;
inline constexpr int kNumKeypoints = 19;  ///< LSP-14 then nose, left eye, right eye, left ear, right ear

/// SMPL joint names (smplx SMPL_JOINT_NAMES order).
const std::vector<std::string>& smpl_joint_names();
/// SMPL's kinematic tree: parents[0] = −1.
const std::vector<int64_t>& smpl_parents();
/// Names of the 19 keypoints (LSP-14 + 5 face), in order.
const std::vector<std::string>& keypoint_names();
/// Left/right swap permutation of the 19 keypoints (for horizontal flips).
const std::vector<int64_t>& keypoint_flip_permutation();
/// Left/right swap permutation of the 24 SMPL joints (SPIN's pose flip).
const std::vector<int64_t>& smpl_flip_permutation();

/// Fallback keypoints for files without `cocoplus_regressor`: each keypoint is either an SMPL
/// joint (`joint` ≥ 0) or a mesh vertex (`vertex` ≥ 0, SMPL topology ids: head top 411, nose 332,
/// eyes 2800/6260, ears 583/4071 as in smplx's vertex_ids).
struct KeypointSource {
  int64_t joint = -1;
  int64_t vertex = -1;
};
/// The mapping for a model with `num_vertices` vertices (vertex sources need SMPL's 6890-vertex
/// topology; for other meshes head top and face points fall back to the head joint).
std::vector<KeypointSource> fallback_keypoint_sources(int64_t num_vertices);

}  // namespace smplcap::body
