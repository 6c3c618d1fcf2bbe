// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/geometry/procrustes.h"

#include <torch/torch.h>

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
