// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// OpenPose JSON keypoints (FORMATS.md; SPEC.md §6): one `*_keypoints.json` file per frame, each
/// with `people[i].pose_keypoints_2d` as flat x, y, confidence triples (v1.0 files: the key
/// `pose_keypoints`), BODY_25 (25 joints) or COCO-18 (18 joints), mapped to the library's 19
/// keypoints (LSP-14 + 5 face, body/joint_sets.h; head top has no OpenPose joint: confidence 0).
/// Also: following one person through a video, per-frame boxes and the crop transforms that map
/// normalised crop coordinates back to image pixels.
///
/// Example:
/// \code
///   auto seq = smplcap::io::read_openpose("video_keypoints/");   // per frame [P_t, 19, 3]
///   at::Tensor kp = smplcap::io::track_person(seq.people);       // [N, 19, 3] (zeros where lost)
///   at::Tensor A = smplcap::io::crop_transforms(smplcap::io::keypoint_boxes(kp));  // [N, 2, 3]
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::io {

/// A folder of OpenPose frames.
struct OpenPoseSequence {
  std::vector<std::string> files;      ///< sorted file paths
  std::vector<int64_t> frame_index;    ///< frame number parsed from each name (the digits before
                                       ///< `_keypoints.json`), else the position
  std::vector<at::Tensor> people;      ///< per frame [P_t, 19, 3] float (x px, y px, confidence)
  std::string layout;                  ///< "body25" or "coco18" (of the first file with people)
};

/// The people of one file in OpenPose's own joint order: [P, J, 3] with J = 25 or 18 (P may be 0:
/// [0, 0, 3]). People with an empty keypoint list are kept as all-zero rows when the layout is
/// known. FormatError naming the file for bad JSON, a missing `people` list or a length that is
/// not a multiple of 3 or not 25/18 joints.
at::Tensor read_openpose_file(const std::string& path);
/// [..., J, 3] in BODY_25 (J = 25) or COCO-18 (J = 18) order → [..., 19, 3].
at::Tensor openpose_to_keypoints(const at::Tensor& openpose);
/// Reads every `*_keypoints.json` of `folder` (sorted by name) and maps them to 19 keypoints.
/// IoError when the folder does not exist or has no such file.
OpenPoseSequence read_openpose(const std::string& folder);
/// Writes one OpenPose JSON file (version 1.3 layout, FORMATS.md §7) atomically: `people`
/// [P, J, 3] (x px, y px, confidence) in OpenPose's own order, BODY_25 (J = 25) or COCO-18
/// (J = 18), or the library's 19 keypoints (J = 19), written in the COCO-18 layout, which
/// read_openpose_file + openpose_to_keypoints read back unchanged (head top, which COCO-18 lacks,
/// comes back as 0). An undetected joint is 0, 0, 0. P may be 0 (a frame with nobody).
/// ConfigError for another shape or a non-finite value (naming the path).
void write_openpose_file(const std::string& path, const at::Tensor& people);
/// Writes a folder that read_openpose() reads back: one `<stem>_<12-digit frame>_keypoints.json`
/// per frame (OpenPose's own naming), `people[t]` [P_t, J, 3] as in write_openpose_file, frame
/// numbers first_frame, first_frame + 1, ... Returns the file paths.
std::vector<std::string> write_openpose(const std::string& folder, const std::vector<at::Tensor>& people,
                                        const std::string& stem = "frame", int64_t first_frame = 0);
/// Per-frame people padded to [N, P_max, 19, 3] (absent people all zero).
at::Tensor pad_people(const std::vector<at::Tensor>& people);

/// Options of track_person().
struct TrackOptions {
  /// Keypoints with confidence at or below this do not count for boxes.
  TORCH_ARG(double, min_confidence) = 0.05;
  /// Minimum box overlap (IoU) with the last tracked box to continue the track.
  TORCH_ARG(double, min_iou) = 0.1;
  /// After this many frames without a match, the largest person is taken again.
  TORCH_ARG(int64_t, reacquire_after) = 5;
};

/// Follows one person: the largest (box diagonal) in the first frame with anyone, then each frame
/// the person whose keypoint box overlaps the previous tracked box most; frames where nobody
/// matches are all zero (undetected), and after `reacquire_after` such frames the largest person
/// is picked again. `people` per frame [P_t, 19, 3] → [N, 19, 3]. Optionally returns the chosen
/// index per frame (−1 = none) in `chosen`.
at::Tensor track_person(const std::vector<at::Tensor>& people, const TrackOptions& options = {},
                        std::vector<int64_t>* chosen = nullptr);

/// Boxes [N, 4] = x0, y0, x1, y1 of the keypoints [N, 19, 3] with confidence > min_confidence
/// (at least 2 points). Frames without a box take the nearest frame's box (held); NaN rows when
/// no frame has one.
at::Tensor keypoint_boxes(const at::Tensor& keypoints, double min_confidence = 0.05);

/// Crop transforms [N, 2, 3] float64 for boxes [N, 4] (SPEC.md §5: the box diagonal scaled to
/// `target_diagonal` pixels, a `crop_size` square around the box centre), mapping normalised crop
/// coordinates [−1, 1]² to image pixels: x_img = A[:, :2]·x_norm + A[:, 2].
at::Tensor crop_transforms(const at::Tensor& boxes, double target_diagonal = 150.0, int64_t crop_size = 224);

}  // namespace smplcap::io
