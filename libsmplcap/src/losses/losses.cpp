// SPDX-License-Identifier: BSD-3-Clause
// Paper Eq. (1)–(10) (SPEC.md §5).
#include "smplcap/losses/losses.h"

#include <torch/types.h>

#include "smplcap/camera/theta.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::losses {

namespace {
void check_same_batch(const at::Tensor& a, const at::Tensor& b, const char* what) {
  SMPLCAP_CHECK(a.dim() >= 1 && b.dim() >= 1 && a.size(0) == b.size(0), ConfigError, what,
                ": batch sizes differ: ", a.sizes(), " vs ", b.sizes());
}
at::Tensor as_rotmats(const at::Tensor& pose) {
  if (pose.dim() == 4) return pose;
  SMPLCAP_CHECK(pose.dim() >= 2 && pose.numel() % (pose.size(0) * 3) == 0, ConfigError,
                "pose must be [B, 3J] axis-angle or [B, J, 3, 3], got ", pose.sizes());
  return geometry::batch_rodrigues(pose.reshape({pose.size(0), -1, 3}));
}
}  // namespace

at::Tensor reprojection(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& vis) {
  SMPLCAP_CHECK(pred.dim() == 3 && pred.size(2) == 2 && gt.sizes() == pred.sizes(), ConfigError,
                "reprojection: pred and gt must be [B, J, 2] alike, got ", pred.sizes(), " and ", gt.sizes());
  SMPLCAP_CHECK(vis.dim() == 2 && vis.size(0) == pred.size(0) && vis.size(1) == pred.size(1), ConfigError,
                "reprojection: vis must be [B, J], got ", vis.sizes());
  // Eq. (2): Σ_i v_i ‖x_i − x̂_i‖₁
  return ((pred - gt).abs().sum(2) * vis.to(pred.scalar_type())).sum(1);
}

at::Tensor joints3d(const at::Tensor& pred_in, const at::Tensor& gt, const at::Tensor& vis, bool align) {
  SMPLCAP_CHECK(gt.dim() == 3 && gt.size(2) == 3 && pred_in.dim() == 3 && pred_in.size(2) == 3 &&
                    pred_in.size(1) >= gt.size(1),
                ConfigError, "joints3d: pred [B, ≥J, 3] and gt [B, J, 3], got ", pred_in.sizes(), " and ", gt.sizes());
  check_same_batch(pred_in, gt, "joints3d");
  auto pred = pred_in.narrow(1, 0, gt.size(1));
  auto g = gt.to(pred.scalar_type());
  if (align) {
    SMPLCAP_CHECK(gt.size(1) > kLspLeftHip, ConfigError, "joints3d: pelvis alignment needs LSP hips (J ≥ 4)");
    auto pelvis = [](const at::Tensor& x) {
      return 0.5 * (x.select(1, kLspRightHip) + x.select(1, kLspLeftHip)).unsqueeze(1);
    };
    pred = pred - pelvis(pred);
    g = g - pelvis(g);
  }
  auto d = (pred - g).pow(2).sum(2);  // [B, J]
  if (vis.defined()) d = d * vis.to(d.scalar_type());
  return d.sum(1);  // Eq. (5)
}

at::Tensor smpl_params(const at::Tensor& pred_pose, const at::Tensor& pred_betas, const at::Tensor& gt_pose,
                       const at::Tensor& gt_betas) {
  check_same_batch(pred_pose, gt_pose, "smpl_params");
  auto rp = as_rotmats(pred_pose), rg = as_rotmats(gt_pose).to(rp.scalar_type());
  SMPLCAP_CHECK(rp.sizes() == rg.sizes(), ConfigError, "smpl_params: poses differ in shape: ", rp.sizes(), " vs ",
                rg.sizes());
  SMPLCAP_CHECK(pred_betas.sizes() == gt_betas.sizes(), ConfigError, "smpl_params: betas differ in shape: ",
                pred_betas.sizes(), " vs ", gt_betas.sizes());
  const auto B = rp.size(0);
  // Eq. (6): ‖[β; R(θ)] − [β*; R(θ*)]‖²
  return (rp - rg).pow(2).reshape({B, -1}).sum(1) +
         (pred_betas - gt_betas.to(pred_betas.scalar_type())).pow(2).reshape({B, -1}).sum(1);
}

at::Tensor height(const at::Tensor& pred, const at::Tensor& gt) {
  SMPLCAP_CHECK(pred.dim() == 1 && gt.sizes() == pred.sizes(), ConfigError, "height: pred and gt must be [B], got ",
                pred.sizes(), " and ", gt.sizes());
  return (100.0 * (pred - gt.to(pred.scalar_type()))).pow(2);  // Eq. (7), (Δh in cm)²
}

at::Tensor generator_adversarial(const at::Tensor& d_fake) {
  SMPLCAP_CHECK(d_fake.dim() == 2, ConfigError, "generator_adversarial: scores must be [B, K+2], got ", d_fake.sizes());
  return (d_fake - 1).pow(2).sum(1);  // Eq. (9)
}

at::Tensor discriminator_adversarial(const at::Tensor& d_real, const at::Tensor& d_fake) {
  SMPLCAP_CHECK(d_real.dim() == 2 && d_fake.dim() == 2 && d_real.size(1) == d_fake.size(1), ConfigError,
                "discriminator_adversarial: scores must be [B', K+2] and [B, K+2], got ", d_real.sizes(), " and ",
                d_fake.sizes());
  // Eq. (10), summed over the K + 2 discriminators.
  return (d_real - 1).pow(2).sum(1).mean() + d_fake.pow(2).sum(1).mean();
}

