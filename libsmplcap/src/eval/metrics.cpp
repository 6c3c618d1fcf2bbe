// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/eval/metrics.h"

#include <ATen/ATen.h>
#include <ATen/core/grad_mode.h>

#include <limits>

#include "smplcap/core/error.h"
#include "smplcap/geometry/procrustes.h"

namespace smplcap::eval {
namespace {

/// Checks that pred and gt are [B, J, D] (or [J, D]) with D = dim, and returns them batched.
std::pair<at::Tensor, at::Tensor> batched(const char* fn, const at::Tensor& pred, const at::Tensor& gt, int64_t dim,
                                          bool* unbatched) {
  SMPLCAP_CHECK(pred.defined() && gt.defined(), ConfigError, fn, ": pred and gt must be given");
  SMPLCAP_CHECK(pred.sizes() == gt.sizes(), ConfigError, fn, ": pred ", pred.sizes(), " and gt ", gt.sizes(),
                " must have the same shape");
  SMPLCAP_CHECK((pred.dim() == 2 || pred.dim() == 3) && pred.size(-1) == dim, ConfigError, fn, ": expected [B, J, ",
                dim, "] or [J, ", dim, "], got ", pred.sizes());
  *unbatched = pred.dim() == 2;
  auto p = *unbatched ? pred.unsqueeze(0) : pred;
  auto g = *unbatched ? gt.unsqueeze(0) : gt;
  auto common = at::promote_types(p.scalar_type(), g.scalar_type());
  if (!at::isFloatingType(common)) common = at::kFloat;
  return {p.to(common), g.to(common)};
}

at::Tensor batched_mask(const char* fn, const at::Tensor& mask, const at::Tensor& ref, bool unbatched) {
  if (!mask.defined()) return at::ones({ref.size(0), ref.size(1)}, ref.options());
  auto m = unbatched && mask.dim() == 1 ? mask.unsqueeze(0) : mask;
  SMPLCAP_CHECK(m.dim() == 2 && m.size(0) == ref.size(0) && m.size(1) == ref.size(1), ConfigError, fn,
                ": mask must be [B, J] = [", ref.size(0), ", ", ref.size(1), "], got ", mask.sizes());
  return m.to(ref.options());
}

/// Weighted mean over joints (dim 1) of per-joint values [B, J].
at::Tensor masked_mean(const at::Tensor& values, const at::Tensor& w) {
  return (values * w).sum(1) / w.sum(1);  // 0/0 = NaN for a sample without valid joints
}

at::Tensor subtract_root(const at::Tensor& x, const std::vector<int64_t>& roots) {
  if (roots.empty()) return x;
  for (auto r : roots)
    SMPLCAP_CHECK(r >= 0 && r < x.size(1), ConfigError, "root joint ", r, " is out of range for ", x.size(1),
                  " joints");
  auto idx = at::tensor(roots, x.options().dtype(at::kLong));
  return x - x.index_select(1, idx).mean(1, true);
}

at::Tensor unbatch(const at::Tensor& r, bool unbatched) { return unbatched ? r.squeeze(0) : r; }

}  // namespace

at::Tensor mpjpe(const at::Tensor& pred, const at::Tensor& gt, const MetricOptions& options) {
  at::NoGradGuard no_grad;
  bool unb = false;
  auto [p, g] = batched("mpjpe", pred, gt, 3, &unb);
  auto w = batched_mask("mpjpe", options.mask(), p, unb);
  auto d = (subtract_root(p, options.root_joints()) - subtract_root(g, options.root_joints())).norm(2, -1);
  return unbatch(masked_mean(d, w), unb);
}

at::Tensor pa_mpjpe(const at::Tensor& pred, const at::Tensor& gt, const MetricOptions& options) {
  at::NoGradGuard no_grad;
  bool unb = false;
  auto [X, Y] = batched("pa_mpjpe", pred, gt, 3, &unb);
  auto w = batched_mask("pa_mpjpe", options.mask(), X, unb);
  // Weighted Umeyama (geometry::procrustes_align): minimise Σ_j w_j ‖s·R·x_j + t − y_j‖² with
  // det R = +1. Computed in float64 so near-degenerate poses do not lose the rotation to rounding.
  auto Xd = X.to(at::kDouble), Yd = Y.to(at::kDouble), wd = w.to(at::kDouble);
  // A sample with a non-finite joint (that counts) gets NaN, as mpjpe would give it, instead of
  // failing the whole batch in the SVD; joints outside the mask do not matter.
  const auto counts = (wd > 0).unsqueeze(-1);
  Xd = at::where(counts, Xd, at::zeros_like(Xd));
  Yd = at::where(counts, Yd, at::zeros_like(Yd));
  const auto finite = at::isfinite(Xd).all(-1).all(-1).logical_and(at::isfinite(Yd).all(-1).all(-1));  // [B]
  const auto fin3 = finite.view({-1, 1, 1});
  Xd = at::where(fin3, Xd, at::zeros_like(Xd));
  Yd = at::where(fin3, Yd, at::zeros_like(Yd));
  auto aligned = geometry::procrustes_align(Xd, Yd, wd).aligned;
  auto err = masked_mean((aligned - Yd).norm(2, -1), wd);
  err = at::where(finite, err, at::full_like(err, std::numeric_limits<double>::quiet_NaN()));
  return unbatch(err.to(X.scalar_type()), unb);
}

at::Tensor lsp_head_size(const at::Tensor& gt) {
  SMPLCAP_CHECK(gt.defined() && gt.dim() >= 2 && gt.size(-2) > kLspHeadTop, ConfigError,
                "lsp_head_size: expected LSP-ordered keypoints [B, J >= 14, D], got ",
                gt.defined() ? gt.sizes() : at::IntArrayRef{});
  return (gt.select(-2, kLspNeck) - gt.select(-2, kLspHeadTop)).norm(2, -1);
}

at::Tensor pck(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& visibility, double threshold,
               const at::Tensor& reference) {
  at::NoGradGuard no_grad;
  bool unb = false;
  auto [p, g] = batched("pck", pred, gt, 2, &unb);
  SMPLCAP_CHECK(threshold > 0, ConfigError, "pck: threshold must be > 0, got ", threshold);
  auto v = batched_mask("pck", visibility, p, unb);
  at::Tensor ref;
  if (reference.defined()) {
    ref = (unb && reference.dim() == 0 ? reference.reshape({1}) : reference).to(p.options());
    SMPLCAP_CHECK(ref.dim() == 1 && ref.size(0) == p.size(0), ConfigError, "pck: reference must be [B] = [",
                  p.size(0), "], got ", reference.sizes());
  } else {
    SMPLCAP_CHECK(p.size(1) > kLspHeadTop, ConfigError,
                  "pck: without a reference length the keypoints must be LSP-ordered (J >= 14) for the head "
                  "segment; got J = ",
                  p.size(1));
    ref = lsp_head_size(g);
  }
  auto correct = ((p - g).norm(2, -1) <= threshold * ref.unsqueeze(1)).to(p.scalar_type());
  auto vis = (v > 0).to(p.scalar_type());
  return unbatch(masked_mean(correct, vis), unb);
}

at::Tensor accel_error(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& valid) {
  at::NoGradGuard no_grad;
  SMPLCAP_CHECK(pred.defined() && gt.defined() && pred.sizes() == gt.sizes() && pred.dim() == 3 && pred.size(-1) == 3,
                ConfigError, "accel_error: expected pred and gt [T, J, 3] of one shape, got ",
                pred.defined() ? pred.sizes() : at::IntArrayRef{}, " and ", gt.defined() ? gt.sizes() : at::IntArrayRef{});
  const int64_t T = pred.size(0);
  SMPLCAP_CHECK(T >= 3, ConfigError, "accel_error: needs at least 3 frames, got ", T);
  auto common = at::promote_types(pred.scalar_type(), gt.scalar_type());
  if (!at::isFloatingType(common)) common = at::kFloat;
  auto accel = [&](const at::Tensor& x) {
    auto y = x.to(common);
    return y.slice(0, 0, T - 2) - 2 * y.slice(0, 1, T - 1) + y.slice(0, 2, T);
  };
  auto err = (accel(pred) - accel(gt)).norm(2, -1).mean(1);  // [T-2]
  if (valid.defined()) {
    SMPLCAP_CHECK(valid.dim() == 1 && valid.size(0) == T, ConfigError, "accel_error: valid must be [T] = [", T,
                  "], got ", valid.sizes());
    auto v = valid.to(at::kBool).to(pred.device());
    auto ok = v.slice(0, 0, T - 2).logical_and(v.slice(0, 1, T - 1)).logical_and(v.slice(0, 2, T));
    err = at::where(ok, err, at::full_like(err, std::numeric_limits<double>::quiet_NaN()));
  }
  return err;
}

double finite_mean(const at::Tensor& values) {
  if (!values.defined() || values.numel() == 0) return std::numeric_limits<double>::quiet_NaN();
  auto v = values.detach().to(at::kDouble).flatten();
  auto ok = at::isfinite(v);
  auto n = ok.sum().item<int64_t>();
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  return v.masked_select(ok).sum().item<double>() / static_cast<double>(n);
}

}  // namespace smplcap::eval
