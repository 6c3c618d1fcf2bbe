// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The body in the world (issue 28): the floor plane fitted robustly to the feet where they rest,
/// per-frame foot contact with hysteresis, and the quality of the world motion over that floor.
///
/// Floor. A foot slower than FloorOptions::still_speed (m/s; the larger of its steps to the previous and
/// the next frame, so a frame that jumps away and back is fast) is a candidate
/// floor point (the SMPL ankles, over the whole clip; with detections, only where the ankle keypoint
/// was detected). A plane is fitted to them by RANSAC (three-point planes within max_tilt_deg of the
/// camera's up, inliers within inlier_m, then least squares on the inliers), so one bad frame no
/// longer sets the floor as the single lowest ankle did. When the inliers span no area (a subject
/// standing on one spot: the feet give two points), the plane keeps the camera's up and only its
/// height is fitted (the median). Its tilt against the level camera is the camera's pitch and roll.
/// Too few candidate points (nobody stands still, the feet never seen) is no floor: Floor::found is
/// false with a message, and there are no contacts.
///
/// Contacts. A foot enters contact when its distance to the floor (above or below) is below
/// enter_height_m and its speed below enter_speed, and stays in contact until that distance exceeds
/// exit_height_m or its speed exit_speed (hysteresis: no flicker at the thresholds). A foot far under
/// the floor is a bad frame, not a contact.
///
/// Example:
/// \code
///   auto wm = smplcap::mocap::world_motion(body, result, smplcap::mocap::RootMotionOptions().up("camera"));
///   auto ankles = wm.joints.index_select(1, torch::tensor({7, 8}));        // [T, 2, 3]
///   auto floor = smplcap::mocap::fit_floor(ankles, wm.fps);               // .normal, .offset, .tilt_deg
///   auto contact = smplcap::mocap::foot_contacts(ankles, floor, wm.fps);  // [T, 2] bool
///   smplcap::mocap::assess_world(body, result);  // result.contacts and the report's quality measures
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <limits>
#include <string>

#include "smplcap/body/joint_sets.h"
#include "smplcap/body/smpl.h"
#include "smplcap/eval/quality.h"
#include "smplcap/io/capture_result.h"

namespace smplcap::mocap {

/// The feet of the world motion: SMPL's left and right ankle (the columns of CaptureResult::contacts).
inline constexpr int64_t kLeftFootJoint = body::smpl_joint::kLeftAnkle, kRightFootJoint = body::smpl_joint::kRightAnkle;

/// Thresholds of fit_floor().
struct FloorOptions {
  /// m/s: a foot slower than this is a candidate floor point.
  TORCH_ARG(double, still_speed) = 0.25;
  /// m: a candidate within this distance of a plane supports it.
  TORCH_ARG(double, inlier_m) = 0.03;
  /// RANSAC draws (deterministic, seeded).
  TORCH_ARG(int64_t, iterations) = 256;
  TORCH_ARG(int64_t, seed) = 0;
  /// Fewer candidate points than this: no floor.
  TORCH_ARG(int64_t, min_points) = 10;
  /// Planes tilted more than this against the camera's up are not a floor (degrees).
  TORCH_ARG(double, max_tilt_deg) = 30.0;
  /// m: inliers whose second principal spread is below this span no area (one spot): the camera's
  /// up is kept and only the height fitted.
  TORCH_ARG(double, min_spread_m) = 0.05;
};

/// A floor plane n·x = offset (n unit, pointing up) in the frame of the points it was fitted to.
struct Floor {
  bool found = false;
  at::Tensor normal;  ///< [3] float64
  double offset = 0;
  double tilt_deg = std::numeric_limits<double>::quiet_NaN();  ///< angle between n and +y
  int64_t candidates = 0, inliers = 0;
  bool tilt_fitted = false;  ///< false: the inliers span no area, n is +y (the height alone was fitted)
  std::string message;       ///< why none was found ("" when found)
  /// Heights of `points` [..., 3] above the plane (n·x − offset) → [...].
  at::Tensor height(const at::Tensor& points) const;
};

/// The floor of `feet` [T, F, 3] (metres, y up) at `fps` (file comment). `visible` [T, F] (undefined =
/// all): feet not seen in a frame are no candidates. ConfigError for another shape or fps ≤ 0.
Floor fit_floor(const at::Tensor& feet, double fps, const FloorOptions& options = {}, const at::Tensor& visible = {});

/// Thresholds of foot_contacts() (file comment).
struct ContactOptions {
  TORCH_ARG(double, enter_height_m) = 0.05;
  TORCH_ARG(double, exit_height_m) = 0.08;
  TORCH_ARG(double, enter_speed) = 0.3;  ///< m/s
  TORCH_ARG(double, exit_speed) = 0.6;   ///< m/s
};

/// Per-frame contact [T, F] bool of `feet` [T, F, 3] over `floor` (found) at `fps`, with hysteresis.
/// All false when the floor was not found.
at::Tensor foot_contacts(const at::Tensor& feet, const Floor& floor, double fps, const ContactOptions& options = {});

/// Options of assess_world().
struct WorldOptions {
  TORCH_ARG(FloorOptions, floor) = {};
  TORCH_ARG(ContactOptions, contact) = {};
  TORCH_ARG(eval::QualityOptions, quality) = {};
  /// Focal length (px) of the world motion (RootMotionOptions::focal; 0 = max(W, H)).
  TORCH_ARG(double, focal) = 0.0;
  /// An ankle keypoint counts as seen at this detector confidence or more.
  TORCH_ARG(double, min_ankle_confidence) = 0.3;
};

/// What assess_world() found.
struct WorldAssessment {
  Floor floor;
  at::Tensor contacts;  ///< [T, 2] bool (left, right ankle); undefined without a floor
  at::Tensor heights;   ///< [T, 2] ankle heights above the floor (m); undefined without a floor
  at::Tensor feet;      ///< [T, 2, 3] the ankles in the level camera's world frame (y up, m)
};

/// The world motion of `r` seen through a level camera (world_motion with up "camera", not
/// grounded), its floor and contacts, and the quality measures: fills r.contacts ([N, 2] int64;
/// left unset without a floor), r.report's jitter, foot_sliding_mm, below_floor_fraction,
/// floor_tilt_deg and contact_frames, and adds a warning when no floor was found (why). Returns what
/// it found.
WorldAssessment assess_world(const body::SMPL& model, io::CaptureResult& r, const WorldOptions& options = {});

}  // namespace smplcap::mocap
