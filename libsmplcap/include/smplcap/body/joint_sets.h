// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Joint sets and their names: the one table of them in smplcap (data, render and Python use it).
/// SMPL-24, the 19 training keypoints LSP-14 + 5 face points ("cocoplus"), flip permutations, the
/// LSP-14 bones, the fallback mapping used when a model file has no `cocoplus_regressor`
/// (docs/body_model.md), and every dataset's joints mapped to the 19 keypoints:
///
/// | idx | name           | LSP | MPII-16 | COCO-17 | SPIN-24 | 3DHP-28 | 3DHP-17 | H36M-17 | BODY_25 | COCO-18 |
/// |----:|----------------|----:|--------:|--------:|--------:|--------:|--------:|--------:|--------:|--------:|
/// |   0 | right_ankle    |   0 |       0 |      16 |       0 |      25 |      10 |       3 |      11 |      10 |
/// |   1 | right_knee     |   1 |       1 |      14 |       1 |      24 |       9 |       2 |      10 |       9 |
/// |   2 | right_hip      |   2 |       2 |      12 |       2 |      23 |       8 |       1 |       9 |       8 |
/// |   3 | left_hip       |   3 |       3 |      11 |       3 |      18 |      11 |       4 |      12 |      11 |
/// |   4 | left_knee      |   4 |       4 |      13 |       4 |      19 |      12 |       5 |      13 |      12 |
/// |   5 | left_ankle     |   5 |       5 |      15 |       5 |      20 |      13 |       6 |      14 |      13 |
/// |   6 | right_wrist    |   6 |      10 |      10 |       6 |      16 |       4 |      16 |       4 |       4 |
/// |   7 | right_elbow    |   7 |      11 |       8 |       7 |      15 |       3 |      15 |       3 |       3 |
/// |   8 | right_shoulder |   8 |      12 |       6 |       8 |      14 |       2 |      14 |       2 |       2 |
/// |   9 | left_shoulder  |   9 |      13 |       5 |       9 |       9 |       5 |      11 |       5 |       5 |
/// |  10 | left_elbow     |  10 |      14 |       7 |      10 |      10 |       6 |      12 |       6 |       6 |
/// |  11 | left_wrist     |  11 |      15 |       9 |      11 |      11 |       7 |      13 |       7 |       7 |
/// |  12 | neck           |  12 |       8 |       – |      12 |       5 |       1 |       8 |       1 |       1 |
/// |  13 | head_top       |  13 |       9 |       – |      13 |       7 |       0 |      10 |       – |       – |
/// |  14 | nose           |   – |       – |       0 |      19 |       – |       – |       – |       0 |       0 |
/// |  15 | left_eye       |   – |       – |       1 |      20 |       – |       – |       – |      16 |      15 |
/// |  16 | right_eye      |   – |       – |       2 |      21 |       – |       – |       – |      15 |      14 |
/// |  17 | left_ear       |   – |       – |       3 |      22 |       – |       – |       – |      18 |      17 |
/// |  18 | right_ear      |   – |       – |       4 |      23 |       – |       – |       – |      17 |      16 |
///
/// "–" = the dataset has no such joint: it becomes (0, 0[, 0]) with visibility 0. Sources:
/// FORMATS.md §1–5, §7 (HMR's convert_coco2universal, HMR's MPII ids, SPIN's J24, the 3DHP
/// `all_joint_names`, the VideoPose3D H36M-17 order, OpenPose BODY_25 and COCO-18: io/openpose.h reads
/// them in OpenPose's own order and names the layout; callers map them here). H36M-17: neck = thorax (8)
/// and head top = head (10), which is what HMR's h36m17→LSP map does.
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::body {

inline constexpr int kNumSmplJoints = 24;
inline constexpr int kNumLsp = 14;
inline constexpr int kNumKeypoints = 19;  ///< LSP-14 then nose, left eye, right eye, left ear, right ear
inline constexpr int kNumLspJoints = kNumLsp;  ///< the first 14 keypoints

/// Indices of the 19 keypoints by name (the table above; keypoint_names() spells them). The
/// mid-hip, which no dataset labels, is the mean of kRightHip and kLeftHip.
namespace keypoint {
inline constexpr int kRightAnkle = 0, kRightKnee = 1, kRightHip = 2, kLeftHip = 3, kLeftKnee = 4, kLeftAnkle = 5,
                     kRightWrist = 6, kRightElbow = 7, kRightShoulder = 8, kLeftShoulder = 9, kLeftElbow = 10,
                     kLeftWrist = 11, kNeck = 12, kHeadTop = 13, kNose = 14, kLeftEye = 15, kRightEye = 16,
                     kLeftEar = 17, kRightEar = 18;
}  // namespace keypoint

/// Indices of the 24 SMPL joints by name (smpl_joint_names() spells them; smpl_parents() links them).
namespace smpl_joint {
inline constexpr int kPelvis = 0, kLeftHip = 1, kRightHip = 2, kSpine1 = 3, kLeftKnee = 4, kRightKnee = 5,
                     kSpine2 = 6, kLeftAnkle = 7, kRightAnkle = 8, kSpine3 = 9, kLeftFoot = 10, kRightFoot = 11,
                     kNeck = 12, kLeftCollar = 13, kRightCollar = 14, kHead = 15, kLeftShoulder = 16,
                     kRightShoulder = 17, kLeftElbow = 18, kRightElbow = 19, kLeftWrist = 20, kRightWrist = 21,
                     kLeftHand = 22, kRightHand = 23;
}  // namespace smpl_joint

/// SMPL joint names (smplx SMPL_JOINT_NAMES order).
const std::vector<std::string>& smpl_joint_names();
/// SMPL's kinematic tree: parents[0] = −1.
const std::vector<int64_t>& smpl_parents();
/// Names of the 19 keypoints (LSP-14 + 5 face), in order, snake_case ("right_ankle", ...,
/// "head_top", ..., "right_ear"): the one spelling used everywhere.
const std::vector<std::string>& keypoint_names();
/// Left/right swap permutation of the 19 keypoints (for horizontal flips): after mirroring an
/// image, keypoint i of the flipped sample is keypoint p[i] of the original.
const std::vector<int64_t>& keypoint_flip_permutation();
/// Left/right swap permutation of the 24 SMPL joints (SPIN constants.SMPL_POSE_FLIP_PERM).
const std::vector<int64_t>& smpl_flip_permutation();
/// LSP-14 bones as keypoint index pairs (right leg, left leg, arms, hips/shoulders, neck-head).
const std::vector<std::array<int, 2>>& lsp_bones();

/// The SMPL-24 kinematic joint of each LSP-14 joint. The head top (13) has none (-1): SMPL's
/// `head` joint (15) sits inside the skull, so the head top is the regressed keypoint 13.
inline constexpr std::array<int, kNumLsp> kLspFromSmpl = {8, 5, 2, 1, 4, 7, 21, 19, 17, 16, 18, 20, 12, -1};
/// LSP-14 positions [..., 14, 3] from SMPL joints [..., 24, 3] (kLspFromSmpl) and, for the head
/// top, the keypoints [..., 19, 3] (SMPLOutput's joints and keypoints). ConfigError on other shapes.
at::Tensor lsp14_from_smpl(const at::Tensor& joints, const at::Tensor& keypoints);

/// A source joint set and, for each of the 19 keypoints, its index in that set (-1 = missing).
struct JointMap {
  std::string name;                      ///< "lsp", "mpii", "coco", "spin24", "3dhp28", ...
  int num_source_joints = 0;             ///< J of the source set
  std::array<int, kNumKeypoints> index;  ///< source index per keypoint, -1 when absent
};

/// The table above, one entry per source set: "lsp", "mpii", "coco", "spin24", "3dhp28",
/// "3dhp17", "h36m17", "body25", "coco18" (these two are OpenPose's layouts, the names
/// io::OpenPoseSequence::layout gives) and "keypoints" (the 19 keypoints themselves, for files that
/// store them already in this order). ConfigError for an unknown name.
const JointMap& joint_map(const std::string& name);
/// Names of every map in the table.
std::vector<std::string> joint_map_names();

/// Maps `source` [..., J, C] to [..., 19, C] through `map`; missing keypoints are all zeros
/// (so their visibility/confidence channel, if any, is 0). ConfigError when J != the map's J.
at::Tensor map_joints(const at::Tensor& source, const JointMap& map);

/// The inverse of map_joints: `keypoints` [..., 19, C] → [..., J, C] in the source set's order
/// (e.g. "body25" to write OpenPose files); source joints no keypoint maps to are all zeros.
/// ConfigError when the second-last dimension is not 19.
at::Tensor unmap_joints(const at::Tensor& keypoints, const JointMap& map);

/// Mirrors keypoints of a sample horizontally: `kp` [..., 19, C] (C ≥ 1; channel 0 is x) is
/// permuted with keypoint_flip_permutation() and x ← `width` − 1 − x for pixel coordinates (pass
/// width = 0 to negate x instead, for normalised or 3D coordinates). Rows with every channel 0
/// (missing) stay all zero.
at::Tensor flip_keypoints(const at::Tensor& kp, double width);

/// Mirrors SMPL axis-angle pose parameters [..., 72] for a horizontally flipped image: joints
/// permuted with smpl_flip_permutation() and the y and z components negated (SPIN flip_pose).
at::Tensor flip_smpl_pose(const at::Tensor& pose);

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

namespace smplcap::body {

/// Bone names of the 24 SMPL joints for export (mocap/export.h; table in docs/outputs.md):
/// "smpl" = smpl_joint_names(); "mixamo" = Mixamo's rig names (mixamorig:Hips, mixamorig:LeftUpLeg,
/// ..., SMPL's hand joints as mixamorig:LeftHandMiddle1 / RightHandMiddle1). ConfigError naming
/// `naming` otherwise.
const std::vector<std::string>& bone_names(const std::string& naming);

/// The T-pose of a shaped skeleton: local rotations [24, 3, 3] (float64) that put each arm's bones
/// (shoulder → elbow → wrist → hand) level along the body's ±x (left +x), each by the smallest
/// rotation, every other joint at rest. `rest_joints` [24, 3]: the shaped rest joints (y up).
at::Tensor smpl_tpose_rotations(const at::Tensor& rest_joints);

}  // namespace smplcap::body
