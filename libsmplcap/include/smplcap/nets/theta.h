// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Θ's mean values and SPIN's 6D rotations. Θ's layout (kThetaDim, theta_cam, make_theta, ...)
/// lives in camera/theta.h, beside the projection; the names below forward to it and are
/// deprecated in `nets` (use smplcap::camera::...).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

#include "smplcap/camera/theta.h"

namespace smplcap::nets {

// Deprecated forwards of camera/theta.h (kept so code written against nets:: still builds).
using camera::kBetasDim;
using camera::kBetasOffset;
using camera::kBodyPoseDim;
using camera::kBodyPoseOffset;
using camera::kCamDim;
using camera::kCamOffset;
using camera::kPoseDim;
using camera::kPoseOffset;
using camera::kThetaDim;
using camera::make_theta;
using camera::theta_betas;
using camera::theta_body_pose;
using camera::theta_cam;
using camera::theta_global_orient;
using camera::theta_pose;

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
