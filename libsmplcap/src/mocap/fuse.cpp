// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/mocap/fuse.h"

#include <torch/types.h>

#include <cmath>

#include "smplcap/camera/crop.h"
#include "smplcap/camera/projection.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/mocap/motion.h"

namespace smplcap::mocap {

FuseResult fuse_results(const body::SMPL& model, const std::vector<io::CaptureResult>& inputs, const FuseOptions& o) {
  const int64_t K = static_cast<int64_t>(inputs.size());
  SMPLCAP_CHECK(K >= 2, ConfigError, "fuse: needs at least 2 results, got ", K);
  std::vector<io::CaptureResult> results;
  for (int64_t k = 0; k < K; ++k) {
    results.push_back(inputs[static_cast<size_t>(k)].to(torch::kDouble));
    results.back().validate(results.back().source.empty() ? smplcap::str("fuse: result ", k) : results.back().source);
    check_result_model(model, results.back(),
                       results.back().source.empty() ? smplcap::str("fuse: result ", k) : results.back().source);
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
  at::Tensor rel = torch::zeros({K, 3, 3}, torch::kDouble);
  if (o.extrinsics().defined()) {
    at::Tensor E = o.extrinsics().to(torch::kDouble);
    SMPLCAP_CHECK(E.dim() == 3 && E.size(0) == K && E.size(1) == 3 && E.size(2) == 3, ConfigError,
                  "fuse: extrinsics should be [K, 3, 3] world→camera rotations with K = ", K, ", got ", E.sizes());
    for (int64_t k = 0; k < K; ++k) rel[k] = torch::matmul(E[ref], E[k].t());
  } else {
    for (int64_t k = 0; k < K; ++k) rel[k] = geometry::relative_rotation(roots[static_cast<size_t>(ref)], roots[static_cast<size_t>(k)]);
  }
  at::Tensor w = torch::tensor(wv, torch::kDouble);
  std::vector<at::Tensor> roots_ref;
  for (int64_t k = 0; k < K; ++k) roots_ref.push_back(torch::matmul(rel[k], roots[static_cast<size_t>(k)]));
  at::Tensor root = geometry::rotation_average(torch::stack(roots_ref), w);            // [n, 3, 3]
  at::Tensor body = geometry::rotation_average(torch::stack(local), w);                // [n, 23, 3, 3]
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
  f.joints = out.joints.to(torch::kDouble);
  f.keypoints = out.keypoints.to(torch::kDouble);
  f.keypoints_2d = at::Tensor();
  if (f.crop_to_image.defined()) {
    // Project with the reference camera (Eq. 3, or HMR's reading as the result says) and map the
    // crop frame to image pixels.
    const at::Tensor xn = camera::weak_perspective_project(f.keypoints, f.cameras,
                                                           camera::projection_from_name(f.projection, "fuse: projection"));
    f.keypoints_2d = camera::crop_to_image_points(xn, f.crop_to_image);
  }
  FuseResult r;
  r.result = std::move(f);
  r.relative_rotations = rel;
  r.weights = wv;
  r.first_frame = lo;
  r.num_frames = n;
  return r;
}

}  // namespace smplcap::mocap
