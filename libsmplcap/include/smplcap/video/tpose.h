// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Finding the T-pose in a video from its 2D keypoints, for the height term (paper Eq. 16, which
/// constrains f_h(β) at the frame where the subject stands in a T-pose): the frames where both
/// arms are held out horizontally and both legs are straight and upright, for long enough.
///
/// Per frame (19 keypoints in image pixels, body/joint_sets.h order), with L = the torso length
/// (neck to mid-hip) as the scale, each test on joints detected with confidence ≥ min_confidence:
/// - arms out: for each side, the wrist and the elbow are within `arm_tolerance`·L of the
///   shoulder's height, and the wrist is farther from the body's vertical axis (the mid-hip x)
///   than the elbow, which is farther than the shoulder (an extended arm, seen from any side but
///   exactly end-on);
/// - legs straight and upright: hip, knee and ankle of each side make an angle of at least
///   `min_knee_angle` degrees at the knee, and the ankle lies below the hip within
///   `leg_tilt_deg` degrees of the image vertical;
/// - upright: the neck is above the mid-hip.
/// A run of consecutive T-pose frames of at least `min_duration` seconds counts; the first such
/// run is returned (a video starts with the calibration pose in the paper's protocol), and its
/// middle frame is the T-pose frame.
///
/// Example:
/// \code
///   auto kp = smplcap::video::track_person(smplcap::io::read_openpose("walk_openpose").people).keypoints;  // [N,19,3]
///   auto t = smplcap::video::find_tpose(kp, 30.0);
///   if (t.found()) refine_options.tpose_frame(t.frame);
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>

namespace smplcap::video {

struct TPoseOptions {
  /// Keypoints below this confidence count as not detected (the frame then fails the test).
  TORCH_ARG(double, min_confidence) = 0.2;
  /// Elbows and wrists within this many torso lengths of the shoulder height.
  TORCH_ARG(double, arm_tolerance) = 0.25;
  /// Smallest hip–knee–ankle angle (degrees) of a straight leg.
  TORCH_ARG(double, min_knee_angle) = 160.0;
  /// Largest angle (degrees) between a hip→ankle line and the image's vertical.
  TORCH_ARG(double, leg_tilt_deg) = 20.0;
  /// Shortest run of T-pose frames, in seconds (the paper's subject holds it; half a second).
  TORCH_ARG(double, min_duration) = 0.5;
};

/// Where the T-pose is: the run [start, end) of consecutive T-pose frames and its middle `frame`,
/// all -1 when no run is long enough; `is_tpose` [N] bool says which frames passed.
struct TPoseFrames {
  int64_t frame = -1, start = -1, end = -1;
  at::Tensor is_tpose;
  bool found() const { return frame >= 0; }
};

/// Which frames of `keypoints` [N, 19, 3] (x px, y px, confidence; image y down) show a T-pose,
/// and the first run lasting at least options.min_duration at `fps` frames per second (file
/// comment). ConfigError for another shape or fps ≤ 0.
TPoseFrames find_tpose(const at::Tensor& keypoints, double fps, const TPoseOptions& options = {});

}  // namespace smplcap::video
