// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Θ, the generator's 85 outputs (SPEC.md §2 **decision**: HMR's order), and its mean values.
///
///   Θ = [ s, tx, ty | global_orient (3, axis-angle) | body_pose (69 = 23 × 3) | betas (10) ]
///         0  1   2    3..5                            6..74                      75..84
///
/// The views below are slices (no copy) of a [B, 85] tensor; autograd flows through them.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

namespace smplcap::nets {

constexpr int64_t kThetaDim = 85;
constexpr int64_t kCamOffset = 0, kCamDim = 3;
constexpr int64_t kPoseOffset = 3, kPoseDim = 72;  ///< global_orient + body_pose
constexpr int64_t kBodyPoseOffset = 6, kBodyPoseDim = 69;
constexpr int64_t kBetasOffset = 75, kBetasDim = 10;

/// theta [B, 85] → camera [B, 3] = [s, tx, ty].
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

/// SPIN's 6D rotation representation (first two columns of R) → rotation matrices:
/// x [..., 6] (read as [..., 3, 2]) → [..., 3, 3] via Gram–Schmidt.
at::Tensor rot6d_to_rotmat(const at::Tensor& x);

/// The regressor's starting point Θ̄ [85] (SPEC.md §3).
///  * `path` empty: the documented default: s = 0.9, t = 0, global_orient = (π, 0, 0) (the body
///    turned by π about x because image y points down), body pose 0, betas 0.
///  * `.npz` (SPIN's `smpl_mean_params.npz`): `pose` (144 = 24 × 6D, or 72 axis-angle), `shape`
///    (10), `cam` (3, optional; default [0.9, 0, 0]).
///  * `.h5` (HMR's `neutral_smpl_mean_params.h5`): `pose` (72), `shape` (10); as HMR does, the
///    global rotation is replaced by (π, 0, 0) and the camera is [0.9, 0, 0].
/// FormatError naming the file and key on a missing key or wrong size.
at::Tensor load_mean_theta(const std::string& path = "");

}  // namespace smplcap::nets
