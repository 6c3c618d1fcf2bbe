// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The iterative error-feedback regressor (SPEC.md §3, paper Section 2.1.2 and Figure 3) — the
/// decoder f_d of the video refinement (Section 2.2):
///
///   Θ_0 = Θ̄ (mean parameters);  for t = 1..3:  ΔΘ = fc3(drop(relu(fc2(drop(relu(fc1([z ‖ Θ_{t−1}]))))))),
///   Θ_t = Θ_{t−1} + ΔΘ.
///
/// Children: `fc1` (F+85 → 1024), `fc2` (1024 → 1024), `fc3` (1024 → 85, small initial weights:
/// Xavier-uniform with gain 0.01, as SPIN); buffer `mean_theta` [85].
///
/// Example:
/// \code
///   smplcap::nets::Regressor reg(smplcap::nets::RegressorOptions().feature_dim(2048));
///   auto out = reg->forward(z);   // out.theta [B, 85], out.thetas: 3 × [B, 85]
/// \endcode
#pragma once

#include <torch/nn/cloneable.h>
#include <torch/nn/modules/dropout.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

namespace smplcap::nets {

struct RegressorOptions {
  /// Encoder feature size F (2048 for ResNet-50, 512 for 18/34).
  TORCH_ARG(int64_t, feature_dim) = 2048;
  TORCH_ARG(int64_t, hidden) = 1024;
  TORCH_ARG(int64_t, iterations) = 3;
  TORCH_ARG(double, dropout) = 0.5;
  /// Gain of the Xavier-uniform initialisation of fc3 (small, so Θ starts near Θ̄).
  TORCH_ARG(double, init_gain) = 0.01;
};

/// Result of a decoding: the final Θ and every iteration's Θ (thetas.back() is theta).
struct RegressorOutput {
  at::Tensor theta;                 ///< [B, 85]
  std::vector<at::Tensor> thetas;   ///< iterations × [B, 85]
};

class RegressorImpl : public torch::nn::Cloneable<RegressorImpl> {
 public:
  explicit RegressorImpl(const RegressorOptions& options = {});
  void reset() override;
  /// z [B, F] → Θ after `iterations` steps from the mean (or from `init` [B, 85] when given).
  RegressorOutput forward(const at::Tensor& z, const at::Tensor& init = {});
  /// Replaces Θ̄ (the `mean_theta` buffer) with `mean` [85].
  void set_mean(const at::Tensor& mean);

  RegressorOptions options;
  torch::nn::Linear fc1{nullptr}, fc2{nullptr}, fc3{nullptr};
  torch::nn::Dropout drop1{nullptr}, drop2{nullptr};
  at::Tensor mean_theta;
};
TORCH_MODULE(Regressor);

}  // namespace smplcap::nets
