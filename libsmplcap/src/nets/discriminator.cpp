// SPDX-License-Identifier: BSD-3-Clause
// The discriminators (SPEC.md §4; nets/discriminator.h).
#include "smplcap/nets/discriminator.h"

#include <torch/torch.h>

#include <cmath>

#include "smplcap/camera/theta.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::nets {

namespace nn = torch::nn;

GroupedLinearImpl::GroupedLinearImpl(int64_t groups_, int64_t in_features_)
    : groups(groups_), in_features(in_features_) {
  reset();
}

void GroupedLinearImpl::reset() {
  // Same initialisation as K separate nn::Linear(C, 1): U(−1/√C, 1/√C).
  const double bound = 1.0 / std::sqrt(double(in_features));
  weight = register_parameter("weight", torch::empty({groups, in_features}).uniform_(-bound, bound));
  bias = register_parameter("bias", torch::empty({groups}).uniform_(-bound, bound));
}

at::Tensor GroupedLinearImpl::forward(const at::Tensor& x) {
  return (x * weight.unsqueeze(0)).sum(-1) + bias;
}

DiscriminatorImpl::DiscriminatorImpl(const DiscriminatorOptions& options_) : options(options_) { reset(); }

void DiscriminatorImpl::reset() {
  const auto K = options.num_joints(), C = options.joint_hidden(), H = options.pose_hidden();
  joint_fc1 = register_module("joint_fc1", nn::Linear(9, C));
  joint_fc2 = register_module("joint_fc2", nn::Linear(C, C));
  joint_heads = register_module("joint_heads", GroupedLinear(K, C));
  pose_fc1 = register_module("pose_fc1", nn::Linear(C * K, H));
  pose_fc2 = register_module("pose_fc2", nn::Linear(H, H));
  pose_out = register_module("pose_out", nn::Linear(H, 1));
  shape_fc1 = register_module("shape_fc1", nn::Linear(options.num_betas(), 10));
  shape_fc2 = register_module("shape_fc2", nn::Linear(10, 5));
  shape_out = register_module("shape_out", nn::Linear(5, 1));
}

at::Tensor DiscriminatorImpl::forward(const at::Tensor& body_pose, const at::Tensor& betas) {
  const auto K = options.num_joints();
  at::Tensor rot;
  if (body_pose.dim() == 4) {
    rot = body_pose;
  } else {
    SMPLCAP_CHECK(body_pose.numel() == body_pose.size(0) * K * 3, ConfigError,
                  "discriminator pose must be [B, ", K, ", 3, 3] or [B, ", 3 * K, "], got ", body_pose.sizes());
    rot = geometry::batch_rodrigues(body_pose.reshape({body_pose.size(0), K, 3}));
  }
  SMPLCAP_CHECK(rot.dim() == 4 && rot.size(1) == K && rot.size(2) == 3 && rot.size(3) == 3, ConfigError,
                "discriminator pose must be [B, ", K, ", 3, 3], got ", rot.sizes());
  SMPLCAP_CHECK(betas.dim() == 2 && betas.size(1) == options.num_betas() && betas.size(0) == rot.size(0),
                ConfigError, "discriminator betas must be [B, ", options.num_betas(), "], got ", betas.sizes());
  const auto B = rot.size(0);
  auto feat = torch::relu(joint_fc2(torch::relu(joint_fc1(rot.reshape({B, K, 9})))));  // [B, K, 32]
  auto joint_scores = joint_heads(feat);                                                 // [B, K]
  auto all = torch::relu(pose_fc2(torch::relu(pose_fc1(feat.reshape({B, -1})))));
  auto pose_score = pose_out(all);                                                       // [B, 1]
  auto shape_score = shape_out(torch::relu(shape_fc2(torch::relu(shape_fc1(betas)))));  // [B, 1]
  auto scores = torch::cat({joint_scores, pose_score, shape_score}, 1);
  return options.sigmoid() ? torch::sigmoid(scores) : scores;
}

at::Tensor DiscriminatorImpl::forward_theta(const at::Tensor& theta) {
  return forward(camera::theta_body_pose(theta), camera::theta_betas(theta));
}

}  // namespace smplcap::nets
