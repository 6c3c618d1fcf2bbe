// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The paper's comparison against a reference mocap (Section 3, SPEC.md §7): a capture result and a
/// reference BVH (e.g. iPi Mocap Studio's export) compared on the right wrist's height above the
/// floor (cm) and the right knee's angle (degrees): max, mean and variance of the absolute
/// deviation over time; MPJPE / PA-MPJPE / acceleration error (smplcap::eval) when the reference has
/// all LSP-14. Our clock is frame_index / the result's frame_rate().
///
/// Steps: (1) our motion in the world frame (mocap::world_motion: y up); our joints are SMPL's
/// kinematic joints mapped to LSP-14 (head top: the regressed keypoint), the reference's are mapped
/// by name (body::resolve_bvh_keypoints, the iPi alias table), y up in both. (2) Floor: in each, the
/// lowest ankle over the whole sequence (heights are measured from it; the ankle-to-sole distance is
/// the same on both sides up to the skeletons' difference). (3) Time offset τ (ours at t ≙ reference
/// at t + τ): the lag maximising the normalised cross-correlation of the sync measure, both sampled
/// at our frame times, refined to sub-frame by a parabola through the peak. (4) The reference is
/// resampled at our times + τ (linear interpolation) on the overlap, and the statistics computed.
/// (5) World frames: ours is camera-centred, the reference has its own heading and origin, both y
/// up. With `align` "heading" (the default) ours is turned about the vertical by the least-squares
/// fit of the root-centred LSP-14 joints of every overlap frame (geometry::heading_align:
/// Procrustes without scale, rotation restricted to the vertical axis; root-centred, so the body's
/// orientation decides it and not the root trajectory, whose depth a single view knows least), then
/// shifted horizontally by the mean offset of the roots (mid-hips); heights stay floor to floor.
/// Heights and knee angles do not depend on it; the 3D metrics do. Knee angle: 180° − the angle between hip−knee and ankle−knee (0 = straight leg).
///
/// Clock: frame k of ours is at frame_index[k] / fps, so frames missing from a result (gaps in
/// frame_index) are matched by time, not by row; an acceleration needs three frames one
/// frame_index apart, other triples are left out.
///
/// Example:
/// \code
///   auto cmp = smplcap::mocap::compare_to_reference(body, smplcap::io::read_capture_result("r.h5"),
///                                                 smplcap::io::read_bvh("ipi.bvh"));
///   std::cout << cmp.to_text();
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <limits>
#include <string>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/io/bvh.h"
#include "smplcap/mocap/motion.h"

