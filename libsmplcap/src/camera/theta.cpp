// SPDX-License-Identifier: BSD-3-Clause
// Θ's layout (SPEC.md §2): views into a [B, 85] tensor.
#include "smplcap/camera/theta.h"

#include <ATen/ATen.h>

#include "smplcap/core/error.h"

namespace smplcap::camera {

namespace {
void check_theta(const at::Tensor& t) {
  SMPLCAP_CHECK(t.dim() == 2 && t.size(1) == kThetaDim, ConfigError, "theta must be [B, 85], got ",
                t.sizes());
}
}  // namespace

at::Tensor theta_cam(const at::Tensor& t) { check_theta(t); return t.narrow(1, kCamOffset, kCamDim); }
at::Tensor theta_pose(const at::Tensor& t) { check_theta(t); return t.narrow(1, kPoseOffset, kPoseDim); }
at::Tensor theta_global_orient(const at::Tensor& t) { check_theta(t); return t.narrow(1, kPoseOffset, 3); }
at::Tensor theta_body_pose(const at::Tensor& t) {
  check_theta(t);
  return t.narrow(1, kBodyPoseOffset, kBodyPoseDim);
}
at::Tensor theta_betas(const at::Tensor& t) { check_theta(t); return t.narrow(1, kBetasOffset, kBetasDim); }

at::Tensor make_theta(const at::Tensor& cam, const at::Tensor& pose, const at::Tensor& betas) {
  SMPLCAP_CHECK(cam.dim() == 2 && cam.size(1) == 3 && pose.dim() == 2 && pose.size(1) == 72 &&
                    betas.dim() == 2 && betas.size(1) == 10,
                ConfigError, "make_theta wants cam [B,3], pose [B,72], betas [B,10]; got ", cam.sizes(),
                ", ", pose.sizes(), ", ", betas.sizes());
  return at::cat({cam, pose, betas}, 1);
}

}  // namespace smplcap::camera
