// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Rotation helpers as pure tensor functions; dtype and device follow the inputs, autograd flows.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace smplcap::geometry {

/// Rodrigues' formula R = I + sin‖ω‖·K + (1 − cos‖ω‖)·K², K = skew(ω/‖ω‖) (SPEC.md §1).
/// Stable at ω = 0 (Taylor series below a small angle) and differentiable there (gradient of R at
/// 0 is the skew generator). `rot_vecs` [..., 3] → [..., 3, 3].
at::Tensor batch_rodrigues(const at::Tensor& rot_vecs);

/// Rotation matrix → axis-angle, the inverse of batch_rodrigues for angles in [0, π].
/// `rot_mats` [..., 3, 3] → [..., 3]. Stable near 0 and near π.
at::Tensor rotation_matrix_to_axis_angle(const at::Tensor& rot_mats);

/// SPIN's 6D rotation representation (the first two columns of R) → rotation matrices: x [..., 6]
/// (read as [..., 3, 2]) → [..., 3, 3] by Gram–Schmidt (columns b1 = a1/‖a1‖, b2 = the part of a2
/// orthogonal to b1, normalised, b3 = b1 × b2; norms clamped at 1e-12 as torch's F.normalize).
at::Tensor rot6d_to_rotmat(const at::Tensor& x);

/// Rotations by `degrees` [...] about one coordinate axis ('X', 'Y' or 'Z', either case) →
/// [..., 3, 3] float64 (right-handed: Rz(90°) takes x onto y). ConfigError for another axis.
at::Tensor axis_rotation(const at::Tensor& degrees, char axis);

/// Rotation matrices of Euler angles in degrees [..., 3], intrinsic, in the BVH channel sense:
/// `axes` "ZXY" gives R = Rz(a0)·Rx(a1)·Ry(a2) [..., 3, 3]. float64. ConfigError for axes that are
/// not three of X, Y, Z.
at::Tensor euler_to_matrix(const at::Tensor& degrees, const std::string& axes);
/// The inverse of euler_to_matrix for three distinct axes: rotation matrices [..., 3, 3] → degrees
/// [..., 3] with the middle angle in [−90, 90] (at ±90, gimbal lock, the last angle is set to 0).
at::Tensor matrix_to_euler(const at::Tensor& rotations, const std::string& axes);
/// Euler angles in degrees [T, 3] (any axes) made continuous: each frame takes, of its two
/// equivalent triples (a, b, c) and (a + 180, 180 − b, c + 180), each shifted by multiples of 360 to
/// the previous frame, the one closest to the previous frame. Same rotations, no 360° jumps.
at::Tensor unwrap_euler(const at::Tensor& degrees);


/// The rotation nearest to `M` [..., 3, 3] in the Frobenius norm (the SO(3) projection):
/// U·diag(1, 1, det(UVᵀ))·Vᵀ from M's SVD.
at::Tensor nearest_rotation(const at::Tensor& M);
/// Weighted chordal L2 mean of rotations: `rotations` [K, ..., 3, 3], `weights` [K] (non-negative,
/// not all zero; normalised) → [..., 3, 3] float64, nearest_rotation(Σ w_k R_k).
at::Tensor rotation_average(const at::Tensor& rotations, const at::Tensor& weights);

/// The rotation R minimising Σ_t ‖R·B_t − A_t‖²_F for root orientations `a`, `b` [T, 3, 3]
/// (camera B's frame → camera A's frame).
at::Tensor relative_rotation(const at::Tensor& a, const at::Tensor& b);

/// The skew-symmetric cross-product matrix of `v` [..., 3] → [..., 3, 3].
at::Tensor skew(const at::Tensor& v);

/// The smallest rotation taking direction `from` onto direction `to` (both [..., 3], any non-zero
/// length): axis from × to, angle atan2(‖from × to‖, from · to); for opposite directions a half
/// turn about an axis perpendicular to `from`. → [..., 3, 3].
at::Tensor rotation_between(const at::Tensor& from, const at::Tensor& to);

}  // namespace smplcap::geometry
