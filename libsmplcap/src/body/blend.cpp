// SPDX-License-Identifier: BSD-3-Clause
// Blend shapes for small batches: base + coeffs·dirs with dirs [K, D] streamed once. For one body
// this is a matrix-vector product that OpenBLAS runs at about 10 GFLOP/s here (48 µs for the
// 217 × 1095 keypoint sub-mesh); a column-sliced loop keeps each output slice in L2, skips zero
// coefficients (rest-pose joints) and splits the columns over the cores.
#include <ATen/Parallel.h>
#include <torch/types.h>

#include <algorithm>

#include "body/kernels.h"

namespace smplcap::body::kernels {
namespace {

// Columns per task: one contiguous slice per thread, so every row of dirs is read as a few long
// streams (the hardware prefetcher's case) and each thread's output slice stays in L2.
int64_t block_for(int64_t D) {
  const int64_t threads = std::max<int64_t>(1, at::get_num_threads());
  const int64_t per = (D + threads - 1) / threads;
  return std::max<int64_t>(256, (per + 63) / 64 * 64);
}

// One column block for every body: out[b, n0:n0+len] = base + Σ_k c[b, k] · dirs[k, n0:n0+len].
// Cloned for AVX-512 / AVX2 so the inner loop vectorises wherever the CPU allows, with a portable
// default (the library is built without -march flags).
#define SMPLCAP_BLEND_BLOCK(T, NAME)                                                                       \
  __attribute__((target_clones("avx512f", "avx2", "default"))) void NAME(                                  \
      const T* __restrict base, const T* __restrict c, const T* __restrict dirs, T* __restrict out,        \
      int64_t B, int64_t K, int64_t D, int64_t n0, int64_t len) {                                          \
    for (int64_t b = 0; b < B; ++b) std::copy(base + n0, base + n0 + len, out + b * D + n0);               \
    for (int64_t k = 0; k < K; ++k) {                                                                      \
      const T* __restrict d = dirs + k * D + n0;                                                           \
      for (int64_t b = 0; b < B; ++b) {                                                                    \
        const T ck = c[b * K + k];                                                                         \
        if (ck == T(0)) continue;                                                                          \
        T* __restrict o = out + b * D + n0;                                                                \
        for (int64_t j = 0; j < len; ++j) o[j] += ck * d[j];                                               \
      }                                                                                                    \
    }                                                                                                      \
  }
SMPLCAP_BLEND_BLOCK(float, blend_block_f32)
SMPLCAP_BLEND_BLOCK(double, blend_block_f64)
#undef SMPLCAP_BLEND_BLOCK

template <typename T>
void blend_small(const T* base, const T* c, const T* dirs, T* out, int64_t B, int64_t K, int64_t D) {
  const int64_t block = block_for(D);
  const int64_t nblk = (D + block - 1) / block;
  at::parallel_for(0, nblk, 1, [&](int64_t begin, int64_t end) {
    for (int64_t blk = begin; blk < end; ++blk) {
      const int64_t n0 = blk * block, len = std::min(block, D - n0);
      if constexpr (std::is_same_v<T, float>)
        blend_block_f32(base, c, dirs, out, B, K, D, n0, len);
      else
        blend_block_f64(base, c, dirs, out, B, K, D, n0, len);
    }
  });
}

}  // namespace

at::Tensor blend(const at::Tensor& base, const at::Tensor& coeffs, const at::Tensor& dirs) {
  const int64_t B = coeffs.size(0), K = coeffs.size(1), D = dirs.size(1);
  const bool needs_grad = torch::GradMode::is_enabled() && (coeffs.requires_grad() || dirs.requires_grad() ||
                                                           base.requires_grad());
  const auto st = coeffs.scalar_type();
  // Above a few bodies the GEMM's register blocking wins, and when dirs outgrows the caches
  // (the full mesh: 18 MB) OpenBLAS's streaming GEMV is as fast as memory allows (measured:
  // 0.62 ms against 0.78 ms for this loop); the fused loop is for B ≤ 4 and cache-sized dirs.
  const bool cache_sized = K * D * static_cast<int64_t>(dirs.element_size()) <= (int64_t(4) << 20);
  if (needs_grad || B > 4 || !cache_sized || !coeffs.device().is_cpu() || !dirs.device().is_cpu() || dirs.scalar_type() != st ||
      base.scalar_type() != st || (st != torch::kFloat && st != torch::kDouble))
    return torch::addmm(base.reshape({1, D}), coeffs, dirs);
  auto c = coeffs.contiguous(), d = dirs.contiguous(), v = base.reshape({D}).contiguous();
  auto out = torch::empty({B, D}, coeffs.options());
  if (st == torch::kFloat)
    blend_small<float>(v.data_ptr<float>(), c.data_ptr<float>(), d.data_ptr<float>(), out.data_ptr<float>(), B, K,
                       D);
  else
    blend_small<double>(v.data_ptr<double>(), c.data_ptr<double>(), d.data_ptr<double>(), out.data_ptr<double>(), B,
                        K, D);
  return out;
}

}  // namespace smplcap::body::kernels
