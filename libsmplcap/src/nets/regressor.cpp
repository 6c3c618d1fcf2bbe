// SPDX-License-Identifier: BSD-3-Clause
// The iterative error-feedback regressor (SPEC.md §3), the discriminators (SPEC.md §4) and Θ's
// mean parameters (Θ's layout: camera/theta.h).
#include "smplcap/nets/regressor.h"

#include <torch/torch.h>

#include <cmath>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/npy.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/theta.h"

namespace smplcap::nets {

namespace nn = torch::nn;

namespace {
void check_theta(const at::Tensor& t) {
  SMPLCAP_CHECK(t.dim() == 2 && t.size(1) == camera::kThetaDim, ConfigError, "theta must be [B, 85], got ",
                t.sizes());
}
}  // namespace

at::Tensor load_mean_theta(const std::string& path) {
  auto theta = torch::zeros({camera::kThetaDim}, torch::kFloat);
  theta[0] = 0.9;
  theta[camera::kPoseOffset] = M_PI;
  if (path.empty()) return theta;
  const auto ext = file_extension(path);
  auto flat = [&](const at::Tensor& t, const char* key) {
    return t.to(torch::kFloat).reshape({-1});
  };
  if (ext == ".npz") {
    auto arrays = io::read_npz(path);
    auto get = [&](const std::string& key) -> at::Tensor {
      auto it = arrays.find(key);
      SMPLCAP_CHECK(it != arrays.end() && !it->second.is_string(), FormatError, path,
                    ": mean parameters need a numeric array '", key, "'");
      return flat(it->second.tensor, key.c_str());
    };
    auto pose = get("pose");
    if (pose.numel() == 144) {
      pose = geometry::rotation_matrix_to_axis_angle(geometry::rot6d_to_rotmat(pose.view({24, 6}))).reshape({72});
    }
    SMPLCAP_CHECK(pose.numel() == 72, FormatError, path, ": 'pose' must have 144 (24 × 6D) or 72 values, has ",
                  pose.numel());
    auto shape = get("shape");
    SMPLCAP_CHECK(shape.numel() == camera::kBetasDim, FormatError, path, ": 'shape' must have 10 values, has ",
                  shape.numel());
    theta.narrow(0, camera::kPoseOffset, camera::kPoseDim).copy_(pose);
    theta.narrow(0, camera::kBetasOffset, camera::kBetasDim).copy_(shape);
    if (arrays.count("cam")) {
      auto cam = get("cam");
      SMPLCAP_CHECK(cam.numel() == 3, FormatError, path, ": 'cam' must have 3 values, has ", cam.numel());
      theta.narrow(0, camera::kCamOffset, camera::kCamDim).copy_(cam);
    }
    return theta;
  }
  if (ext == ".h5" || ext == ".hdf5") {
    io::H5File file(path);
    auto pose = flat(file.read("pose"), "pose");
    auto shape = flat(file.read("shape"), "shape");
    SMPLCAP_CHECK(pose.numel() == 72, FormatError, path, ": 'pose' must have 72 values, has ", pose.numel());
    SMPLCAP_CHECK(shape.numel() == camera::kBetasDim, FormatError, path, ": 'shape' must have 10 values, has ",
                  shape.numel());
    theta.narrow(0, camera::kPoseOffset + 3, camera::kBodyPoseDim).copy_(pose.narrow(0, 3, camera::kBodyPoseDim));
    theta.narrow(0, camera::kBetasOffset, camera::kBetasDim).copy_(shape);
    return theta;
  }
  throw ConfigError(str(path, ": mean parameters must be .npz (SPIN) or .h5 (HMR)"));
}

// --- regressor ----------------------------------------------------------------------------------

RegressorImpl::RegressorImpl(const RegressorOptions& options_) : options(options_) { reset(); }

void RegressorImpl::reset() {
  SMPLCAP_CHECK(options.iterations() >= 1, ConfigError, "regressor iterations must be >= 1");
  const auto h = options.hidden();
  fc1 = register_module("fc1", nn::Linear(options.feature_dim() + camera::kThetaDim, h));
  drop1 = register_module("drop1", nn::Dropout(options.dropout()));
  fc2 = register_module("fc2", nn::Linear(h, h));
  drop2 = register_module("drop2", nn::Dropout(options.dropout()));
  fc3 = register_module("fc3", nn::Linear(h, camera::kThetaDim));
  {
    torch::NoGradGuard g;
    nn::init::xavier_uniform_(fc3->weight, options.init_gain());
    nn::init::zeros_(fc3->bias);
  }
  mean_theta = register_buffer("mean_theta", load_mean_theta());
}

void RegressorImpl::set_mean(const at::Tensor& mean) {
  SMPLCAP_CHECK(mean.numel() == camera::kThetaDim, ConfigError, "mean Θ must have 85 values, got ", mean.sizes());
  torch::NoGradGuard g;
  mean_theta.copy_(mean.reshape({camera::kThetaDim}));
}

RegressorOutput RegressorImpl::forward(const at::Tensor& z, const at::Tensor& init) {
  SMPLCAP_CHECK(z.dim() == 2 && z.size(1) == options.feature_dim(), ConfigError,
                "regressor input must be [B, ", options.feature_dim(), "], got ", z.sizes());
  at::Tensor theta = init.defined() ? init : mean_theta.unsqueeze(0).expand({z.size(0), camera::kThetaDim});
  if (init.defined()) check_theta(init);
  RegressorOutput out;
  for (int64_t i = 0; i < options.iterations(); ++i) {
    auto x = torch::cat({z, theta}, 1);
    x = drop1(torch::relu(fc1(x)));
    x = drop2(torch::relu(fc2(x)));
    theta = theta + fc3(x);  // Θ_t = Θ_{t−1} + ΔΘ (error feedback)
    out.thetas.push_back(theta);
  }
  out.theta = theta;
  return out;
}

// --- discriminators -----------------------------------------------------------------------------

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
