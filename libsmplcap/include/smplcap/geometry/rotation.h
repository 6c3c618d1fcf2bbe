// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Rotation helpers as pure tensor functions; dtype and device follow the inputs, autograd flows.
#pragma once

#include <ATen/core/Tensor.h>

namespace smplcap::geometry {

/// Rodrigues' formula R = I + sin‖ω‖·K + (1 − cos‖ω‖)·K², K = skew(ω/‖ω‖) (SPEC.md §1).
/// Stable at ω = 0 (Taylor series below a small angle) and differentiable there (gradient of R at
/// 0 is the skew generator). `rot_vecs` [..., 3] → [..., 3, 3].
at::Tensor batch_rodrigues(const at::Tensor& rot_vecs);

/// Rotation matrix → axis-angle, the inverse of batch_rodrigues for angles in [0, π].
/// `rot_mats` [..., 3, 3] → [..., 3]. Stable near 0 and near π.
at::Tensor rotation_matrix_to_axis_angle(const at::Tensor& rot_mats);

/// The skew-symmetric cross-product matrix of `v` [..., 3] → [..., 3, 3].
at::Tensor skew(const at::Tensor& v);

/// The smallest rotation taking direction `from` onto direction `to` (both [..., 3], any non-zero
/// length): axis from × to, angle atan2(‖from × to‖, from · to); for opposite directions a half
/// turn about an axis perpendicular to `from`. → [..., 3, 3].
at::Tensor rotation_between(const at::Tensor& from, const at::Tensor& to);

}  // namespace smplcap::geometry
