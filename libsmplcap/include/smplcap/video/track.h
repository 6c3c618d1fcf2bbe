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

}  // namespace smplcap::video
