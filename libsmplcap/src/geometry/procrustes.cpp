// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/geometry/procrustes.h"

#include <torch/types.h>

#include <cmath>
#include <limits>

#include "smplcap/core/error.h"

namespace smplcap::geometry {

SimilarityTransform procrustes_align(const at::Tensor& source, const at::Tensor& target, const at::Tensor& weights) {
  SMPLCAP_CHECK(source.sizes() == target.sizes(), ConfigError,
                "procrustes_align: source ", source.sizes(), " and target ", target.sizes(),
                " must have the same shape");
  SMPLCAP_CHECK((source.dim() == 2 || source.dim() == 3) && source.size(-1) == 3, ConfigError,
                "procrustes_align: expected [B, P, 3] or [P, 3], got ", source.sizes());
  const bool unbatched = source.dim() == 2;
  auto X = unbatched ? source.unsqueeze(0) : source;
  auto Y = unbatched ? target.unsqueeze(0) : target;
  at::Tensor w;
  if (weights.defined()) {
    w = unbatched && weights.dim() == 1 ? weights.unsqueeze(0) : weights;
    SMPLCAP_CHECK(w.dim() == 2 && w.size(0) == X.size(0) && w.size(1) == X.size(1), ConfigError,
                  "procrustes_align: weights must be [B, P] = [", X.size(0), ", ", X.size(1), "], got ", weights.sizes());
    w = w.to(X.options());
  } else {
    w = torch::ones({X.size(0), X.size(1)}, X.options());
  }
  // Normalised weights (a sample of weight 0 everywhere gives NaN scale, not a division error).
  auto wn = (w / w.sum(1, true).clamp_min(std::numeric_limits<float>::min())).unsqueeze(-1);  // [B, P, 1]
  auto mu_x = (X * wn).sum(1, true), mu_y = (Y * wn).sum(1, true);
  auto Xc = X - mu_x, Yc = Y - mu_y;
  auto var_x = (wn * Xc * Xc).sum({1, 2});  // [B]
  // Umeyama: SVD of the weighted cross-covariance Σ w yᵀx; the sign fix excludes reflections
  // (a degenerate det of 0 counts as +1).
  auto K = torch::matmul((Yc * wn).transpose(1, 2), Xc);  // [B, 3, 3]
  auto [U, S, Vh] = torch::linalg_svd(K, /*full_matrices=*/false);
  auto d = torch::sign(torch::det(torch::matmul(U, Vh)));
  d = torch::where(d == 0, torch::ones_like(d), d);
  auto ones = torch::ones_like(d);
  auto D = torch::diag_embed(torch::stack({ones, ones, d}, -1));
  auto Rm = torch::matmul(torch::matmul(U, D), Vh);  // [B, 3, 3]
  auto scale = (S * torch::diagonal(D, 0, -2, -1)).sum(-1) / var_x;
  auto t = mu_y.squeeze(1) - scale.unsqueeze(-1) * torch::matmul(Rm, mu_x.squeeze(1).unsqueeze(-1)).squeeze(-1);
  auto aligned = scale.view({-1, 1, 1}) * torch::matmul(X, Rm.transpose(1, 2)) + t.unsqueeze(1);
  if (unbatched) return {scale.squeeze(0), Rm.squeeze(0), t.squeeze(0), aligned.squeeze(0)};
  return {scale, Rm, t, aligned};
}

}  // namespace smplcap::geometry

namespace smplcap::geometry {

HeadingTransform heading_align(const at::Tensor& source, const at::Tensor& target, const at::Tensor& weights,
                               bool vertical_translation) {
  SMPLCAP_CHECK(source.defined() && target.defined() && source.sizes() == target.sizes() && source.dim() >= 1 &&
                    source.size(-1) == 3,
                ConfigError, "heading_align: expected source and target [..., 3] of one shape, got ",
                source.defined() ? source.sizes() : at::IntArrayRef{}, " and ",
                target.defined() ? target.sizes() : at::IntArrayRef{});
  auto common = at::promote_types(source.scalar_type(), target.scalar_type());
  if (!at::isFloatingType(common)) common = at::kDouble;
  at::Tensor X = source.to(common).reshape({-1, 3}), Y = target.to(common).reshape({-1, 3});
  at::Tensor w;
  if (weights.defined()) {
    SMPLCAP_CHECK(weights.numel() == X.size(0), ConfigError, "heading_align: weights must have ", X.size(0),
                  " entries (one per point), got ", weights.sizes());
    w = weights.to(X.options()).reshape({-1, 1});
  } else {
    w = torch::ones({X.size(0), 1}, X.options());
  }
  const at::Tensor wsum = w.sum();
  SMPLCAP_CHECK(wsum.item<double>() > 0, ConfigError, "heading_align: the weights sum to zero (no point to fit)");
  at::Tensor mx = (w * X).sum(0) / wsum, my = (w * Y).sum(0) / wsum;
  at::Tensor P = X - mx, Q = Y - my;
  auto col = [](const at::Tensor& m, int k) { return m.select(1, k); };
  const double sn = (w.squeeze(1) * (col(Q, 0) * col(P, 2) - col(Q, 2) * col(P, 0))).sum().item<double>();
  const double cs = (w.squeeze(1) * (col(Q, 0) * col(P, 0) + col(Q, 2) * col(P, 2))).sum().item<double>();
  HeadingTransform h;
  h.angle = std::atan2(sn, cs);
  const double c = std::cos(h.angle), s = std::sin(h.angle);
  h.rotation = torch::tensor({c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c}, X.options()).view({3, 3});
  h.translation = my - torch::matmul(h.rotation, mx);
  if (!vertical_translation) h.translation[1] = 0;
  h.aligned = (torch::matmul(X, h.rotation.t()) + h.translation).view(source.sizes());
  return h;
}

}  // namespace smplcap::geometry
