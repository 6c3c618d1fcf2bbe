// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The one joint-map table of the data module: every dataset's joints are mapped to the training
/// keypoint set, LSP-14 followed by 5 face points (19, HMR's "cocoplus"), in this order:
///
/// | idx | name       | LSP | MPII-16 | COCO-17 | SPIN-24 | 3DHP-28 | 3DHP-17 | H36M-17 | BODY_25 |
/// |----:|------------|----:|--------:|--------:|--------:|--------:|--------:|--------:|--------:|
/// |   0 | R ankle    |   0 |       0 |      16 |       0 |      25 |      10 |       3 |      11 |
/// |   1 | R knee     |   1 |       1 |      14 |       1 |      24 |       9 |       2 |      10 |
/// |   2 | R hip      |   2 |       2 |      12 |       2 |      23 |       8 |       1 |       9 |
/// |   3 | L hip      |   3 |       3 |      11 |       3 |      18 |      11 |       4 |      12 |
/// |   4 | L knee     |   4 |       4 |      13 |       4 |      19 |      12 |       5 |      13 |
/// |   5 | L ankle    |   5 |       5 |      15 |       5 |      20 |      13 |       6 |      14 |
/// |   6 | R wrist    |   6 |      10 |      10 |       6 |      16 |       4 |      16 |       4 |
/// |   7 | R elbow    |   7 |      11 |       8 |       7 |      15 |       3 |      15 |       3 |
/// |   8 | R shoulder |   8 |      12 |       6 |       8 |      14 |       2 |      14 |       2 |
/// |   9 | L shoulder |   9 |      13 |       5 |       9 |       9 |       5 |      11 |       5 |
/// |  10 | L elbow    |  10 |      14 |       7 |      10 |      10 |       6 |      12 |       6 |
/// |  11 | L wrist    |  11 |      15 |       9 |      11 |      11 |       7 |      13 |       7 |
/// |  12 | Neck       |  12 |       8 |       – |      12 |       5 |       1 |       8 |       1 |
/// |  13 | Head top   |  13 |       9 |       – |      13 |       7 |       0 |      10 |       – |
/// |  14 | Nose       |   – |       – |       0 |      19 |       – |       – |       – |       0 |
/// |  15 | L eye      |   – |       – |       1 |      20 |       – |       – |       – |      16 |
/// |  16 | R eye      |   – |       – |       2 |      21 |       – |       – |       – |      15 |
/// |  17 | L ear      |   – |       – |       3 |      22 |       – |       – |       – |      18 |
/// |  18 | R ear      |   – |       – |       4 |      23 |       – |       – |       – |      17 |
///
/// "–" = the dataset has no such joint: it becomes (0, 0[, 0]) with visibility 0. Sources:
/// FORMATS.md §1–5, §7 (HMR's convert_coco2universal, HMR's MPII ids, SPIN's J24, the 3DHP
/// `all_joint_names`, the VideoPose3D H36M-17 order, OpenPose BODY_25). H36M-17: neck = thorax (8)
/// and head top = head (10), which is what HMR's h36m17→LSP map does.
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <string>
#include <vector>

namespace smplcap::data {

/// Number of training keypoints: LSP-14 + 5 face points.
constexpr int kNumKeypoints = 19;
/// Number of LSP body joints (the first 14 keypoints).
constexpr int kNumLspJoints = 14;

/// Names of the 19 keypoints in order ("R ankle", ..., "R ear").
const std::vector<std::string>& keypoint_names();

/// Horizontal-flip permutation of the 19 keypoints: after mirroring an image, keypoint i of the
/// flipped sample is keypoint flip_permutation()[i] of the original (left and right swapped).
const std::array<int, kNumKeypoints>& flip_permutation();

/// Horizontal-flip permutation of the 24 SMPL joints (SPIN constants.SMPL_POSE_FLIP_PERM).
const std::array<int, 24>& smpl_flip_permutation();

/// A source joint set and, for each of the 19 keypoints, its index in that set (-1 = missing).
struct JointMap {
  std::string name;                    ///< "lsp", "mpii", "coco", "spin24", "3dhp28", ...
  int num_source_joints = 0;           ///< J of the source set
  std::array<int, kNumKeypoints> index;  ///< source index per keypoint, -1 when absent
};

/// The table above, one entry per source set: "lsp", "mpii", "coco", "spin24", "3dhp28",
/// "3dhp17", "h36m17", "body25". ConfigError for an unknown name.
const JointMap& joint_map(const std::string& name);
/// Names of every map in the table.
std::vector<std::string> joint_map_names();

/// Maps `source` [..., J, C] to [..., 19, C] through `map`; missing keypoints are all zeros
/// (so their visibility/confidence channel, if any, is 0). ConfigError when J != the map's J.
at::Tensor map_joints(const at::Tensor& source, const JointMap& map);

/// Mirrors keypoints of a sample horizontally: `kp` [..., 19, C] (C ≥ 1; channel 0 is x) is
/// permuted with flip_permutation() and x ← `width` − 1 − x for pixel coordinates (pass
/// width = 0 to negate x instead, for normalised or 3D coordinates). Rows with every channel 0
/// (missing) stay all zero.
at::Tensor flip_keypoints(const at::Tensor& kp, double width);

/// Mirrors SMPL axis-angle pose parameters [..., 72] for a horizontally flipped image: joints
/// permuted with smpl_flip_permutation() and the y and z components negated (SPIN flip_pose).
at::Tensor flip_smpl_pose(const at::Tensor& pose);

}  // namespace smplcap::data
