// SPDX-License-Identifier: BSD-3-Clause
// Fused Rodrigues and kinematic chain, each one autograd Function with a hand-derived backward.
// The tensor-op formulations (geometry::batch_rodrigues, body::batch_rigid_transform) launch
// dozens of tiny ops per call, which dominates at small batch sizes; these loops do the same
// arithmetic in one pass. Tests compare both formulations and finite differences.
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/types.h>

#include <cmath>

#include "body/kernels.h"
#include "smplcap/body/lbs.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::body::kernels {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// ---- Rodrigues: R = I + a K + b K², K = skew(ω), a = sin θ/θ, b = (1 − cos θ)/θ² -----------
template <typename T>
struct RodCoef {
  T a, b, da, db;  // da = a'(θ)/θ, db = b'(θ)/θ (finite at θ = 0)
};

template <typename T>
RodCoef<T> rod_coef(T t2_in) {
  // Always evaluated in double: (θ sin θ − 2(1 − cos θ))/θ⁴ cancels badly in float32.
  const double t2 = static_cast<double>(t2_in);
  double a, b, da, db;
  if (t2 < 1e-4) {
    // Taylor series; the first omitted terms are below 1e-16 for θ² < 1e-4.
    a = 1 - t2 / 6 + t2 * t2 / 120;
    b = 0.5 - t2 / 24 + t2 * t2 / 720;
    da = -1.0 / 3 + t2 / 30 - t2 * t2 / 840;
    db = -1.0 / 12 + t2 / 180 - t2 * t2 / 6720;
  } else {
    const double t = std::sqrt(t2), s = std::sin(t), co = std::cos(t);
    a = s / t;
    b = (1 - co) / t2;
    da = (t * co - s) / (t2 * t);             // a'(θ)/θ
    db = (t * s - 2 * (1 - co)) / (t2 * t2);  // b'(θ)/θ
  }
  return {static_cast<T>(a), static_cast<T>(b), static_cast<T>(da), static_cast<T>(db)};
}

template <typename T>
void skew3(const T* w, T* K) {
  K[0] = 0, K[1] = -w[2], K[2] = w[1];
  K[3] = w[2], K[4] = 0, K[5] = -w[0];
  K[6] = -w[1], K[7] = w[0], K[8] = 0;
}

template <typename T>
void mat3mul(const T* A, const T* B, T* C) {  // C = A B (row-major 3×3)
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
}

class RodriguesFunction : public torch::autograd::Function<RodriguesFunction> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& aa) {
    auto w = aa.contiguous();
    const int64_t n = w.numel() / 3;
    auto shape = w.sizes().vec();
    shape.back() = 3;
    shape.push_back(3);
    auto R = torch::empty(shape, w.options());
    AT_DISPATCH_FLOATING_TYPES(w.scalar_type(), "smplcap_rodrigues", [&] {
      const scalar_t* pw = w.data_ptr<scalar_t>();
      scalar_t* pr = R.data_ptr<scalar_t>();
      at::parallel_for(0, n, 2048, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
          const scalar_t* v = pw + 3 * i;
          auto c = rod_coef<scalar_t>(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
          scalar_t K[9], K2[9];
          skew3(v, K);
          mat3mul(K, K, K2);
          scalar_t* o = pr + 9 * i;
          for (int k = 0; k < 9; ++k) o[k] = c.a * K[k] + c.b * K2[k];
          o[0] += 1, o[4] += 1, o[8] += 1;
        }
      });
    });
    ctx->save_for_backward({w});
    return R;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    auto w = ctx->get_saved_variables()[0];
    auto G = grads[0].contiguous();
    auto gw = torch::empty_like(w);
    const int64_t n = w.numel() / 3;
    AT_DISPATCH_FLOATING_TYPES(w.scalar_type(), "smplcap_rodrigues_backward", [&] {
      const scalar_t* pw = w.data_ptr<scalar_t>();
      const scalar_t* pg = G.data_ptr<scalar_t>();
      scalar_t* po = gw.data_ptr<scalar_t>();
      at::parallel_for(0, n, 2048, [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
          const scalar_t* v = pw + 3 * i;
          const scalar_t* g = pg + 9 * i;
          auto c = rod_coef<scalar_t>(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
          scalar_t K[9], K2[9], Kt[9];
          skew3(v, K);
          mat3mul(K, K, K2);
          for (int r = 0; r < 3; ++r)
            for (int q = 0; q < 3; ++q) Kt[3 * r + q] = K[3 * q + r];
          // dL/dK = a·G + b·(G Kᵀ + Kᵀ G); dL/da = <G, K>, dL/db = <G, K²>.
          scalar_t GKt[9], KtG[9];
          mat3mul(g, Kt, GKt);
          mat3mul(Kt, g, KtG);
          scalar_t gK[9], ga = 0, gb = 0;
          for (int k = 0; k < 9; ++k) {
            gK[k] = c.a * g[k] + c.b * (GKt[k] + KtG[k]);
            ga += g[k] * K[k];
            gb += g[k] * K2[k];
          }
          // K = skew(ω): ∂K/∂ω_x has +1 at (2,1) and −1 at (1,2), etc.
          const scalar_t radial = ga * c.da + gb * c.db;  // d/dω of a(θ), b(θ) = (a'/θ)·ω
          scalar_t* o = po + 3 * i;
          o[0] = gK[7] - gK[5] + radial * v[0];
          o[1] = gK[2] - gK[6] + radial * v[1];
          o[2] = gK[3] - gK[1] + radial * v[2];
        }
      });
    });
    return {gw};
  }
};

