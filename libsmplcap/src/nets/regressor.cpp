// SPDX-License-Identifier: BSD-3-Clause
// The iterative error-feedback regressor (SPEC.md §3). The discriminators are discriminator.cpp,
// Θ's mean parameters theta.cpp.
#include "smplcap/nets/regressor.h"

#include <torch/torch.h>

#include "smplcap/core/error.h"
#include "smplcap/nets/theta.h"

namespace smplcap::nets {

namespace nn = torch::nn;

namespace {
void check_theta(const at::Tensor& t) {
  SMPLCAP_CHECK(t.dim() == 2 && t.size(1) == camera::kThetaDim, ConfigError, "theta must be [B, 85], got ",
                t.sizes());
}
}  // namespace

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

}  // namespace smplcap::nets