at::Tensor masked_mean(const at::Tensor& values, const at::Tensor& mask) {
  SMPLCAP_CHECK(values.dim() == 1, ConfigError, "masked_mean: values must be [B], got ", values.sizes());
  if (!mask.defined()) return values.mean();
  SMPLCAP_CHECK(mask.numel() == values.size(0), ConfigError, "masked_mean: mask must be [B] with B = ",
                values.size(0), ", got ", mask.sizes());
  auto m = mask.reshape({-1}).to(values.device(), values.scalar_type());
  // torch::where keeps NaN/inf of switched-off samples out of both the value and the gradient.
  auto v = torch::where(m > 0, values, torch::zeros_like(values));
  return (v * m).sum() / m.sum().clamp_min(1.0);
}

HmrLoss::HmrLoss(body::SMPL smpl, HmrLossOptions options) : smpl_(std::move(smpl)), options_(options) {}

LossTerms HmrLoss::operator()(const at::Tensor& theta, const LossTargets& t, const at::Tensor& d_fake) const {
  const auto B = theta.size(0);
  auto zero = torch::zeros({}, theta.options());
  LossTerms out;
  out.reproject = out.joints3d = out.smpl = out.height = out.adversarial = zero;

  body::SMPLInput in;
  in.pose = camera::theta_pose(theta).to(smpl_.dtype());
  in.betas = camera::theta_betas(theta).to(smpl_.dtype());
  const bool need_body = t.keypoints2d.defined() || t.joints3d.defined();
  body::SMPLOutput body;
  if (need_body) body = smpl_.forward_joints(in);

  if (t.keypoints2d.defined()) {
    SMPLCAP_CHECK(t.keypoints2d.dim() == 3 && t.keypoints2d.size(0) == B, ConfigError,
                  "targets.keypoints2d must be [B, J, 2|3], got ", t.keypoints2d.sizes());
    const auto J = t.keypoints2d.size(1);
    auto gt = t.keypoints2d.narrow(2, 0, 2);
    at::Tensor vis = t.keypoints2d.size(2) >= 3 ? t.keypoints2d.select(2, 2)
                                                 : (t.visibility.defined() ? t.visibility : torch::ones({B, J}));
    // Units, as the refiner checks them: the targets are normalised crop coordinates (the crop spans
    // [-1, 1]); a visible one beyond kMaxCropCoordinate crop half-widths is almost surely in pixels.
    {
      constexpr double kMaxCropCoordinate = 8;
      const at::Tensor far = (gt.abs() > kMaxCropCoordinate).any(-1) & (vis.to(gt.device()) > 0);  // [B, J]
      if (far.any().item<bool>()) {
        const at::Tensor at = far.nonzero()[0];
        const int64_t b = at[0].item<int64_t>(), j = at[1].item<int64_t>();
        throw ConfigError(smplcap::str("HmrLoss: targets.keypoints2d of sample ", b, ", keypoint ", j, " is at (",
                                       gt[b][j][0].item<double>(), ", ", gt[b][j][1].item<double>(),
                                       "): the targets are normalised crop coordinates (the crop spans [-1, 1]), "
                                       "not image pixels. Map pixel keypoints into the crop first "
                                       "(camera::image_to_crop_points(pixels, crop_to_image); Python "
                                       "smplcap.camera.image_to_crop_points)"));
      }
    }
    auto kp = body.keypoints.to(theta.scalar_type());
    SMPLCAP_CHECK(kp.size(1) >= J, ConfigError, "targets.keypoints2d has ", J, " points, the model gives ", kp.size(1));
    auto proj = camera::weak_perspective_project(kp.narrow(1, 0, J), camera::theta_cam(theta), options_.projection());
    auto per = reprojection(proj, gt.to(proj.scalar_type()), vis.to(proj.device()));
    out.reproject = masked_mean(per, (vis.reshape({B, -1}) > 0).any(1));
  }
  if (t.joints3d.defined() && t.has_3d.defined()) {
    auto per = joints3d(body.keypoints.to(theta.scalar_type()), t.joints3d, t.joints3d_visibility, options_.align_pelvis());
    out.joints3d = masked_mean(per, t.has_3d);
  }
  if (t.pose.defined() && t.betas.defined() && t.has_smpl.defined()) {
    auto per = smpl_params(camera::theta_pose(theta), camera::theta_betas(theta), t.pose, t.betas);
    out.smpl = masked_mean(per, t.has_smpl);
  }
  if (t.height.defined() && t.has_height.defined()) {
    auto h = smpl_.height(in.betas).to(theta.scalar_type());
    out.height = masked_mean(height(h, t.height.reshape({-1})), t.has_height);
  }
  if (d_fake.defined()) out.adversarial = generator_adversarial(d_fake).mean();
  const auto& w = options_.weights();
  // Eq. (1), with Eq. (4)'s L_3d = L_3d_joints + 1_smpl·L_3d_smpl
  out.total = w.reproject * out.reproject + w.three_d * (out.joints3d + out.smpl) + w.adversarial * out.adversarial +
              w.height * out.height;
  return out;
}

}  // namespace smplcap::losses
