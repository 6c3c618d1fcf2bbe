// SPDX-License-Identifier: BSD-3-Clause
// The synthetic model, built once per test binary (it is deterministic).
#pragma once

#include <torch/torch.h>

#include "smplcap/body/model_data.h"
#include "smplcap/body/synthetic.h"

namespace smplcap::testing {

inline const body::ModelData& synthetic_model() {
  static const body::ModelData m = [] {
    body::SyntheticModelOptions o;
    o.num_betas(10);
    return body::make_synthetic_model(o);
  }();
  return m;
}

/// Random axis-angle pose [B, 24, 3] with angles up to `scale` radians per component.
inline at::Tensor random_pose(int64_t B, double scale, uint64_t seed, c10::ScalarType dt = torch::kDouble) {
  auto gen = at::detail::createCPUGenerator(seed);
  return (torch::rand({B, 24, 3}, gen, torch::TensorOptions().dtype(torch::kDouble)) * 2 - 1).mul(scale).to(dt);
}

inline at::Tensor random_betas(int64_t B, int64_t S, uint64_t seed, c10::ScalarType dt = torch::kDouble) {
  auto gen = at::detail::createCPUGenerator(seed);
  return torch::randn({B, S}, gen, torch::TensorOptions().dtype(torch::kDouble)).to(dt);
}

}  // namespace smplcap::testing
