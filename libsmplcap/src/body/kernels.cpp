// SPDX-License-Identifier: BSD-3-Clause
#include "body/kernels.h"

#include "smplcap/body/lbs.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::body::kernels {

at::Tensor pose_feature(const at::Tensor& rot_mats) {
  const int64_t B = rot_mats.size(0), J = rot_mats.size(1);
  auto ident = torch::eye(3, rot_mats.options());
  return (rot_mats.narrow(1, 1, J - 1) - ident).reshape({B, 9 * (J - 1)});
}

}  // namespace smplcap::body::kernels
