// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Training-pose sets from motion capture (docs/architecture.md, "Rooms for stage 4"): SMPL poses
/// fitted to the joint positions of real human motion, kept as a compact `.npz`
/// (data/poses/cmu_poses.npz, made by tools/fit_cmu_poses.py from CMU's database; its source and
/// terms in data/poses/SOURCES.md), and the fit that makes them.
///
/// **The fit** (fit_poses_to_joints): joint positions of a mocap skeleton, mapped joint by joint
/// to SMPL's kinematic joints, are matched through the SMPL forward (body::SMPL::forward_joints):
/// per frame the 72 axis-angle pose and a translation, one shape β for the whole clip (the
/// skeleton's proportions), by Adam on the mean squared joint distance plus a small L2 prior on
/// the body pose (the twists the joints do not see). The residual is the mean distance per joint,
/// in mm, per frame.
///
/// **The file** (read_pose_set / write_pose_set), an `.npz`:
/// | key | shape, dtype | meaning |
/// |---|---|---|
/// | `poses` | [N, 72] float16 | axis-angle, global orientation first (SMPL's order) |
/// | `betas` | [N, 10] float16 | the frame's clip's fitted shape (so data::read_mocap takes the file as is) |
/// | `clip` | [N] int32 | index into `clips` |
/// | `frame` | [N] int32 | the frame in the source clip |
/// | `clips` | [C] string | clip ids ("cmu_02_01") |
/// | `kind` | [N] int32 | index into `kinds` |
/// | `kinds` | [K] string | pose kinds ("walk", "arms_raised", ...; the tool's classification) |
/// | `joint_index` | [M] int32 | the SMPL joints fitted |
/// | `joints` | [N, M, 3] float16 | the fitted targets (m), minus the fitted translation, in SMPL's frame |
/// | `residual_mm` | [N] float32 | the fit's mean distance per joint |
///
/// SMPL's forward with `poses`, `betas` and no translation gives `joints` at `joint_index` back
/// to within `residual_mm` (and float16's rounding; tests/data/motions_test.cpp).
///
/// Example:
/// \code
///   auto set = smplcap::data::read_pose_set("data/poses/cmu_poses.npz");
///   set.poses;  // [N, 72] float32
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <string>
#include <vector>

#include "smplcap/body/smpl.h"

namespace smplcap::data {

/// A pose set in memory (float32 / int64; the file's float16 widened).
struct PoseSet {
  at::Tensor poses;        ///< [N, 72]
  at::Tensor betas;        ///< [N, 10]
  at::Tensor clip;         ///< [N] int64 into clips
  at::Tensor frame;        ///< [N] int64
  std::vector<std::string> clips;
  at::Tensor kind;         ///< [N] int64 into kinds
  std::vector<std::string> kinds;
  at::Tensor joint_index;  ///< [M] int64 SMPL joint indices
  at::Tensor joints;       ///< [N, M, 3] m
  at::Tensor residual_mm;  ///< [N]
  int64_t size() const { return poses.defined() ? poses.size(0) : 0; }
};

/// Reads a pose set (layout in the file comment). FormatError naming the file and the key when a
/// key is missing, has the wrong shape, an index is out of range or a value is not finite.
PoseSet read_pose_set(const std::string& path);
/// Writes `set` (checked as read_pose_set checks it) atomically, float16 where the table says so.
void write_pose_set(const PoseSet& set, const std::string& path);

struct PoseFitOptions {
  TORCH_ARG(int64_t, iterations) = 400;
  TORCH_ARG(double, lr) = 0.03;
  /// Weight of the L2 prior on the body pose (radians²) against the squared joint distance (m²).
  TORCH_ARG(double, pose_prior) = 1e-5;
  /// Weight of the L2 prior on β.
  TORCH_ARG(double, betas_prior) = 1e-3;
  /// Fit one β for the clip (else β = 0).
  TORCH_ARG(bool, fit_betas) = true;
  TORCH_ARG(bool, progress) = false;
};

struct PoseFit {
  at::Tensor poses;        ///< [N, 72] float32
  at::Tensor betas;        ///< [10] float32, the clip's
  at::Tensor transl;       ///< [N, 3] float32 (m)
  at::Tensor joints;       ///< [N, M, 3] the fitted SMPL joints at smpl_joints (m, with transl)
  at::Tensor residual_mm;  ///< [N] mean distance per joint
};

/// Fits SMPL to `targets` [N, M, 3] (metres, y up, the body facing any way), target m being SMPL
/// joint `smpl_joints[m]` (file comment). ConfigError on mismatched shapes, an index outside
/// 0..23 or non-finite targets.
PoseFit fit_poses_to_joints(const body::SMPL& model, const at::Tensor& targets, const std::vector<int64_t>& smpl_joints,
                            const PoseFitOptions& options = {});

}  // namespace smplcap::data
