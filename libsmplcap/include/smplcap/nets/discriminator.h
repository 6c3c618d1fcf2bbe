// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The K + 2 discriminators (SPEC.md §4, paper Section 2.1.2 (3)), HMR's layout:
///
///  * per joint: the K = 23 body-joint rotation matrices (9 values each) go through one shared
///    trunk `joint_fc1` (9 → 32) + ReLU, `joint_fc2` (32 → 32) + ReLU, then one output unit per
///    joint (`joint_heads.weight` [K, 32], `joint_heads.bias` [K]) — K outputs;
///  * all joints: the K × 32 trunk features concatenated (32K = 736) → `pose_fc1` (736 → 1024) +
///    ReLU → `pose_fc2` (1024 → 1024) + ReLU → `pose_out` (1024 → 1) — 1 output;
///  * shape: betas → `shape_fc1` (10 → 10) + ReLU → `shape_fc2` (10 → 5) + ReLU → `shape_out`
///    (5 → 1) — 1 output.
///
/// Outputs [B, K + 2] in the order [K per-joint | all-joints | shape], each through a sigmoid
/// (the paper's [0, 1]; **decision**, option `sigmoid(false)` gives HMR's linear outputs).
/// Parameter count for K = 23, |β| = 10: 2,135 + 1,805,313 + 171 = 1,807,619.
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <cstdint>

namespace smplcap::nets {

/// K independent output units on K feature vectors: x [B, K, C] → [B, K],
/// y_k = w_k · x_k + b_k (`weight` [K, C], `bias` [K]); HMR's 23 per-joint heads.
class GroupedLinearImpl : public torch::nn::Cloneable<GroupedLinearImpl> {
 public:
  GroupedLinearImpl(int64_t groups, int64_t in_features);
  void reset() override;
  at::Tensor forward(const at::Tensor& x);
  int64_t groups, in_features;
  at::Tensor weight, bias;
};
TORCH_MODULE(GroupedLinear);

struct DiscriminatorOptions {
  TORCH_ARG(int64_t, num_joints) = 23;   ///< K
  TORCH_ARG(int64_t, num_betas) = 10;
  TORCH_ARG(int64_t, joint_hidden) = 32;
  TORCH_ARG(int64_t, pose_hidden) = 1024;
  TORCH_ARG(bool, sigmoid) = true;
};

class DiscriminatorImpl : public torch::nn::Cloneable<DiscriminatorImpl> {
 public:
  explicit DiscriminatorImpl(const DiscriminatorOptions& options = {});
  void reset() override;
  /// body_pose: [B, K, 3, 3] rotation matrices, or [B, 3K] / [B, K, 3] axis-angle (converted
  /// with Rodrigues); betas [B, num_betas] → scores [B, K + 2].
  at::Tensor forward(const at::Tensor& body_pose, const at::Tensor& betas);
  /// Θ [B, 85] (nets/theta.h order) → scores [B, K + 2].
  at::Tensor forward_theta(const at::Tensor& theta);
  int64_t num_outputs() const { return options.num_joints() + 2; }

  DiscriminatorOptions options;
  torch::nn::Linear joint_fc1{nullptr}, joint_fc2{nullptr};
  GroupedLinear joint_heads{nullptr};
  torch::nn::Linear pose_fc1{nullptr}, pose_fc2{nullptr}, pose_out{nullptr};
  torch::nn::Linear shape_fc1{nullptr}, shape_fc2{nullptr}, shape_out{nullptr};
};
TORCH_MODULE(Discriminator);

}  // namespace smplcap::nets
