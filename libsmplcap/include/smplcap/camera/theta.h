// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Θ, the generator's 85 outputs (SPEC.md §2 **decision**: HMR's order): the weak-perspective
/// camera of Eq. (3) (camera/projection.h) followed by the SMPL parameters.
///
///   Θ = [ s, tx, ty | global_orient (3, axis-angle) | body_pose (69 = 23 × 3) | betas (10) ]
///         0  1   2    3..5                            6..74                      75..84
///
/// The views below are slices (no copy) of a [B, 85] tensor; autograd flows through them.
/// (nets/theta.h adds Θ's mean values, the regressor's starting point.)
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace smplcap::camera {

constexpr int64_t kThetaDim = 85;
constexpr int64_t kCamOffset = 0, kCamDim = 3;
constexpr int64_t kPoseOffset = 3, kPoseDim = 72;  ///< global_orient + body_pose
constexpr int64_t kBodyPoseOffset = 6, kBodyPoseDim = 69;
constexpr int64_t kBetasOffset = 75, kBetasDim = 10;

/// theta [B, 85] → camera [B, 3] = [s, tx, ty] (the `cam` of weak_perspective_project).
at::Tensor theta_cam(const at::Tensor& theta);
/// theta [B, 85] → full pose [B, 72] (global orientation first).
at::Tensor theta_pose(const at::Tensor& theta);
/// theta [B, 85] → global orientation [B, 3].
at::Tensor theta_global_orient(const at::Tensor& theta);
/// theta [B, 85] → body pose [B, 69].
at::Tensor theta_body_pose(const at::Tensor& theta);
/// theta [B, 85] → betas [B, 10].
at::Tensor theta_betas(const at::Tensor& theta);
/// Concatenates cam [B, 3], pose [B, 72] and betas [B, 10] into Θ [B, 85].
at::Tensor make_theta(const at::Tensor& cam, const at::Tensor& pose, const at::Tensor& betas);

}  // namespace smplcap::camera
