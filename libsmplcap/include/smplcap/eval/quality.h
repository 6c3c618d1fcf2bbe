// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Quality a user can read on their own video, no ground truth needed (issue 28): jitter of the
/// world joints, foot sliding on the detected contacts, time below the floor. mocap::assess_world
/// puts them in every capture's report (io::CaptureReport) and result file.
///
/// Example:
/// \code
///   namespace ev = smplcap::eval;
///   double j = ev::jitter(world_joints, 30.0);                       // m/s³
///   double s = ev::foot_sliding_mm(ankles, contacts);                 // mm/frame
///   double b = ev::below_floor_fraction(heights, ev::QualityOptions());
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

namespace smplcap::eval {

/// The thresholds of the quality measures.
struct QualityOptions {
  /// A foot counts as below the floor when its height is below −below_floor_m (m).
  TORCH_ARG(double, below_floor_m) = 0.02;
};

/// Jitter: the mean over frames and joints of ‖x_{t+3} − 3x_{t+2} + 3x_{t+1} − x_t‖ · fps³ (m/s³ for
/// metres), the third difference of `joints` [T, J, 3] (as GVHMR and WHAM report it). NaN for T < 4.
/// ConfigError for another shape or fps ≤ 0.
double jitter(const at::Tensor& joints, double fps);

/// Foot sliding: the mean distance, perpendicular to `up` ([3], undefined = +y), that a foot moves
/// in a step between two consecutive frames where it is in contact in both, in mm per frame.
/// `feet` [T, F, 3] metres, `contacts` [T, F] (non-zero = in contact). NaN when no step is in contact.
double foot_sliding_mm(const at::Tensor& feet, const at::Tensor& contacts, const at::Tensor& up = {});

/// The fraction of frames [0, 1] in which a foot's height (`heights` [T, F], metres above the floor)
/// is below −options.below_floor_m. NaN for T = 0.
double below_floor_fraction(const at::Tensor& heights, const QualityOptions& options = {});

}  // namespace smplcap::eval
