// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Following one person through a video's per-frame detections (OpenPose files or the built-in
/// detector): the largest person first, then by box overlap. The boxes are camera::keypoint_box
/// (the one keypoint box of the library).
///
/// Example:
/// \code
///   auto seq = smplcap::io::read_openpose("walk_openpose/");
///   auto track = smplcap::video::track_person(seq.people);                     // .keypoints [N, 19, 3]
///   auto boxes = smplcap::camera::keypoint_boxes(track.keypoints);            // [N, 4]
///   auto A = smplcap::camera::crop_transforms(boxes);                         // [N, 2, 3]
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <vector>

namespace smplcap::video {

/// Options of track_person().
struct TrackOptions {
  /// Keypoints with confidence at or below this do not count for boxes.
  TORCH_ARG(double, min_confidence) = 0.05;
  /// Minimum box overlap (IoU) with the last tracked box to continue the track.
  TORCH_ARG(double, min_iou) = 0.1;
  /// After more than this many frames without a match, the largest person is taken again.
  TORCH_ARG(int64_t, reacquire_after) = 5;
  /// The person to follow: {x, y, w, h}, a box around them in the first frame's pixels (top-left
  /// corner and size; CLI --person X,Y,W,H). Empty: the largest person. With a box, the first
  /// person is the one whose keypoint box overlaps it most (IoU ≥ min_iou, in the first frame
  /// that has one), and a lost track is taken up only by a person overlapping its last box. The
  /// built-in detector takes the same box (keypoints::DetectOptions::person).
  TORCH_ARG(std::vector<double>, person) = {};
};

/// The followed person.
struct TrackResult {
  at::Tensor keypoints;         ///< [N, 19, 3] float32 (x px, y px, confidence); zeros where lost
  std::vector<int64_t> chosen;  ///< [N] the person index picked in each frame, −1 where none
};

/// Follows one person: the largest (box diagonal) in the first frame with anyone, then each frame
/// the person whose keypoint box overlaps the previous tracked box most (IoU ≥ min_iou); frames
/// where nobody matches are all zero (undetected), and after more than `reacquire_after` such
/// frames the largest person is picked again. `people`: per frame [P_t, 19, 3] (P_t may be 0).
/// ConfigError naming the frame for another shape.
TrackResult track_person(const std::vector<at::Tensor>& people, const TrackOptions& options = {});

/// The bits of a frame's detection flag (io::CaptureResult::detection_flags; 0 = the detection holds).
enum DetectionFlag : int64_t {
  kDetectionPartial = 1,  ///< fewer than min_confident_keypoints confident body keypoints
  kDetectionSize = 2,     ///< box diagonal off its neighbours' median by more than max_size_ratio
  kDetectionJump = 4,     ///< box centre off its neighbours' median centre by more than max_jump diagonals
  kDetectionMissing = 8,  ///< no box at all (fewer than two keypoints)
};

/// Options of check_detections(): each frame's detection against its neighbours in time.
struct DetectionCheckOptions {
  /// false: every detection is taken as it is (no flag, no repair).
  TORCH_ARG(bool, enabled) = true;
  /// A body keypoint counts as confident at this confidence or more (as PlausibilityOptions).
  TORCH_ARG(double, confident_score) = 0.5;
  /// A frame with fewer confident of the 14 body (LSP-14) keypoints is partial.
  TORCH_ARG(int64_t, min_confident_keypoints) = 8;
  /// Neighbours: the frames within this many rows before and after (not the frame itself).
  TORCH_ARG(int64_t, window) = 7;
  /// A box whose diagonal is more than this factor smaller or larger than the median diagonal of
  /// its good neighbours is flagged (a partial detection's crop is 3-4x too small).
  TORCH_ARG(double, max_size_ratio) = 1.8;
  /// A box whose centre lies farther than this many median diagonals from its good neighbours'
  /// median centre is flagged (a jump; a walker moves about 0.1 diagonal in 7 frames at 30 fps).
  TORCH_ARG(double, max_jump) = 0.5;
  /// A flagged frame's keypoints are interpolated (linearly in rows) from the nearest good frames
  /// before and after (held at the clip's ends) with the smaller of their confidences times this.
  TORCH_ARG(double, repaired_weight) = 0.5;
  /// A frame flagged only partial (its box agrees with the neighbours') is repaired too; false keeps
  /// its keypoints, whose low confidences then weight the 2D term. Measured on reproduce --quick
  /// (docs/video.md): repairing them lowers turned_left's foot skating from 49 to 27 mm/frame.
  TORCH_ARG(bool, repair_partial) = true;
};

/// The checked detections.
struct DetectionCheck {
  at::Tensor keypoints;  ///< [N, 19, 3] float32: the good frames as given, the flagged ones repaired (DetectionCheckOptions::repair_partial)
  at::Tensor flags;      ///< [N] int64 DetectionFlag bits (0 = held)
  int64_t flagged = 0;   ///< frames with a flag
  /// false when no frame held (nothing to interpolate from): `keypoints` are then the input.
  bool repaired = true;
};

/// Checks each frame's detection of one person (`keypoints` [N, 19, 3] x px, y px, confidence) against
/// its neighbours (DetectionCheckOptions): partial, off-size, jumping and missing detections are
/// flagged and interpolated from the good frames at a lower confidence, so the crop and the 2D term
/// of that frame follow the neighbours. ConfigError for another shape.
DetectionCheck check_detections(const at::Tensor& keypoints, const DetectionCheckOptions& options = {});

}  // namespace smplcap::video
