// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/geometry/kinematics.h"

#include <torch/types.h>

#include "smplcap/core/error.h"

namespace smplcap::geometry {

at::Tensor rigid_transform(const at::Tensor& R, const at::Tensor& t) {
  SMPLCAP_CHECK(R.dim() >= 2 && R.size(-1) == 3 && R.size(-2) == 3 && t.dim() == R.dim() - 1 && t.size(-1) == 3,
                ConfigError, "rigid_transform: expected R [..., 3, 3] and t [..., 3], got ", R.sizes(), " and ",
                t.sizes());
  const at::Tensor top = at::cat({R, t.unsqueeze(-1)}, -1);  // [..., 3, 4]
  std::vector<int64_t> shape = top.sizes().vec();
  shape[shape.size() - 2] = 1;
  at::Tensor bottom = at::zeros(shape, top.options());
  bottom.select(-1, 3).fill_(1);
  return at::cat({top, bottom}, -2);
}

at::Tensor chain_transforms(const at::Tensor& local, const std::vector<int64_t>& parents) {
  SMPLCAP_CHECK(local.dim() >= 3 && local.size(-1) == 4 && local.size(-2) == 4, ConfigError,
                "chain_transforms: local transforms must be [..., J, 4, 4], got ", local.sizes());
  const int64_t J = local.size(-3);
  SMPLCAP_CHECK(static_cast<int64_t>(parents.size()) == J, ConfigError, "chain_transforms: ", J,
                " joints but ", parents.size(), " parents");
  std::vector<at::Tensor> global(static_cast<size_t>(J));
  for (int64_t j = 0; j < J; ++j) {
    const int64_t p = parents[static_cast<size_t>(j)];
    SMPLCAP_CHECK(p < j, ConfigError, "chain_transforms: joint ", j, " has parent ", p,
                  " (parents must come before their children; -1 for a root)");
    const at::Tensor l = local.select(-3, j);
    global[static_cast<size_t>(j)] = p < 0 ? l : at::matmul(global[static_cast<size_t>(p)], l);
  }
  return at::stack(global, -3);
}

}  // namespace smplcap::geometry
