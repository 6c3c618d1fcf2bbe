// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// OpenPose JSON keypoints (FORMATS.md; SPEC.md §6): one `*_keypoints.json` file per frame, each
/// with `people[i].pose_keypoints_2d` as flat x, y, confidence triples (v1.0 files: the key
/// `pose_keypoints`), BODY_25 (25 joints) or COCO-18 (18 joints). io reads and writes them in
/// OpenPose's own joint order and names the layout ("body25" / "coco18"); mapping them to the
/// library's 19 keypoints is body's joint table (body/joint_sets.h, the one place joint tables live):
/// `body::map_joints(people, body::joint_map(layout))` (head top has no OpenPose joint: confidence 0).
/// (Following one person through the frames is video/track.h; boxes and crops are camera/crop.h.)
///
/// Example:
/// \code
///   auto seq = smplcap::io::read_openpose("video_keypoints/");   // per frame [P_t, 25 | 18, 3]
///   const auto& map = smplcap::body::joint_map(seq.layout);
///   at::Tensor all = smplcap::body::map_joints(smplcap::io::pad_people(seq.people), map);  // [N, P_max, 19, 3]
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::io {

/// A folder of OpenPose frames.
struct OpenPoseSequence {
  std::vector<std::string> files;      ///< sorted file paths
  std::vector<int64_t> frame_index;    ///< frame number parsed from each name (the digits before
                                       ///< `_keypoints.json`), else the position
  std::vector<at::Tensor> people;      ///< per frame [P_t, J, 3] float (x px, y px, confidence) in
                                       ///< OpenPose's order, J = 25 or 18 as `layout` says
  std::string layout;                  ///< "body25" or "coco18" (of the first file with people; a
                                       ///< body/joint_sets.h map name)
};

/// The layout of OpenPose people [..., J, 3]: "body25" (J = 25) or "coco18" (J = 18), the name of
/// body's joint map for it. ConfigError for another shape.
std::string openpose_layout(const at::Tensor& people);

/// The people of one file in OpenPose's own joint order: [P, J, 3] with J = 25 or 18 (P may be 0:
/// [0, 0, 3]). People with an empty keypoint list are kept as all-zero rows when the layout is
/// known. FormatError naming the file for bad JSON, a missing `people` list or a length that is
/// not a multiple of 3 or not 25/18 joints.
at::Tensor read_openpose_file(const std::string& path);
/// Reads every `*_keypoints.json` of `folder` (sorted by name), every frame in the sequence's one
/// layout (a frame with nobody is [0, J, 3]). IoError when the folder does not exist or has no
/// such file; FormatError naming the file when one has people in the other layout.
OpenPoseSequence read_openpose(const std::string& folder);
/// Writes one OpenPose JSON file (version 1.3 layout, FORMATS.md §7) atomically: `people`
/// [P, J, 3] (x px, y px, confidence) in OpenPose's own order, BODY_25 (J = 25) or COCO-18
/// (J = 18); the library's 19 keypoints are written through body's table first
/// (`body::unmap_joints(kp, body::joint_map("coco18"))`). An undetected joint is 0, 0, 0. P may
/// be 0 (a frame with nobody). ConfigError for another shape or a non-finite value (naming the path).
void write_openpose_file(const std::string& path, const at::Tensor& people);
/// Writes a folder that read_openpose() reads back: one `<stem>_<12-digit frame>_keypoints.json`
/// per frame (OpenPose's own naming), `people[t]` [P_t, J, 3] as in write_openpose_file, frame
/// numbers first_frame, first_frame + 1, ... Returns the file paths.
std::vector<std::string> write_openpose(const std::string& folder, const std::vector<at::Tensor>& people,
                                        const std::string& stem = "frame", int64_t first_frame = 0);
/// Per-frame people [P_t, J, 3] (one J for all) padded to [N, P_max, J, 3] (absent people all zero;
/// no frames: [0, 0, 19, 3]). ConfigError when the frames' J differ.
at::Tensor pad_people(const std::vector<at::Tensor>& people);

}  // namespace smplcap::io
