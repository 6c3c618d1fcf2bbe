// SPDX-License-Identifier: BSD-3-Clause
// Fused linear blend skinning as one autograd Function: v_i = Σ_k w_ik A_k · [v_posed_i; 1].
// The reference computation (lbs.cpp) materialises T = W·A, a [B, N, 4, 4] tensor (350 MB at
// batch 1024); here each vertex's 3×4 blend is formed in registers from its nonzero weights only
// (SMPL rows have a handful of nonzeros), so memory traffic is just v_posed in and v out.
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/types.h>

#include "body/kernels.h"
#include "smplcap/core/error.h"

namespace smplcap::body::kernels {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Weights in CSR form: for vertex i, joints idx[ptr[i]..ptr[i+1]) with values val[...].
struct Csr {
  at::Tensor ptr, idx, val;  // int64 [M+1], int64 [nnz], dtype [nnz]
};

Csr to_csr(const at::Tensor& weights) {
  auto w = weights.to(torch::kCPU).contiguous();
  auto nz = w.ne(0);
  auto counts = nz.sum(1);
  auto ptr = torch::zeros({w.size(0) + 1}, torch::kLong);
  ptr.narrow(0, 1, w.size(0)).copy_(counts.cumsum(0));
  auto where = nz.nonzero();  // [nnz, 2] row-major order
  Csr c;
  c.ptr = ptr;
  c.idx = where.select(1, 1).contiguous();
  c.val = w.index({where.select(1, 0), where.select(1, 1)}).contiguous();
  return c;
}

// Vertex i's blended transform: the top three rows of Σ_p w_p · A[idx_p] (the sparse skinning
// weights of row i, CSR `ptr`/`idx`/`val`), row-major into t[12].
template <typename T>
inline void blend_transform(const int64_t* ptr, const int64_t* idx, const T* val, const T* Ab, int64_t i, T* t) {
  for (int r = 0; r < 12; ++r) t[r] = T(0);
  for (int64_t p = ptr[i]; p < ptr[i + 1]; ++p) {
    const T w = val[p];
    const T* a = Ab + idx[p] * 16;
    for (int r = 0; r < 12; ++r) t[r] += w * a[r];
  }
}

template <typename T>
void skin_forward(const T* vp, const int64_t* ptr, const int64_t* idx, const T* val, const T* A, const T* transl,
                  T* out, int64_t B, int64_t M, int64_t J) {
  // Parallel over (batch, vertex block) so batch 1 uses every core too. `out` may alias `vp`
  // (in-place skinning when no gradient is needed): each vertex is read before it is written.
  const int64_t block = 512;
  const int64_t nblk = (M + block - 1) / block;
  at::parallel_for(0, B * nblk, 1, [&](int64_t begin, int64_t end) {
    for (int64_t task = begin; task < end; ++task) {
      const int64_t b = task / nblk, i0 = (task % nblk) * block, i1 = std::min(M, i0 + block);
      const T* Ab = A + b * J * 16;
      const T tx = transl ? transl[3 * b] : T(0), ty = transl ? transl[3 * b + 1] : T(0),
              tz = transl ? transl[3 * b + 2] : T(0);
      for (int64_t i = i0; i < i1; ++i) {
        T t[12];
        blend_transform(ptr, idx, val, Ab, i, t);
        const T* v = vp + (b * M + i) * 3;
        const T v0 = v[0], v1 = v[1], v2 = v[2];
        T* o = out + (b * M + i) * 3;
        o[0] = t[0] * v0 + t[1] * v1 + t[2] * v2 + t[3] + tx;
        o[1] = t[4] * v0 + t[5] * v1 + t[6] * v2 + t[7] + ty;
        o[2] = t[8] * v0 + t[9] * v1 + t[10] * v2 + t[11] + tz;
      }
    }
  });
}

template <typename T>
void skin_backward(const T* vp, const int64_t* ptr, const int64_t* idx, const T* val, const T* A, const T* g,
                   T* g_vp, T* g_A, int64_t B, int64_t M, int64_t J) {
  const int64_t block = 512;
  const int64_t nblk = (M + block - 1) / block;
  // Each task accumulates dA for its batch element into its own buffer; buffers are summed after,
  // so there is no race and the result does not depend on the thread count.
  std::vector<T> partial(static_cast<size_t>(B * nblk * J * 12), T(0));
  at::parallel_for(0, B * nblk, 1, [&](int64_t begin, int64_t end) {
    for (int64_t task = begin; task < end; ++task) {
      const int64_t b = task / nblk, i0 = (task % nblk) * block, i1 = std::min(M, i0 + block);
      const T* Ab = A + b * J * 16;
      T* dA = partial.data() + task * J * 12;
      for (int64_t i = i0; i < i1; ++i) {
        T t[12];
        blend_transform(ptr, idx, val, Ab, i, t);
        const T* v = vp + (b * M + i) * 3;
        const T* gi = g + (b * M + i) * 3;
        if (g_vp) {
          T* gv = g_vp + (b * M + i) * 3;
          for (int c = 0; c < 3; ++c) gv[c] = t[c] * gi[0] + t[4 + c] * gi[1] + t[8 + c] * gi[2];
        }
        if (g_A) {
          // dT = g ⊗ [v; 1]; dA_k += w_ik dT.
          T dT[12];
          for (int r = 0; r < 3; ++r) {
            dT[4 * r] = gi[r] * v[0];
            dT[4 * r + 1] = gi[r] * v[1];
            dT[4 * r + 2] = gi[r] * v[2];
            dT[4 * r + 3] = gi[r];
          }
          for (int64_t p = ptr[i]; p < ptr[i + 1]; ++p) {
            const T w = val[p];
            T* d = dA + idx[p] * 12;
            for (int r = 0; r < 12; ++r) d[r] += w * dT[r];
          }
        }
      }
    }
  });
  if (g_A) {
    for (int64_t b = 0; b < B; ++b) {
      T* out = g_A + b * J * 16;
      for (int64_t blk = 0; blk < nblk; ++blk) {
        const T* d = partial.data() + (b * nblk + blk) * J * 12;
        for (int64_t k = 0; k < J; ++k)
          for (int r = 0; r < 12; ++r) out[k * 16 + r] += d[k * 12 + r];
      }
    }
  }
}

void run_forward(const at::Tensor& vp, const at::Tensor& A, const at::Tensor& transl, const at::Tensor& ptr,
                 const at::Tensor& idx, const at::Tensor& val, at::Tensor& out) {
  const int64_t B = vp.size(0), M = vp.size(1), J = A.size(1);
  AT_DISPATCH_FLOATING_TYPES(vp.scalar_type(), "smplcap_skin_forward", [&] {
    skin_forward<scalar_t>(vp.data_ptr<scalar_t>(), ptr.data_ptr<int64_t>(), idx.data_ptr<int64_t>(),
                           val.data_ptr<scalar_t>(), A.data_ptr<scalar_t>(),
                           transl.defined() ? transl.data_ptr<scalar_t>() : nullptr, out.data_ptr<scalar_t>(), B,
                           M, J);
  });
}

class SkinFunction : public torch::autograd::Function<SkinFunction> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& v_posed, const at::Tensor& A,
                            const at::Tensor& transl, const at::Tensor& ptr, const at::Tensor& idx,
                            const at::Tensor& val) {
    auto vp = v_posed.contiguous();
    auto Ac = A.contiguous();
    auto tc = transl.defined() ? transl.contiguous() : transl;
    const int64_t B = vp.size(0), M = vp.size(1), J = Ac.size(1);
    auto out = torch::empty({B, M, 3}, vp.options());
    run_forward(vp, Ac, tc, ptr, idx, val, out);
    ctx->save_for_backward({vp, Ac, ptr, idx, val});
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    auto saved = ctx->get_saved_variables();
    auto vp = saved[0], A = saved[1], ptr = saved[2], idx = saved[3], val = saved[4];
    auto g = grads[0].contiguous();
    const int64_t B = vp.size(0), M = vp.size(1), J = A.size(1);
    const bool need_vp = ctx->needs_input_grad(0), need_A = ctx->needs_input_grad(1);
    at::Tensor g_vp, g_A;
    if (need_vp) g_vp = torch::empty_like(vp);
    if (need_A) g_A = torch::zeros_like(A);
    AT_DISPATCH_FLOATING_TYPES(vp.scalar_type(), "smplcap_skin_backward", [&] {
      skin_backward<scalar_t>(vp.data_ptr<scalar_t>(), ptr.data_ptr<int64_t>(), idx.data_ptr<int64_t>(),
                              val.data_ptr<scalar_t>(), A.data_ptr<scalar_t>(), g.data_ptr<scalar_t>(),
                              need_vp ? g_vp.data_ptr<scalar_t>() : nullptr,
                              need_A ? g_A.data_ptr<scalar_t>() : nullptr, B, M, J);
    });
    at::Tensor g_t;
    if (ctx->needs_input_grad(2)) g_t = g.sum(1);
    return {g_vp, g_A, g_t, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

SkinWeights make_skin_weights(const at::Tensor& weights) {
  auto c = to_csr(weights);
  SkinWeights s;
  s.dense = weights;
  s.ptr = c.ptr;
  s.idx = c.idx;
  s.val = c.val.to(weights.scalar_type());
  return s;
}

at::Tensor skin(const at::Tensor& v_posed, const SkinWeights& w, const at::Tensor& A, const at::Tensor& transl,
                bool in_place) {
  SMPLCAP_CHECK(v_posed.dim() == 3 && v_posed.size(2) == 3 && A.dim() == 4 && A.size(0) == v_posed.size(0),
                ConfigError, "skin: expected v_posed [B, M, 3] and A [B, J, 4, 4], got ", v_posed.sizes(), " and ",
                A.sizes());
  SMPLCAP_CHECK(!transl.defined() || (transl.dim() == 2 && transl.size(0) == v_posed.size(0) && transl.size(1) == 3),
                ConfigError, "skin: expected transl [B, 3], got ", transl.sizes());
  if (!v_posed.device().is_cpu() || !A.device().is_cpu()) {
    // Other devices: the reference formulation in tensor ops (same values).
    const int64_t B = v_posed.size(0), M = v_posed.size(1), J = A.size(1);
    auto T = torch::matmul(w.dense, A.reshape({B, J, 16}).narrow(2, 0, 12)).view({B, M, 3, 4});
    auto v = (T.narrow(-1, 0, 3) * v_posed.unsqueeze(-2)).sum(-1) + T.select(-1, 3);
    return transl.defined() ? v + transl.unsqueeze(1) : v;
  }
  const auto st = v_posed.scalar_type();
  auto val = w.val.scalar_type() == st ? w.val : w.val.to(st);
  auto Ac = A.to(st);
  auto t = transl.defined() ? transl.to(st) : transl;
  const bool needs_grad = torch::GradMode::is_enabled() &&
                          (v_posed.requires_grad() || Ac.requires_grad() || (t.defined() && t.requires_grad()));
  if (in_place && !needs_grad && v_posed.is_contiguous()) {
    // No autograd: overwrite v_posed (a temporary of the caller) instead of faulting in a second
    // [B, M, 3] buffer; at batch 1024 that buffer is 85 MB.
    at::Tensor out = v_posed;
    run_forward(v_posed, Ac.contiguous(), t.defined() ? t.contiguous() : t, w.ptr, w.idx, val, out);
    return out;
  }
  // autograd Functions take no undefined inputs: a zero translation adds exactly nothing.
  if (!t.defined()) t = torch::zeros({v_posed.size(0), 3}, v_posed.options());
  return SkinFunction::apply(v_posed, Ac, t, w.ptr, w.idx, val);
}

}  // namespace smplcap::body::kernels
