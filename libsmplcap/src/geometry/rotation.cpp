// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/geometry/rotation.h"

#include <torch/types.h>

#include <cctype>
#include <cmath>
#include <string>
#include <vector>

#include "smplcap/core/error.h"

namespace smplcap::geometry {

at::Tensor rot6d_to_rotmat(const at::Tensor& x) {
  SMPLCAP_CHECK(x.defined() && x.dim() >= 1 && x.size(-1) == 6, ConfigError, "rot6d_to_rotmat: 6D rotations must be [..., 6], got ",
                x.defined() ? smplcap::str(x.sizes()) : std::string("an undefined tensor"));
  auto sizes = x.sizes().vec();
  sizes.pop_back();
  const at::Tensor m = x.reshape({-1, 3, 2});
  const at::Tensor a1 = m.select(2, 0), a2 = m.select(2, 1);
  const at::Tensor b1 = a1 / a1.norm(2, 1, true).clamp_min(1e-12);
  const at::Tensor u = a2 - (b1 * a2).sum(1, true) * b1;
  const at::Tensor b2 = u / u.norm(2, 1, true).clamp_min(1e-12);
  const at::Tensor b3 = at::cross(b1, b2, 1);
  sizes.push_back(3);
  sizes.push_back(3);
  return at::stack({b1, b2, b3}, -1).reshape(sizes);
}

namespace {

int axis_index(char c) {
  switch (std::toupper(static_cast<unsigned char>(c))) {
    case 'X': return 0;
    case 'Y': return 1;
    case 'Z': return 2;
    default: return -1;
  }
}

std::vector<int> parse_axes(const std::string& axes, bool distinct) {
  std::vector<int> a;
  for (char c : axes) {
    const int k = axis_index(c);
    SMPLCAP_CHECK(k >= 0, ConfigError, "Euler axes must be letters X, Y, Z, got '", axes, "'");
    a.push_back(k);
  }
  SMPLCAP_CHECK(a.size() == 3, ConfigError, "Euler axes must be 3 letters, got '", axes, "'");
  if (distinct)
    SMPLCAP_CHECK(a[0] != a[1] && a[1] != a[2] && a[0] != a[2], ConfigError,
                  "matrix_to_euler needs three distinct axes, got '", axes, "'");
  return a;
}

}  // namespace

at::Tensor axis_rotation(const at::Tensor& degrees, char axis) {
  const int a = axis_index(axis);
  SMPLCAP_CHECK(a >= 0, ConfigError, "axis_rotation: the axis must be X, Y or Z, got '", std::string(1, axis), "'");
  const at::Tensor t = degrees.to(at::kDouble) * (M_PI / 180.0);
  const at::Tensor c = at::cos(t), s = at::sin(t), o = at::ones_like(t), z = at::zeros_like(t);
  at::Tensor m = a == 0 ? at::stack({o, z, z, z, c, -s, z, s, c}, -1)
               : a == 1 ? at::stack({c, z, s, z, o, z, -s, z, c}, -1)
                        : at::stack({c, -s, z, s, c, z, z, z, o}, -1);
  std::vector<int64_t> shape = t.sizes().vec();
  shape.push_back(3);
  shape.push_back(3);
  return m.reshape(shape);
}

at::Tensor euler_to_matrix(const at::Tensor& degrees, const std::string& axes) {
  parse_axes(axes, false);
  SMPLCAP_CHECK(degrees.dim() >= 1 && degrees.size(-1) == 3, ConfigError,
                "euler_to_matrix: angles must be [..., 3], got ", degrees.sizes());
  at::Tensor R;
  for (int k = 0; k < 3; ++k) {
    const at::Tensor m = axis_rotation(degrees.select(-1, k), axes[static_cast<size_t>(k)]);
    R = R.defined() ? at::matmul(R, m) : m;
  }
  return R;
}

at::Tensor matrix_to_euler(const at::Tensor& rotations, const std::string& axes) {
  const std::vector<int> ax = parse_axes(axes, true);
  SMPLCAP_CHECK(rotations.dim() >= 2 && rotations.size(-1) == 3 && rotations.size(-2) == 3, ConfigError,
                "matrix_to_euler: rotations must be [..., 3, 3], got ", rotations.sizes());
  const int a = ax[0], b = ax[1], c = ax[2];
  // R = Ra(α)·Rb(β)·Rc(γ); s = +1 when (a, b, c) is a cyclic order of (x, y, z).
  const double s = ((b - a + 3) % 3 == 1) ? 1.0 : -1.0;
  at::Tensor R = rotations.to(at::kDouble);
  auto e = [&](int i, int j) { return R.select(-2, i).select(-1, j); };
  at::Tensor beta = at::asin(at::clamp(s * e(a, c), -1.0, 1.0));
  at::Tensor alpha = at::atan2(-s * e(b, c), e(c, c));
  at::Tensor gamma = at::atan2(-s * e(a, b), e(a, a));
  // Gimbal lock (|β| = 90°): only α ± γ is defined; take γ = 0 and α from the b-th column.
  at::Tensor locked = at::abs(s * e(a, c)) > 1.0 - 1e-12;
  alpha = at::where(locked, at::atan2(s * e(c, b), e(b, b)), alpha);
  gamma = at::where(locked, at::zeros_like(gamma), gamma);
  return at::stack({alpha, beta, gamma}, -1) * (180.0 / M_PI);
}

at::Tensor unwrap_euler(const at::Tensor& degrees) {
  SMPLCAP_CHECK(degrees.dim() == 2 && degrees.size(1) == 3, ConfigError,
                "unwrap_euler: degrees should be [T, 3], got ", degrees.sizes());
  at::Tensor d = degrees.to(at::kDouble).contiguous().clone();
  auto acc = d.accessor<double, 2>();
  auto near = [](double v, double ref) { return v + 360.0 * std::round((ref - v) / 360.0); };
  for (int64_t i = 1; i < d.size(0); ++i) {
    double best[3] = {0, 0, 0}, best_cost = 1e300;
    const double cand[2][3] = {{acc[i][0], acc[i][1], acc[i][2]},
                               {acc[i][0] + 180.0, 180.0 - acc[i][1], acc[i][2] + 180.0}};
    for (const auto& c : cand) {
      double v[3], cost = 0;
      for (int k = 0; k < 3; ++k) {
        v[k] = near(c[k], acc[i - 1][k]);
        cost += std::abs(v[k] - acc[i - 1][k]);
      }
      if (cost < best_cost - 1e-9) {
        best_cost = cost;
        for (int k = 0; k < 3; ++k) best[k] = v[k];
      }
    }
    for (int k = 0; k < 3; ++k) acc[i][k] = best[k];
  }
  return d;
}

at::Tensor nearest_rotation(const at::Tensor& M) {
  SMPLCAP_CHECK(M.dim() >= 2 && M.size(-1) == 3 && M.size(-2) == 3, ConfigError,
                "nearest_rotation: matrices should be [..., 3, 3], got ", M.sizes());
  auto [U, S, Vh] = at::linalg_svd(M, false);
  at::Tensor d = at::linalg_det(at::matmul(U, Vh));
  at::Tensor D = at::ones_like(S);
  D.select(-1, 2).copy_(d);
  return at::matmul(U * D.unsqueeze(-2), Vh);
}

at::Tensor rotation_average(const at::Tensor& rotations, const at::Tensor& weights) {
  SMPLCAP_CHECK(rotations.dim() >= 3 && rotations.size(-1) == 3 && rotations.size(-2) == 3, ConfigError,
                "rotation_average: rotations should be [K, ..., 3, 3], got ", rotations.sizes());
  SMPLCAP_CHECK(weights.dim() == 1 && weights.size(0) == rotations.size(0), ConfigError,
                "rotation_average: weights should be [K] with K = ", rotations.size(0), ", got ", weights.sizes());
  at::Tensor w = weights.to(at::kDouble);
  SMPLCAP_CHECK((w >= 0).all().item<bool>() && w.sum().item<double>() > 0, ConfigError,
                "rotation_average: weights must be non-negative and not all zero");
  w = w / w.sum();
  std::vector<int64_t> shape(static_cast<size_t>(rotations.dim()), 1);
  shape[0] = w.size(0);
  at::Tensor M = (rotations.to(at::kDouble) * w.view(shape)).sum(0);
  return nearest_rotation(M);
}

at::Tensor relative_rotation(const at::Tensor& a, const at::Tensor& b) {
  SMPLCAP_CHECK(a.dim() == 3 && a.sizes() == b.sizes() && a.size(1) == 3 && a.size(2) == 3, ConfigError,
                "relative_rotation: a and b should both be [T, 3, 3], got ", a.sizes(), " and ", b.sizes());
  // Σ‖R B − A‖² = const − 2 tr(Rᵀ Σ A Bᵀ): R = proj(Σ A_t B_tᵀ).
  return nearest_rotation(at::matmul(a.to(at::kDouble), b.to(at::kDouble).transpose(1, 2)).sum(0));
}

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
