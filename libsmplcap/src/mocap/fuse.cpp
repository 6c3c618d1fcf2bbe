// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/mocap/fuse.h"

#include <torch/types.h>

#include <cmath>

#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::mocap {

namespace {
const auto f64 = torch::kDouble;

// Nearest rotation to M [..., 3, 3] in the Frobenius norm: U·diag(1, 1, det(UVᵀ))·Vᵀ.
at::Tensor project_so3(const at::Tensor& M) {
  auto [U, S, Vh] = torch::linalg_svd(M, false);
  at::Tensor d = torch::linalg_det(torch::matmul(U, Vh));
  at::Tensor D = torch::ones_like(S);
  D.select(-1, 2).copy_(d);
  return torch::matmul(U * D.unsqueeze(-2), Vh);
}
}  // namespace

at::Tensor rotation_average(const at::Tensor& rotations, const at::Tensor& weights) {
  SMPLCAP_CHECK(rotations.dim() >= 3 && rotations.size(-1) == 3 && rotations.size(-2) == 3, ConfigError,
                "rotation_average: rotations should be [K, ..., 3, 3], got ", rotations.sizes());
  SMPLCAP_CHECK(weights.dim() == 1 && weights.size(0) == rotations.size(0), ConfigError,
                "rotation_average: weights should be [K] with K = ", rotations.size(0), ", got ", weights.sizes());
  at::Tensor w = weights.to(f64);
  SMPLCAP_CHECK((w >= 0).all().item<bool>() && w.sum().item<double>() > 0, ConfigError,
                "rotation_average: weights must be non-negative and not all zero");
  w = w / w.sum();
  std::vector<int64_t> shape(static_cast<size_t>(rotations.dim()), 1);
  shape[0] = w.size(0);
  at::Tensor M = (rotations.to(f64) * w.view(shape)).sum(0);
  return project_so3(M);
}

at::Tensor relative_rotation(const at::Tensor& a, const at::Tensor& b) {
  SMPLCAP_CHECK(a.dim() == 3 && a.sizes() == b.sizes() && a.size(1) == 3 && a.size(2) == 3, ConfigError,
                "relative_rotation: a and b should both be [T, 3, 3], got ", a.sizes(), " and ", b.sizes());
  // Σ‖R B − A‖² = const − 2 tr(Rᵀ Σ A Bᵀ): R = proj(Σ A_t B_tᵀ).
  return project_so3(torch::matmul(a.to(f64), b.to(f64).transpose(1, 2)).sum(0));
}

