// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/eval/metrics.h"

#include <ATen/ATen.h>
#include <ATen/core/grad_mode.h>

#include <cmath>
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

namespace {
/// [T] frame numbers (undefined = 0..T-1) as int64 on the CPU, checked.
at::Tensor frame_numbers(const at::Tensor& frame_index, int64_t T, const char* who) {
  if (!frame_index.defined()) return at::arange(T, at::kLong);
  SMPLCAP_CHECK(frame_index.dim() == 1 && frame_index.size(0) == T, ConfigError, who, ": frame_index must be [T] = [",
                T, "], got ", frame_index.sizes());
  return frame_index.to(at::kCPU, at::kLong);
}
}  // namespace

at::Tensor accel_error(const at::Tensor& pred, const at::Tensor& gt, const at::Tensor& valid,
                       const at::Tensor& frame_index) {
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
  if (frame_index.defined()) {
    const at::Tensor step = frame_numbers(frame_index, T, "accel_error").diff();  // [T - 1]
    const at::Tensor consecutive = (step.slice(0, 0, T - 2) == 1).logical_and(step.slice(0, 1, T - 1) == 1);
    err = at::where(consecutive.to(err.device()), err, at::full_like(err, std::numeric_limits<double>::quiet_NaN()));
  }
  return err;
}

at::Tensor interior_angle_deg(const at::Tensor& a, const at::Tensor& b, const at::Tensor& c) {
  SMPLCAP_CHECK(a.defined() && b.defined() && c.defined() && a.dim() >= 1 && a.sizes() == b.sizes() &&
                    a.sizes() == c.sizes() && (a.size(-1) == 2 || a.size(-1) == 3),
                ConfigError, "interior_angle_deg: a, b, c are [..., 2 | 3] points of one shape, got ",
                a.defined() ? smplcap::str(a.sizes()) : std::string("undefined"), ", ",
                b.defined() ? smplcap::str(b.sizes()) : std::string("undefined"), ", ",
                c.defined() ? smplcap::str(c.sizes()) : std::string("undefined"));
  const at::Tensor u = a.to(at::kDouble) - b.to(at::kDouble), v = c.to(at::kDouble) - b.to(at::kDouble);
  const at::Tensor den = u.norm(2, -1) * v.norm(2, -1);
  const at::Tensor cosine = ((u * v).sum(-1) / den).clamp(-1, 1);
  const at::Tensor deg = cosine.acos() * (180.0 / M_PI);
  return at::where(den > 0, deg, at::full_like(deg, std::numeric_limits<double>::quiet_NaN()));
}

FootSkating foot_skating(const at::Tensor& pred, const at::Tensor& reference, const at::Tensor& frame_index,
                         const FootSkatingOptions& o) {
  SMPLCAP_CHECK(pred.defined() && reference.defined() && pred.dim() == 3 && pred.sizes() == reference.sizes() &&
                    pred.size(2) == 3,
                ConfigError, "foot_skating: pred and reference are [T, J, 3] of one shape, got ",
                pred.defined() ? smplcap::str(pred.sizes()) : std::string("undefined"), " and ",
                reference.defined() ? smplcap::str(reference.sizes()) : std::string("undefined"));
  const int64_t T = pred.size(0);
  FootSkating out;
  if (T < 2) return out;
  const at::Tensor p = pred.to(at::kCPU, at::kDouble), r = reference.to(at::kCPU, at::kDouble);
  const at::Tensor one_apart = frame_numbers(frame_index, T, "foot_skating").diff() == 1;  // [T - 1]
  double sum = 0;
  for (int64_t ankle : o.ankles()) {
    SMPLCAP_CHECK(ankle >= 0 && ankle < p.size(1), ConfigError, "foot_skating: ankle ", ankle, " is not one of the ",
                  p.size(1), " joints");
    const at::Tensor ra = r.select(1, ankle), pa = p.select(1, ankle);  // [T, 3]
    const double low = ra.select(1, 1).min().item<double>();
    const at::Tensor low_enough = (ra.slice(0, 1, T).select(1, 1) - low) <= o.contact_height_m();
    const at::Tensor still = (ra.slice(0, 1, T) - ra.slice(0, 0, T - 1)).norm(2, -1) < o.contact_still_m();
    const at::Tensor contact = one_apart.logical_and(low_enough).logical_and(still);
    const at::Tensor dxz = (pa.slice(0, 1, T) - pa.slice(0, 0, T - 1)).index_select(1, at::tensor({0, 2}, at::kLong));
    sum += dxz.norm(2, -1).masked_select(contact).sum().item<double>();
    out.steps += contact.sum().item<int64_t>();
  }
  if (out.steps > 0) out.mm_per_frame = 1000.0 * sum / static_cast<double>(out.steps);
  return out;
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
