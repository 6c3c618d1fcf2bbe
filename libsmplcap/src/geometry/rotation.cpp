// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/geometry/rotation.h"

#include <torch/types.h>

#include "smplcap/core/error.h"

namespace smplcap::geometry {

at::Tensor skew(const at::Tensor& v) {
  SMPLCAP_CHECK(v.dim() >= 1 && v.size(-1) == 3, ConfigError, "skew: expected [..., 3], got ",
                v.sizes());
  auto x = v.select(-1, 0), y = v.select(-1, 1), z = v.select(-1, 2);
  auto o = torch::zeros_like(x);
  auto rows = torch::stack({o, -z, y, z, o, -x, -y, x, o}, -1);
  auto shape = v.sizes().vec();
  shape.back() = 3;
  shape.push_back(3);
  return rows.view(shape);
}

at::Tensor rotation_between(const at::Tensor& from, const at::Tensor& to) {
  SMPLCAP_CHECK(from.defined() && to.defined() && from.dim() >= 1 && from.size(-1) == 3 && from.sizes() == to.sizes(),
                ConfigError, "rotation_between: expected two [..., 3] directions of one shape, got ",
                from.defined() ? from.sizes() : at::IntArrayRef{}, " and ", to.defined() ? to.sizes() : at::IntArrayRef{});
  auto a = from / from.norm(2, -1, true), b = to / to.norm(2, -1, true);
  auto axis = torch::cross(a, b, -1);
  auto sn = axis.norm(2, -1, true), cs = (a * b).sum(-1, true);
  // Opposite directions: any axis perpendicular to `a` (a × x, or a × y when a is along x).
  auto ex = torch::zeros_like(a);
  ex.select(-1, 0).fill_(1);
  auto ey = torch::zeros_like(a);
  ey.select(-1, 1).fill_(1);
  auto perp = torch::cross(a, ex, -1);
  perp = torch::where(perp.norm(2, -1, true) < 1e-6, torch::cross(a, ey, -1), perp);
  const double tiny = 1e-12;
  auto unit = torch::where(sn > tiny, axis / sn.clamp_min(tiny), perp / perp.norm(2, -1, true));
  return batch_rodrigues(unit * torch::atan2(sn, cs));
}

at::Tensor batch_rodrigues(const at::Tensor& rot_vecs) {
  SMPLCAP_CHECK(rot_vecs.dim() >= 1 && rot_vecs.size(-1) == 3, ConfigError,
                "batch_rodrigues: expected axis-angle [..., 3], got ", rot_vecs.sizes());
  // R = I + a·K + b·K² with K = skew(ω) (unnormalised), a = sin θ / θ, b = (1 − cos θ) / θ²,
  // which equals the unit-axis form of SPEC.md §1. Below a small angle a and b come from their
  // Taylor series, so R and its gradient are exact and finite at ω = 0.
  auto theta2 = (rot_vecs * rot_vecs).sum(-1, /*keepdim=*/true).unsqueeze(-1);  // [..., 1, 1]
  const double small = rot_vecs.scalar_type() == at::kDouble ? 1e-8 : 1e-4;
  auto is_small = theta2 < small;
  auto safe2 = torch::where(is_small, torch::ones_like(theta2), theta2);
  auto theta = safe2.sqrt();
  auto a_big = theta.sin() / theta;
  auto b_big = (1 - theta.cos()) / safe2;
  auto a_small = 1 - theta2 / 6 + theta2 * theta2 / 120;
  auto b_small = 0.5 - theta2 / 24 + theta2 * theta2 / 720;
  auto a = torch::where(is_small, a_small, a_big);
  auto b = torch::where(is_small, b_small, b_big);
  auto K = skew(rot_vecs);
  auto eye = torch::eye(3, rot_vecs.options());
  return eye + a * K + b * torch::matmul(K, K);
}

at::Tensor rotation_matrix_to_axis_angle(const at::Tensor& rot_mats) {
  SMPLCAP_CHECK(rot_mats.dim() >= 2 && rot_mats.size(-1) == 3 && rot_mats.size(-2) == 3, ConfigError,
                "rotation_matrix_to_axis_angle: expected [..., 3, 3], got ", rot_mats.sizes());
  // Via a unit quaternion (Shepperd's method: pick the largest of w², x², y², z² to divide by),
  // which is stable for every angle including 0 and π.
  auto R = rot_mats;
  auto m00 = R.select(-1, 0).select(-1, 0), m11 = R.select(-1, 1).select(-1, 1),
       m22 = R.select(-1, 2).select(-1, 2);
  auto m01 = R.select(-2, 0).select(-1, 1), m10 = R.select(-2, 1).select(-1, 0);
  auto m02 = R.select(-2, 0).select(-1, 2), m20 = R.select(-2, 2).select(-1, 0);
  auto m12 = R.select(-2, 1).select(-1, 2), m21 = R.select(-2, 2).select(-1, 1);
  auto tr = m00 + m11 + m22;
  // Four candidate quaternions (w, x, y, z), each scaled by 4·(its largest component).
  auto q0 = torch::stack({1 + tr, m21 - m12, m02 - m20, m10 - m01}, -1);
  auto q1 = torch::stack({m21 - m12, 1 + m00 - m11 - m22, m01 + m10, m02 + m20}, -1);
  auto q2 = torch::stack({m02 - m20, m01 + m10, 1 - m00 + m11 - m22, m12 + m21}, -1);
  auto q3 = torch::stack({m10 - m01, m02 + m20, m12 + m21, 1 - m00 - m11 + m22}, -1);
  auto cands = torch::stack({q0, q1, q2, q3}, -2);  // [..., 4, 4]
  auto diag = torch::stack({tr, m00, m11, m22}, -1);
  auto best = diag.argmax(-1, /*keepdim=*/true);  // [..., 1]
  auto shape = cands.sizes().vec();
  shape[shape.size() - 2] = 1;
  auto q = cands.gather(-2, best.unsqueeze(-1).expand(shape)).squeeze(-2);
  q = q / q.norm(2, -1, true);
  // Canonical hemisphere w ≥ 0 so that θ ∈ [0, π].
  auto sign = torch::where(q.select(-1, 0) < 0, -torch::ones_like(tr), torch::ones_like(tr));
  q = q * sign.unsqueeze(-1);
  auto w = q.select(-1, 0);
  auto v = q.narrow(-1, 1, 3);
  auto vnorm2 = (v * v).sum(-1, true);
  const double small = R.scalar_type() == at::kDouble ? 1e-16 : 1e-10;
  auto is_small = vnorm2 < small;
  auto vnorm = torch::where(is_small, torch::ones_like(vnorm2), vnorm2).sqrt();
  auto theta = 2 * torch::atan2(vnorm, w.unsqueeze(-1));
  // Small angle: ω ≈ 2·v / w (first order of θ/|v| = 2/w). Both branches of torch::where get a
  // gradient (the unselected one multiplied by 0), so each branch must be finite everywhere: at
  // 180° w = 0 and 2/w would be inf, whose gradient 0·inf is NaN. Hence the safe denominator.
  auto wu = w.unsqueeze(-1);
  auto safe_w = torch::where(is_small, wu, torch::ones_like(wu));
  auto scale = torch::where(is_small, 2 / safe_w, theta / vnorm);
  return v * scale;
}

}  // namespace smplcap::geometry
