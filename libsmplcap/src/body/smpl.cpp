// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/body/smpl.h"

#include <torch/types.h>

#include "body/kernels.h"
#include "body/smpl_impl.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/body/lbs.h"
#include "smplcap/core/allocator.h"
#include "smplcap/core/error.h"
#include "smplcap/core/sha256.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::body {
namespace {

std::shared_ptr<SMPL::Impl> build_impl(const ModelData& data, int64_t num_betas, c10::ScalarType dtype,
                                       c10::Device device) {
  SMPLCAP_CHECK(dtype == c10::kFloat || dtype == c10::kDouble, ConfigError,
                "SMPL: dtype must be float32 or float64, got ", dtype);
  data.validate();
  auto impl = std::make_shared<SMPL::Impl>();
  impl->dtype = dtype;
  impl->device = device;
  impl->source = data.source;
  const int64_t N = data.num_vertices(), J = data.num_joints();
  int64_t S = data.num_betas();
  if (num_betas > 0) {
    SMPLCAP_CHECK(num_betas <= S, ConfigError, data.source, ": num_betas = ", num_betas,
                  " but the file has only ", S, " shape directions (key 'shapedirs')");
    S = num_betas;
  }
  impl->N = N;
  impl->J = J;
  impl->S = S;
  impl->parents = data.parents();
  auto opt = torch::TensorOptions().dtype(torch::kDouble);
  // Precompute in float64, then convert once, so float32 models lose nothing in the rewrites.
  auto v_template = data.v_template.to(opt);
  auto shapedirs = data.shapedirs.to(opt).narrow(2, 0, S).contiguous();
  auto posedirs = data.posedirs.to(opt).reshape({N * 3, -1}).t().contiguous();  // [P, 3N]
  auto Jreg = data.J_regressor.to(opt);
  auto weights = data.weights.to(opt);
  auto conv = [&](const at::Tensor& t) { return t.to(device, dtype).contiguous(); };

  impl->v_template = conv(v_template);
  impl->shapedirs = conv(shapedirs);
  impl->posedirs = conv(posedirs);
  impl->J_regressor = conv(Jreg);
  impl->lbs_weights = conv(weights);
  impl->faces = data.faces.to(device, torch::kLong).contiguous();
  impl->v_flat = conv(v_template.reshape({-1}));
  auto shape_flat = shapedirs.reshape({N * 3, S}).t();  // [S, 3N]
  impl->blend_dirs = conv(torch::cat({shape_flat, posedirs}, 0));
  impl->J_template = conv(torch::matmul(Jreg, v_template));
  impl->J_shapedirs = conv(torch::einsum("jn,nks->sjk", {Jreg, shapedirs}).reshape({S, J * 3}));
  impl->height_y = conv(v_template.select(1, 1));
  impl->height_dirs = conv(shapedirs.select(1, 1).t());

  // Keypoints: the file's cocoplus regressor, or the documented fallback mapping.
  at::Tensor KJ = torch::zeros({kNumKeypoints, J}, opt);
  at::Tensor KVfull = torch::zeros({kNumKeypoints, N}, opt);
  if (data.has_cocoplus_regressor()) {
    KVfull = data.cocoplus_regressor.to(opt);
    impl->kp_from_file = true;
  } else {
    auto src = fallback_keypoint_sources(N);
    for (int k = 0; k < kNumKeypoints; ++k) {
      if (src[k].joint >= 0) {
        SMPLCAP_CHECK(src[k].joint < J, FormatError, data.source, ": the fallback keypoint map needs joint ",
                      src[k].joint, " but the model has ", J, " joints");
        KJ[k][src[k].joint] = 1.0;
      } else {
        KVfull[k][src[k].vertex] = 1.0;
      }
    }
  }
  auto support = (KVfull.abs().sum(0) > 0).nonzero().squeeze(1);  // [M]
  impl->kp_regressor = conv(KVfull);
  impl->KJ = conv(KJ);
  impl->KV = conv(KVfull.index_select(1, support));
  auto sub_shape = shapedirs.index_select(0, support).reshape({-1, S}).t();          // [S, 3M]
  auto sub_pose = posedirs.view({-1, N, 3}).index_select(1, support).reshape({posedirs.size(0), -1});
  impl->sub_blend_dirs = conv(torch::cat({sub_shape, sub_pose}, 0));
  impl->sub_v_flat = conv(v_template.index_select(0, support).reshape({-1}));
  impl->sub_weights = conv(weights.index_select(0, support));
  // A keypoint row's weights need not sum to one; translation then moves it by that sum.
  impl->kp_rowsum = conv(KVfull.sum(1) + KJ.sum(1));
  impl->kp_jrowsum = conv(KJ.sum(1));
  impl->skin_full = kernels::make_skin_weights(impl->lbs_weights);
  impl->skin_sub = kernels::make_skin_weights(impl->sub_weights);
  return impl;
}

int64_t batch_of(const at::Tensor& t, int64_t B, const char* name) {
  if (!t.defined()) return B;
  SMPLCAP_CHECK(t.dim() >= 1, ConfigError, "SMPL.forward: ", name, " must have a batch dimension, got ",
                t.sizes());
  int64_t b = t.size(0);
  SMPLCAP_CHECK(B < 0 || B == b, ConfigError, "SMPL.forward: ", name, " has batch size ", b,
                " but another input has ", B);
  return b;
}

// Local rotations [B, count, 3, 3] from axis-angle [B, 3*count] / [B, count, 3] or matrices.
at::Tensor to_rot_mats(const at::Tensor& t, int64_t B, int64_t count, const char* name) {
  if (t.dim() == 4 && t.size(1) == count && t.size(2) == 3 && t.size(3) == 3) return t;
  if (count == 1 && t.dim() == 3 && t.size(1) == 3 && t.size(2) == 3) return t.unsqueeze(1);
  if (t.dim() == 2 && t.size(1) == 3 * count) return kernels::rodrigues(t.reshape({B, count, 3}));
  if (t.dim() == 3 && t.size(1) == count && t.size(2) == 3) return kernels::rodrigues(t);
  throw ConfigError(smplcap::str("SMPL.forward: ", name, " must be axis-angle [B, ", 3 * count, "] or [B, ", count,
                        ", 3], or rotation matrices [B, ", count, ", 3, 3]; got ", t.sizes()));
}

}  // namespace