// ---- Kinematic chain ------------------------------------------------------------------------
// Per batch element: G_R[i] = G_R[p] R[i], G_t[i] = G_R[p] (j[i] − j[p]) + G_t[p],
// posed_joints[i] = G_t[i], A[i] = [G_R[i] | G_t[i] − G_R[i] j[i]; 0 0 0 1].
template <typename T>
void chain_forward(const T* R, const T* jt, const int64_t* par, T* GR, T* Gt, T* A, int64_t B, int64_t J) {
  at::parallel_for(0, B, 64, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      const T* Rb = R + b * J * 9;
      const T* jb = jt + b * J * 3;
      T* gr = GR + b * J * 9;
      T* gt = Gt + b * J * 3;
      T* Ab = A + b * J * 16;
      for (int64_t i = 0; i < J; ++i) {
        const int64_t p = par[i];
        if (p < 0) {
          for (int k = 0; k < 9; ++k) gr[9 * i + k] = Rb[9 * i + k];
          for (int k = 0; k < 3; ++k) gt[3 * i + k] = jb[3 * i + k];
        } else {
          mat3mul(gr + 9 * p, Rb + 9 * i, gr + 9 * i);
          T d[3] = {jb[3 * i] - jb[3 * p], jb[3 * i + 1] - jb[3 * p + 1], jb[3 * i + 2] - jb[3 * p + 2]};
          const T* P = gr + 9 * p;
          for (int r = 0; r < 3; ++r)
            gt[3 * i + r] = P[3 * r] * d[0] + P[3 * r + 1] * d[1] + P[3 * r + 2] * d[2] + gt[3 * p + r];
        }
        const T* g = gr + 9 * i;
        const T* j = jb + 3 * i;
        T* a = Ab + 16 * i;
        for (int r = 0; r < 3; ++r) {
          a[4 * r] = g[3 * r], a[4 * r + 1] = g[3 * r + 1], a[4 * r + 2] = g[3 * r + 2];
          a[4 * r + 3] = gt[3 * i + r] - (g[3 * r] * j[0] + g[3 * r + 1] * j[1] + g[3 * r + 2] * j[2]);
        }
        a[12] = 0, a[13] = 0, a[14] = 0, a[15] = 1;
      }
    }
  });
}

template <typename T>
void chain_backward(const T* R, const T* jt, const int64_t* par, const T* GR, const T* gPJ, const T* gA, T* gRout,
                    T* gJout, int64_t B, int64_t J) {
  at::parallel_for(0, B, 64, [&](int64_t b0, int64_t b1) {
    std::vector<T> gGR(static_cast<size_t>(J * 9)), gGt(static_cast<size_t>(J * 3));
    for (int64_t b = b0; b < b1; ++b) {
      const T* Rb = R + b * J * 9;
      const T* jb = jt + b * J * 3;
      const T* gr = GR + b * J * 9;
      T* gRb = gRout + b * J * 9;
      T* gjb = gJout + b * J * 3;
      for (int64_t i = 0; i < J * 3; ++i) gjb[i] = 0;
      // Seeds from the outputs.
      for (int64_t i = 0; i < J; ++i) {
        const T* ga = gA ? gA + (b * J + i) * 16 : nullptr;
        const T* gp = gPJ ? gPJ + (b * J + i) * 3 : nullptr;
        const T* g = gr + 9 * i;
        const T* j = jb + 3 * i;
        for (int r = 0; r < 3; ++r) {
          const T gat = ga ? ga[4 * r + 3] : T(0);
          gGt[3 * i + r] = gat + (gp ? gp[r] : T(0));
          for (int c = 0; c < 3; ++c) gGR[9 * i + 3 * r + c] = (ga ? ga[4 * r + c] : T(0)) - gat * j[c];
        }
        // a_t = G_t − G_R j  ⇒  ∂/∂j = −G_Rᵀ g_at
        if (ga)
          for (int c = 0; c < 3; ++c)
            gjb[3 * i + c] -= g[c] * ga[3] + g[3 + c] * ga[7] + g[6 + c] * ga[11];
      }
      // Reverse topological order: children (higher index) before parents.
      for (int64_t i = J - 1; i >= 0; --i) {
        const int64_t p = par[i];
        T* gRi = gRb + 9 * i;
        if (p < 0) {
          for (int k = 0; k < 9; ++k) gRi[k] = gGR[9 * i + k];
          for (int k = 0; k < 3; ++k) gjb[3 * i + k] += gGt[3 * i + k];
          continue;
        }
        const T* P = gr + 9 * p;
        const T* Ri = Rb + 9 * i;
        const T* gG = gGR.data() + 9 * i;
        // G_R[i] = P R_i: gR_i = Pᵀ gG; gP += gG R_iᵀ.
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) {
            gRi[3 * r + c] = P[r] * gG[c] + P[3 + r] * gG[3 + c] + P[6 + r] * gG[6 + c];
            gGR[9 * p + 3 * r + c] += gG[3 * r] * Ri[3 * c] + gG[3 * r + 1] * Ri[3 * c + 1] + gG[3 * r + 2] * Ri[3 * c + 2];
          }
        // G_t[i] = P d + G_t[p], d = j_i − j_p.
        const T* gt = gGt.data() + 3 * i;
        T d[3] = {jb[3 * i] - jb[3 * p], jb[3 * i + 1] - jb[3 * p + 1], jb[3 * i + 2] - jb[3 * p + 2]};
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) gGR[9 * p + 3 * r + c] += gt[r] * d[c];
        for (int c = 0; c < 3; ++c) {
          const T gd = P[c] * gt[0] + P[3 + c] * gt[1] + P[6 + c] * gt[2];
          gjb[3 * i + c] += gd;
          gjb[3 * p + c] -= gd;
          gGt[3 * p + c] += gt[c];
        }
      }
    }
  });
}

