// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Θ's mean values, the regressor's starting point. Θ's layout (kThetaDim, theta_cam, make_theta,
/// ...) is camera/theta.h, beside the projection; SPIN's 6D rotations are geometry/rotation.h.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

#include "smplcap/camera/theta.h"

namespace smplcap::nets {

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