SMPL::SMPL(const std::string& path, int64_t num_betas, c10::ScalarType dtype, c10::Device device)
    : impl_(build_impl(load_model_data(path), num_betas, dtype, device)) {
  enable_caching_allocator_by_default();
}

SMPL::SMPL(const ModelData& data, int64_t num_betas, c10::ScalarType dtype, c10::Device device)
    : impl_(build_impl(data, num_betas, dtype, device)) {
  enable_caching_allocator_by_default();  // the fast path by default (core/allocator.h)
}

namespace {

// W [K, N] applied to every body's points X [B, N, 3] → [B, K, 3], as one GEMM over all bodies.
// For a dense regressor on the full mesh torch::matmul(W, X) would first broadcast W to a
// [B, K, N] copy (536 MB at batch 1024). The sparse sub-mesh path keeps torch::matmul: its
// batched kernel measured faster there than handing a small GEMM to OpenBLAS's threads, which
// keep spinning and slow the OpenMP loops that follow.
at::Tensor regress(const at::Tensor& W, const at::Tensor& X) {
  const int64_t B = X.size(0), M = X.size(1), K = W.size(0);
  auto cols = X.permute({1, 0, 2}).reshape({M, B * 3});  // a view when B == 1
  return torch::mm(W, cols).view({K, B, 3}).permute({1, 0, 2});
}

}  // namespace