namespace smplcap::mocap {

struct CompareOptions {
  /// Joint whose height is measured (an LSP keypoint name: right_wrist, left_wrist, right_ankle, ...).
  TORCH_ARG(std::string, joint) = "right_wrist";
  /// Measures to report: "height" (of `joint`, cm) and/or "knee_angle" (right knee, degrees).
  TORCH_ARG(std::vector<std::string>, measures) = std::vector<std::string>({"height", "knee_angle"});
  /// Measure used to find the time offset; "" = the first of `measures`.
  TORCH_ARG(std::string, sync_measure) = "";
  /// Largest time offset searched (s).
  TORCH_ARG(double, max_offset_s) = 5.0;
  /// A known time offset τ (s) instead of the estimate; NaN = estimate.
  TORCH_ARG(double, time_offset_s) = std::numeric_limits<double>::quiet_NaN();
  /// Metres per reference file unit; 0 = guess (cm when the skeleton is taller than 3 units, else m).
  TORCH_ARG(double, reference_unit) = 0;
  /// Root motion options for our side.
  TORCH_ARG(mocap::RootMotionOptions, root) = {};
  /// World-frame alignment before the 3D metrics: "heading" (file comment, step 5) or "none".
  TORCH_ARG(std::string, align) = "heading";
};

/// One measure over the common times.
struct MeasureComparison {
  std::string name;  ///< "height" or "knee_angle"
  std::string unit;  ///< "cm" or "deg"
  std::string joint; ///< measured joint
  double max = 0, mean = 0, variance = 0;  ///< of |ours − reference|
  at::Tensor time;       ///< [M] seconds (our clock)
  at::Tensor ours;       ///< [M]
  at::Tensor reference;  ///< [M] resampled at time + offset
  at::Tensor abs_diff;   ///< [M]
};

struct Comparison {
  double time_offset_s = 0;  ///< τ: ours at t ≙ reference at t + τ
  double correlation = 0;    ///< normalised cross-correlation at τ (NaN when τ was given)
  bool offset_estimated = true;
  double floor_ours_m = 0, floor_reference_m = 0;  ///< floor heights found (lowest ankle), m
  double reference_unit = 0.01;                    ///< metres per reference unit used
  int64_t frames = 0;                              ///< our frames on the overlap
  std::vector<MeasureComparison> measures;
  /// The world alignment applied to ours (step 5): "heading" or "none", the turn about the
  /// vertical (degrees) and the horizontal shift (m, x and z).
  std::string align = "heading";
  double heading_deg = 0;
  double shift_x_m = 0, shift_z_m = 0;
  /// When the reference has all LSP-14 (NaN otherwise), by smplcap::eval over the overlap's frames,
  /// after the alignment: MPJPE (mm, mid-hip aligned per frame), PA-MPJPE (mm), world MPJPE (mm, no
  /// per-frame alignment: the trajectory counts), and the acceleration error as VIBE computes it
  /// (root-relative: both mid-hip centred, mm/frame², eval::accel_error) over the frames whose
  /// neighbours one frame_index away on each side are on the overlap.
  bool has_lsp14 = false;
  double mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double pa_mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double world_mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double accel_error_mm = std::numeric_limits<double>::quiet_NaN();  ///< mm/frame²
  int64_t accel_frames = 0;  ///< frames the acceleration error averages
  /// Foot skating: the mean horizontal speed of our ankle (mm/frame, after the alignment) over the
  /// steps (two frames one frame_index apart) where the reference's same ankle is in contact
  /// (eval::foot_skating with eval::FootSkatingOptions' thresholds: near its lowest height over the
  /// overlap and barely moving). Both ankles count.
  double foot_skating_mm = std::numeric_limits<double>::quiet_NaN();
  int64_t contact_steps = 0;  ///< the ankle steps it averages
  at::Tensor ours_lsp14;       ///< [M, 14, 3] world (m), on the overlap, aligned to the reference
  at::Tensor reference_lsp14;  ///< [M, 14, 3] resampled (m), floor-aligned like ours
  at::Tensor frame_index;      ///< [M] our frame_index of those rows
  std::string result_source, reference_source;

  /// A readable table.
  std::string to_text() const;
  /// JSON object (numbers, plus per-measure series when `series`).
  std::string to_json(bool series = false) const;
};

/// Compares (file comment). FormatError when the reference lacks a required LSP joint (naming the
/// file and the joint) and ConfigError for an unknown measure/joint or when the two share no time.
Comparison compare_to_reference(const body::SMPL& model, const io::CaptureResult& result, const io::Bvh& reference,
                                const CompareOptions& options = {});

/// Writes `comparison` into `folder` (created): comparison.txt (to_text), comparison.json (to_json with
/// the series) and one figure per measure, <name>.png (ours and the reference over time). Every
/// file atomically; returns the paths written.
std::vector<std::string> write_comparison(const Comparison& comparison, const std::string& folder);

/// Height (y) of LSP keypoint `joint` above `floor` per frame, in cm: `lsp` [T, 14|19, 3] metres.
at::Tensor joint_height_cm(const at::Tensor& lsp, const std::string& joint, double floor_m);
/// The floor of an LSP-14 motion [T, 14, 3] (metres, y up): the lowest height either ankle reaches.
double lowest_ankle(const at::Tensor& lsp);
/// Right knee angle (degrees, 0 = straight) per frame from LSP keypoints [T, 14|19, 3].
at::Tensor knee_angle_deg(const at::Tensor& lsp, bool right = true);
/// Time offset τ maximising the normalised cross-correlation of `ours` sampled at `t_ours` [N]
/// with `reference` sampled at `t_ref` [M] (both seconds): ours(t) ≙ reference(t + τ), |τ| ≤
/// max_offset. Returns {τ, correlation}.
std::pair<double, double> estimate_time_offset(const at::Tensor& t_ours, const at::Tensor& ours, const at::Tensor& t_ref,
                                               const at::Tensor& reference, double max_offset);

}  // namespace smplcap::mocap