io::CaptureResult fuse_results(const body::SMPL& model, const std::vector<io::CaptureResult>& inputs,
                               const FuseOptions& o, FuseReport* report) {
  const int64_t K = static_cast<int64_t>(inputs.size());
  SMPLCAP_CHECK(K >= 2, ConfigError, "fuse: needs at least 2 results, got ", K);
  std::vector<io::CaptureResult> results;
  for (int64_t k = 0; k < K; ++k) {
    results.push_back(inputs[static_cast<size_t>(k)].to(f64));
    results.back().validate(results.back().source.empty() ? smplcap::str("fuse: result ", k) : results.back().source);
  }
  std::vector<double> wv = o.weights().empty() ? std::vector<double>(static_cast<size_t>(K), 1.0) : o.weights();
  SMPLCAP_CHECK(static_cast<int64_t>(wv.size()) == K, ConfigError, "fuse: ", wv.size(), " weights for ", K, " results");
  double wsum = 0;
  for (double x : wv) {
    SMPLCAP_CHECK(std::isfinite(x) && x >= 0, ConfigError, "fuse: weights must be finite and non-negative, got ", x);
    wsum += x;
  }
  SMPLCAP_CHECK(wsum > 0, ConfigError, "fuse: the weights sum to zero");
  for (double& x : wv) x /= wsum;
  const int64_t ref = o.reference();
  SMPLCAP_CHECK(ref >= 0 && ref < K, ConfigError, "fuse: reference ", ref, " out of range [0, ", K, ")");
  std::vector<int64_t> off = o.frame_offsets().empty() ? std::vector<int64_t>(static_cast<size_t>(K), 0) : o.frame_offsets();
  SMPLCAP_CHECK(static_cast<int64_t>(off.size()) == K, ConfigError, "fuse: ", off.size(), " frame offsets for ", K,
                " results");
  // Reference frames t with 0 ≤ t + off_k < N_k for all k.
  int64_t lo = 0, hi = std::numeric_limits<int64_t>::max();
  for (int64_t k = 0; k < K; ++k) {
    const int64_t d = off[static_cast<size_t>(k)] - off[static_cast<size_t>(ref)];
    lo = std::max(lo, -d);
    hi = std::min(hi, results[static_cast<size_t>(k)].num_frames() - d);
  }
  hi = std::min(hi, results[static_cast<size_t>(ref)].num_frames());
  SMPLCAP_CHECK(hi > lo, ConfigError, "fuse: the results share no frames with these frame offsets");
  const int64_t n = hi - lo;
  // Results of different lengths (or offsets) are fused over the frames they share only: say so.
  bool partial = false;
  for (const auto& r : results) partial = partial || r.num_frames() != n;
  if (partial) {
    std::string counts;
    for (int64_t k = 0; k < K; ++k) {
      const auto& r = results[static_cast<size_t>(k)];
      counts += smplcap::str(k ? ", " : "", r.source.empty() ? smplcap::str("result ", k) : r.source, ": ",
                             r.num_frames());
    }
    bool differ = false;
    for (const auto& r : results) differ = differ || r.num_frames() != results[0].num_frames();
    if (differ)
      log_warning("fuse: the results have different frame counts (", counts, "); fusing only the ", n,
                  " frames they share (reference frames ", lo, "..", hi - 1, ")");
    else
      log_warning("fuse: with these frame offsets the results (", counts, ") share ", n,
                  " frames; fusing only those (reference frames ", lo, "..", hi - 1, ")");
  }
  auto slice = [&](int64_t k, const at::Tensor& t) {
    const int64_t d = off[static_cast<size_t>(k)] - off[static_cast<size_t>(ref)];
    return t.size(0) == 1 ? t.expand({n, t.size(1)}) : t.narrow(0, lo + d, n);
  };
  std::vector<at::Tensor> local, roots, betas;
  for (int64_t k = 0; k < K; ++k) {
    const auto& r = results[static_cast<size_t>(k)];
    at::Tensor R = geometry::batch_rodrigues(slice(k, r.poses).reshape({n, 24, 3}));
    roots.push_back(R.select(1, 0));
    local.push_back(R.narrow(1, 1, 23));
    betas.push_back(slice(k, r.betas));
  }
  at::Tensor rel = torch::zeros({K, 3, 3}, f64);
  if (o.extrinsics().defined()) {
    at::Tensor E = o.extrinsics().to(f64);
    SMPLCAP_CHECK(E.dim() == 3 && E.size(0) == K && E.size(1) == 3 && E.size(2) == 3, ConfigError,
                  "fuse: extrinsics should be [K, 3, 3] world→camera rotations with K = ", K, ", got ", E.sizes());
    for (int64_t k = 0; k < K; ++k) rel[k] = torch::matmul(E[ref], E[k].t());
  } else {
    for (int64_t k = 0; k < K; ++k) rel[k] = relative_rotation(roots[static_cast<size_t>(ref)], roots[static_cast<size_t>(k)]);
  }
  at::Tensor w = torch::tensor(wv, f64);
  std::vector<at::Tensor> roots_ref;
  for (int64_t k = 0; k < K; ++k) roots_ref.push_back(torch::matmul(rel[k], roots[static_cast<size_t>(k)]));
  at::Tensor root = rotation_average(torch::stack(roots_ref), w);            // [n, 3, 3]
  at::Tensor body = rotation_average(torch::stack(local), w);                // [n, 23, 3, 3]
  at::Tensor all = torch::cat({root.unsqueeze(1), body}, 1);                 // [n, 24, 3, 3]
  at::Tensor poses = geometry::rotation_matrix_to_axis_angle(all).reshape({n, 72});
  at::Tensor beta = (torch::stack(betas) * w.view({K, 1, 1})).sum(0);

  // Everything of the reference over the fused frames, then the fused fit (theta from it).
  io::CaptureResult f = results[static_cast<size_t>(ref)].slice_frames(lo, n);
  f.source.clear();
  f.poses = poses;
  f.betas = beta;
  f.theta = at::Tensor();
  f.derive_parameters();
  body::SMPLInput in;
  in.pose = poses.to(model.dtype());
  in.betas = beta.to(model.dtype());
  body::SMPLOutput out = model.forward_joints(in);
  f.joints = out.joints.to(f64);
  f.keypoints = out.keypoints.to(f64);
  f.keypoints_2d = at::Tensor();
  if (f.crop_to_image.defined()) {
    // Project with the reference camera (Eq. 3) and the crop → image map.
    at::Tensor s = f.cameras.select(1, 0).view({n, 1, 1}), t = f.cameras.narrow(1, 1, 2).unsqueeze(1);
    if (f.projection == "hmr") t = t * s;
    at::Tensor xn = s * f.keypoints.narrow(2, 0, 2) + t;
    f.keypoints_2d = torch::matmul(xn, f.crop_to_image.narrow(2, 0, 2).transpose(1, 2)) +
                     f.crop_to_image.select(2, 2).unsqueeze(1);
  }
  if (report) {
    report->relative_rotations = rel;
    report->weights = wv;
    report->first_frame = lo;
    report->num_frames = n;
  }
  return f;
}

}  // namespace smplcap::mocap