SMPL::SMPL(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

SMPLOutput SMPL::forward(const SMPLInput& in, const SMPLOutputOptions& what) const {
  const Impl& m = *impl_;
  const int64_t J = m.J, S = m.S;
  int64_t B = -1;
  B = batch_of(in.betas, B, "betas");
  B = batch_of(in.body_pose, B, "body_pose");
  B = batch_of(in.global_orient, B, "global_orient");
  B = batch_of(in.transl, B, "transl");
  B = batch_of(in.pose, B, "pose");
  if (B < 0) B = 1;
  auto opt = torch::TensorOptions().dtype(m.dtype).device(m.device);
  auto cv = [&](const at::Tensor& t) { return t.to(m.device, m.dtype); };

  // Betas, zero-padded to S.
  at::Tensor betas;
  if (in.betas.defined()) {
    SMPLCAP_CHECK(in.betas.dim() == 2 && in.betas.size(1) <= S, ConfigError,
                  "SMPL.forward: betas must be [B, S'] with S' <= ", S, " (the model's shape directions), got ",
                  in.betas.sizes());
    betas = cv(in.betas);
    if (betas.size(1) < S) betas = torch::cat({betas, torch::zeros({B, S - betas.size(1)}, opt)}, 1);
  } else {
    betas = torch::zeros({B, S}, opt);
  }

  // Local rotations [B, J, 3, 3].
  at::Tensor rot_mats;
  if (in.pose.defined()) {
    SMPLCAP_CHECK(!in.body_pose.defined() && !in.global_orient.defined(), ConfigError,
                  "SMPL.forward: give either pose, or body_pose/global_orient, not both");
    rot_mats = to_rot_mats(cv(in.pose), B, J, "pose");
  } else {
    auto go = in.global_orient.defined() ? to_rot_mats(cv(in.global_orient), B, 1, "global_orient")
                                         : torch::eye(3, opt).expand({B, 1, 3, 3});
    auto bp = in.body_pose.defined() ? to_rot_mats(cv(in.body_pose), B, J - 1, "body_pose")
                                     : torch::eye(3, opt).expand({B, J - 1, 3, 3});
    rot_mats = torch::cat({go, bp}, 1);
  }

  // Rest joints of the shaped template: J_regressor·(T̄ + S·β) = J_template + (J_regressor·S)·β.
  auto J_rest = (m.J_template.view({1, J * 3}) + torch::matmul(betas, m.J_shapedirs)).view({B, J, 3});
  auto [posed_joints, A] = kernels::rigid_transform(rot_mats, J_rest, m.parents);

  SMPLOutput out;
  out.rot_mats = rot_mats;
  out.full_pose = rot_mats;
  out.betas = betas;
  out.joints = posed_joints;
  // Blend-shape coefficients [β | (R_k − I) for k ≥ 1] against the stacked directions.
  at::Tensor coeffs;
  if (what.vertices() || what.keypoints()) {
    auto pose_feature = kernels::pose_feature(rot_mats);  // [B, 9(J-1)]
    coeffs = torch::cat({betas, pose_feature}, 1);
  }
  at::Tensor t;
  if (in.transl.defined()) {
    SMPLCAP_CHECK(in.transl.dim() == 2 && in.transl.size(1) == 3 && in.transl.size(0) == B, ConfigError,
                  "SMPL.forward: transl must be [B, 3], got ", in.transl.sizes());
    t = cv(in.transl);
  }
  if (what.vertices()) {
    // v_posed is our own temporary: without autograd it is skinned in place, and the translation
    // is added inside the skinning loop, so the mesh costs one [B, N, 3] buffer instead of three.
    auto v_posed = kernels::blend(m.v_flat, coeffs, m.blend_dirs).view({B, m.N, 3});
    out.vertices = kernels::skin(v_posed, m.skin_full, A, t, /*in_place=*/true);
  }
  if (what.keypoints()) {
    if (out.vertices.defined() && m.KV.size(1) * 4 > m.N) {
      // Dense regressor: use the full mesh we already have (already translated).
      out.keypoints = regress(m.kp_regressor, out.vertices) + torch::matmul(m.KJ, posed_joints);
      if (t.defined()) out.keypoints = out.keypoints + m.kp_jrowsum.view({1, -1, 1}) * t.unsqueeze(1);
    } else {
      auto v_sub = kernels::blend(m.sub_v_flat, coeffs, m.sub_blend_dirs).view({B, -1, 3});
      auto skinned = kernels::skin(v_sub, m.skin_sub, A, {}, /*in_place=*/true);
      out.keypoints = torch::matmul(m.KV, skinned) + torch::matmul(m.KJ, posed_joints);
      if (t.defined()) out.keypoints = out.keypoints + m.kp_rowsum.view({1, -1, 1}) * t.unsqueeze(1);
    }
    out.keypoints = out.keypoints.contiguous();  // regress() gives a permuted view
  }
  if (t.defined()) {
    auto tu = t.unsqueeze(1);
    out.joints = out.joints + tu;
    if (what.transforms()) {
      auto pad = torch::cat({tu.unsqueeze(-1).expand({B, J, 3, 1}), torch::zeros({B, J, 1, 1}, opt)}, 2);
      A = A + torch::cat({torch::zeros({B, J, 4, 3}, opt), pad}, 3);
    }
  }
  if (what.transforms()) out.transforms = A;
  return out;
}

SMPLOutput SMPL::forward_joints(const SMPLInput& input) const {
  SMPLOutputOptions what;
  what.vertices(false);
  return forward(input, what);
}

at::Tensor SMPL::height(const at::Tensor& betas) const {
  const Impl& m = *impl_;
  SMPLCAP_CHECK(betas.dim() == 2 && betas.size(1) <= m.S, ConfigError,
                "SMPL.height: betas must be [B, S'] with S' <= ", m.S, ", got ", betas.sizes());
  auto b = betas.to(m.device, m.dtype);
  auto dirs = m.height_dirs.narrow(0, 0, b.size(1));
  // Eq. (7)/(16): vertical extent of the shaped template in the rest pose (SPEC.md decision).
  auto y = m.height_y.unsqueeze(0) + torch::matmul(b, dirs);  // [B, N]
  return std::get<0>(y.max(1)) - std::get<0>(y.min(1));
}

SMPL SMPL::to(c10::Device device, c10::ScalarType dtype) const {
  auto impl = std::make_shared<Impl>(*impl_);
  auto conv = [&](at::Tensor& t) {
    if (t.defined()) t = t.to(device, t.is_floating_point() ? dtype : t.scalar_type()).contiguous();
  };
  impl->dtype = dtype;
  impl->device = device;
  for (at::Tensor* t : {&impl->v_template, &impl->shapedirs, &impl->posedirs, &impl->J_regressor,
                        &impl->lbs_weights, &impl->faces, &impl->kp_regressor, &impl->blend_dirs, &impl->v_flat,
                        &impl->J_template, &impl->J_shapedirs, &impl->KJ, &impl->KV, &impl->sub_blend_dirs,
                        &impl->sub_v_flat, &impl->sub_weights, &impl->height_y, &impl->height_dirs, &impl->kp_rowsum, &impl->kp_jrowsum})
    conv(*t);
  impl->skin_full = kernels::make_skin_weights(impl->lbs_weights);
  impl->skin_sub = kernels::make_skin_weights(impl->sub_weights);
  return SMPL(std::shared_ptr<const Impl>(impl));
}

int64_t SMPL::num_vertices() const { return impl_->N; }
int64_t SMPL::num_joints() const { return impl_->J; }
int64_t SMPL::num_betas() const { return impl_->S; }
c10::ScalarType SMPL::dtype() const { return impl_->dtype; }
c10::Device SMPL::device() const { return impl_->device; }
const std::vector<int64_t>& SMPL::parents() const { return impl_->parents; }
at::Tensor SMPL::v_template() const { return impl_->v_template; }
at::Tensor SMPL::shapedirs() const { return impl_->shapedirs; }
at::Tensor SMPL::posedirs() const { return impl_->posedirs; }
at::Tensor SMPL::J_regressor() const { return impl_->J_regressor; }
at::Tensor SMPL::lbs_weights() const { return impl_->lbs_weights; }
at::Tensor SMPL::faces() const { return impl_->faces; }
at::Tensor SMPL::keypoint_regressor() const { return impl_->kp_regressor; }
bool SMPL::has_keypoint_regressor_from_file() const { return impl_->kp_from_file; }
const std::string& SMPL::source() const { return impl_->source; }

const std::string& SMPL::hash() const {
  const Impl& m = *impl_;
  std::call_once(m.hash_cache->once, [&m]() {
    Sha256 h;
    auto add = [&h](const at::Tensor& t, c10::ScalarType type) {
      const at::Tensor c = t.detach().to(torch::kCPU, type).contiguous();
      h.update(c.data_ptr(), size_t(c.numel()) * c.element_size());
    };
    add(m.v_template, torch::kFloat);
    add(m.shapedirs.narrow(2, 0, std::min<int64_t>(m.S, kHashedBetas)), torch::kFloat);
    add(m.posedirs, torch::kFloat);
    add(m.J_regressor, torch::kFloat);
    add(m.lbs_weights, torch::kFloat);
    add(m.faces, torch::kLong);
    add(torch::tensor(m.parents, torch::kLong), torch::kLong);
    add(m.kp_regressor, torch::kFloat);
    m.hash_cache->hex = h.hex();
  });
  return m.hash_cache->hex;
}

}  // namespace smplcap::body
