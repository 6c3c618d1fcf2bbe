// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Pose-accuracy metrics used by the trainer's validation, `smplcap evaluate` and the video
/// refinement checks: MPJPE, PA-MPJPE (similarity Procrustes), PCK and acceleration error.
///
/// All functions are pure tensor functions: dtype and device follow the inputs, the units of the
/// result are those of the input (multiply metres by 1000 for the customary millimetres). They are
/// evaluation code and run without autograd.
///
/// Example:
/// \code
///   namespace ev = smplcap::eval;
///   auto err = ev::mpjpe(pred, gt, ev::MetricOptions().root_joints(ev::kLspMidHip));  // [B]
///   double mm = 1000.0 * err.mean().item<double>();
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "smplcap/body/joint_sets.h"

namespace smplcap::eval {

/// Root joints for LSP-14 ordered keypoints: the mid-hip (right hip, left hip; body/joint_sets.h's
/// named indices), SPEC §5's alignment point for L_3d.
inline const std::vector<int64_t> kLspMidHip{body::keypoint::kRightHip, body::keypoint::kLeftHip};
/// Root joint of the SMPL-24 set: the pelvis.
inline const std::vector<int64_t> kSmplPelvis{body::smpl_joint::kPelvis};
/// LSP-14 head segment used by PCKh: neck to head top.
inline constexpr int64_t kLspNeck = body::keypoint::kNeck;
inline constexpr int64_t kLspHeadTop = body::keypoint::kHeadTop;

/// Options shared by the 3D metrics.
struct MetricOptions {
  /// Joints whose mean is subtracted from prediction and ground truth before comparing (per sample);
  /// empty = compare as given. Ignored by pa_mpjpe, whose alignment removes translation anyway.
  TORCH_ARG(std::vector<int64_t>, root_joints) = {};
  /// Optional [B, J] weights (1 = joint has ground truth, 0 = missing). Missing joints do not count
  /// in the mean, nor in the Procrustes fit of pa_mpjpe. A sample with no valid joint gives NaN.
  TORCH_ARG(at::Tensor, mask) = {};
};

/// Mean per-joint position error. pred, gt: [B, J, 3] (or [J, 3]) → [B] (or scalar): the mean over
/// joints of the Euclidean distance ‖pred_j − gt_j‖ after the optional root alignment.
at::Tensor mpjpe(const at::Tensor& pred, const at::Tensor& gt, const MetricOptions& options = {});

/// Procrustes-aligned MPJPE: each prediction is mapped onto its ground truth by the least-squares
/// similarity transform (geometry::procrustes_align: scale, rotation without reflection, translation; Umeyama 1991, weighted by
/// the mask), then MPJPE. pred, gt: [B, J, 3] → [B].
at::Tensor pa_mpjpe(const at::Tensor& pred, const at::Tensor& gt, const MetricOptions& options = {});

/// Percentage of correct keypoints: the fraction of visible joints whose 2D error is at most
/// `threshold` × `reference` (per sample). pred, gt: [B, J, 2]; visibility: [B, J] (undefined = all
/// visible); reference: [B] lengths (undefined = the LSP-14 head segment ‖gt[12] − gt[13]‖, i.e.
/// PCKh; needs J ≥ 14). Returns [B] in [0, 1]; NaN for a sample with no visible joint.
at::Tensor pck(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& visibility = {},
               double threshold = 0.5, const at::Tensor& reference = {});

/// LSP-14 head segment length per sample, gt [B, J ≥ 14, 2|3] → [B].
at::Tensor lsp_head_size(const at::Tensor& gt);

/// Acceleration error (as in HMMR/VIBE): the mean over joints of ‖a_pred − a_gt‖ with the second
/// difference a_t = x_{t−1} − 2·x_t + x_{t+1}. pred, gt: [T, J, 3], T ≥ 3 → [T − 2] (entry k is
/// frame k + 1). `valid` [T] (undefined = all): an entry counts only where its three frames are valid,
/// others are NaN. `frame_index` [T] (undefined = rows are consecutive frames): an entry counts only
/// where its three frames are one frame apart (a gap is no acceleration), others are NaN.
at::Tensor accel_error(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& valid = {},
                       const at::Tensor& frame_index = {});

/// The interior angle at `b` of the path a–b–c in degrees, [0, 180] (180 = straight): a, b, c
/// [..., D] points (D = 2 or 3, one shape) → [...] float64. NaN where a segment has zero length.
/// The one joint-angle measure: compare's knee angle, the standing test of the world motion and the
/// T-pose finder's straight legs use it.
at::Tensor interior_angle_deg(const at::Tensor& a, const at::Tensor& b, const at::Tensor& c);

/// The thresholds of foot contact (y up, metres): a reference ankle rests in a step between two
/// consecutive frames when it is at most `contact_height_m` above its lowest point over the clip
/// and moves less than `contact_still_m` in that step.
struct FootSkatingOptions {
  TORCH_ARG(double, contact_height_m) = 0.03;
  TORCH_ARG(double, contact_still_m) = 0.005;
  /// The ankles, as joint indices of pred and reference (default: the LSP / keypoint ankles).
  TORCH_ARG(std::vector<int64_t>, ankles) =
      std::vector<int64_t>({body::keypoint::kRightAnkle, body::keypoint::kLeftAnkle});
};

/// Foot skating and the steps it averages.
struct FootSkating {
  double mm_per_frame = std::numeric_limits<double>::quiet_NaN();  ///< NaN when no step is in contact
  int64_t steps = 0;  ///< ankle steps in contact (over all ankles)
};

/// Foot skating: the mean horizontal (x, z) distance pred's ankle moves in a step (mm/frame) over the
/// steps where the reference's ankle rests (FootSkatingOptions). pred, reference: [T, J, 3] metres,
/// y up, in one frame (aligned); `frame_index` [T] (undefined = consecutive): a step joins rows one
/// frame apart. ConfigError on other shapes.
FootSkating foot_skating(const at::Tensor& pred, const at::Tensor& reference, const at::Tensor& frame_index = {},
                         const FootSkatingOptions& options = {});

/// Mean of the finite entries of `values` as a double (NaN when none): the summary the trainer logs.
double finite_mean(const at::Tensor& values);

}  // namespace smplcap::eval