class ChainFunction : public torch::autograd::Function<ChainFunction> {
 public:
  static variable_list forward(AutogradContext* ctx, const at::Tensor& rot_mats, const at::Tensor& joints,
                               const at::Tensor& parents) {
    auto R = rot_mats.contiguous();
    auto jt = joints.contiguous();
    const int64_t B = R.size(0), J = R.size(1);
    auto GR = torch::empty({B, J, 3, 3}, R.options());
    auto Gt = torch::empty({B, J, 3}, R.options());
    auto A = torch::empty({B, J, 4, 4}, R.options());
    AT_DISPATCH_FLOATING_TYPES(R.scalar_type(), "smplcap_chain", [&] {
      chain_forward<scalar_t>(R.data_ptr<scalar_t>(), jt.data_ptr<scalar_t>(), parents.data_ptr<int64_t>(),
                              GR.data_ptr<scalar_t>(), Gt.data_ptr<scalar_t>(), A.data_ptr<scalar_t>(), B, J);
    });
    ctx->save_for_backward({R, jt, parents, GR});
    return {Gt, A};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    auto s = ctx->get_saved_variables();
    auto R = s[0], jt = s[1], parents = s[2], GR = s[3];
    const int64_t B = R.size(0), J = R.size(1);
    auto gPJ = grads[0].defined() ? grads[0].contiguous() : at::Tensor();
    auto gA = grads[1].defined() ? grads[1].contiguous() : at::Tensor();
    auto gR = torch::empty_like(R);
    auto gJ = torch::empty_like(jt);
    AT_DISPATCH_FLOATING_TYPES(R.scalar_type(), "smplcap_chain_backward", [&] {
      chain_backward<scalar_t>(R.data_ptr<scalar_t>(), jt.data_ptr<scalar_t>(), parents.data_ptr<int64_t>(),
                               GR.data_ptr<scalar_t>(), gPJ.defined() ? gPJ.data_ptr<scalar_t>() : nullptr,
                               gA.defined() ? gA.data_ptr<scalar_t>() : nullptr, gR.data_ptr<scalar_t>(),
                               gJ.data_ptr<scalar_t>(), B, J);
    });
    return {gR, gJ, at::Tensor()};
  }
};

}  // namespace

at::Tensor rodrigues(const at::Tensor& aa) {
  if (!aa.device().is_cpu()) return geometry::batch_rodrigues(aa);
  return RodriguesFunction::apply(aa);
}

std::tuple<at::Tensor, at::Tensor> rigid_transform(const at::Tensor& rot_mats, const at::Tensor& joints,
                                                   const std::vector<int64_t>& parents) {
  if (!rot_mats.device().is_cpu()) return batch_rigid_transform(rot_mats, joints, parents);
  const int64_t J = rot_mats.size(1);
  SMPLCAP_CHECK(static_cast<int64_t>(parents.size()) == J, ConfigError, "rigid_transform: ", J, " rotations but ",
                parents.size(), " parents");
  auto par = torch::tensor(parents, torch::kLong);
  auto out = ChainFunction::apply(rot_mats, joints.to(rot_mats.scalar_type()), par);
  return {out[0], out[1]};
}

}  // namespace smplcap::body::kernels
