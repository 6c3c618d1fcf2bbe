// SPDX-License-Identifier: BSD-3-Clause
// Training-pose sets from motion capture and the SMPL fit that makes them (data/motions.h).
#include "smplcap/data/motions.h"

#include <torch/torch.h>

#include <cmath>
#include <map>
#include <memory>

#include "smplcap/core/error.h"
#include "smplcap/core/progress.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/io/npy.h"

namespace smplcap::data {

namespace {

constexpr int64_t kPose = 72, kBetas = 10;

const io::NpyArray& need(const std::map<std::string, io::NpyArray>& z, const std::string& path, const std::string& key) {
  auto it = z.find(key);
  SMPLCAP_CHECK(it != z.end(), FormatError, path, ": no '", key, "' array (a pose set has poses, betas, clip, frame, ",
                "clips, kind, kinds, joint_index, joints, residual_mm)");
  return it->second;
}

at::Tensor numeric(const std::map<std::string, io::NpyArray>& z, const std::string& path, const std::string& key,
                   std::vector<int64_t> shape, c10::ScalarType dtype) {
  const auto& a = need(z, path, key);
  SMPLCAP_CHECK(!a.is_string(), FormatError, path, ": '", key, "' is a string array, expected numbers");
  at::Tensor t = a.tensor;
  bool ok = t.dim() == static_cast<int64_t>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || t.size(static_cast<int64_t>(i)) == shape[i];
  std::string want = "[";
  for (size_t i = 0; i < shape.size(); ++i) want += (i ? ", " : "") + (shape[i] < 0 ? std::string("N") : std::to_string(shape[i]));
  SMPLCAP_CHECK(ok, FormatError, path, ": '", key, "' has shape ", t.sizes(), ", expected ", want, "]");
  t = t.to(dtype);
  if (at::isFloatingType(dtype))
    SMPLCAP_CHECK(torch::isfinite(t).all().item<bool>(), FormatError, path, ": '", key, "' holds NaN or Inf");
  return t.contiguous();
}

std::vector<std::string> strings(const std::map<std::string, io::NpyArray>& z, const std::string& path,
                                 const std::string& key) {
  const auto& a = need(z, path, key);
  SMPLCAP_CHECK(a.is_string() && a.shape.size() == 1, FormatError, path, ": '", key, "' must be a 1-D string array");
  return a.strings;
}

void check_index(const at::Tensor& idx, size_t n, const std::string& path, const std::string& key, const std::string& of) {
  if (idx.numel() == 0) return;
  const int64_t lo = idx.min().item<int64_t>(), hi = idx.max().item<int64_t>();
  SMPLCAP_CHECK(lo >= 0 && hi < static_cast<int64_t>(n), ConfigError, path, ": '", key, "' indexes ", lo, "..", hi,
                " but '", of, "' has ", n, " entries");
}

// Checks the set's shapes and indices (both on read and before a write); `path` names it in errors.
void check_set(const PoseSet& s, const std::string& path) {
  const int64_t N = s.size();
  auto shape_is = [&](const at::Tensor& t, std::vector<int64_t> shape, const char* key) {
    SMPLCAP_CHECK(t.defined() && t.sizes() == at::IntArrayRef(shape), ConfigError, path, ": '", key, "' has shape ",
                  t.defined() ? smplcap::str(t.sizes()) : std::string("(none)"), ", expected ", at::IntArrayRef(shape));
  };
  SMPLCAP_CHECK(s.poses.defined() && s.poses.dim() == 2 && s.poses.size(1) == kPose, ConfigError, path,
                ": 'poses' must be [N, 72]");
  const int64_t M = s.joint_index.defined() ? s.joint_index.numel() : 0;
  shape_is(s.betas, {N, kBetas}, "betas");
  shape_is(s.clip, {N}, "clip");
  shape_is(s.frame, {N}, "frame");
  shape_is(s.kind, {N}, "kind");
  shape_is(s.joints, {N, M, 3}, "joints");
  shape_is(s.residual_mm, {N}, "residual_mm");
  check_index(s.clip, s.clips.size(), path, "clip", "clips");
  check_index(s.kind, s.kinds.size(), path, "kind", "kinds");
  if (M > 0)
    SMPLCAP_CHECK(s.joint_index.min().item<int64_t>() >= 0 && s.joint_index.max().item<int64_t>() < 24, ConfigError,
                  path, ": 'joint_index' must hold SMPL joints 0..23");
}

}  // namespace

PoseSet read_pose_set(const std::string& path) {
  const auto z = io::read_npz(path);
  PoseSet s;
  s.poses = numeric(z, path, "poses", {-1, kPose}, torch::kFloat);
  const int64_t N = s.poses.size(0);
  s.betas = numeric(z, path, "betas", {N, kBetas}, torch::kFloat);
  s.clip = numeric(z, path, "clip", {N}, torch::kLong);
  s.frame = numeric(z, path, "frame", {N}, torch::kLong);
  s.clips = strings(z, path, "clips");
  s.kind = numeric(z, path, "kind", {N}, torch::kLong);
  s.kinds = strings(z, path, "kinds");
  s.joint_index = numeric(z, path, "joint_index", {-1}, torch::kLong);
  s.joints = numeric(z, path, "joints", {N, s.joint_index.numel(), 3}, torch::kFloat);
  s.residual_mm = numeric(z, path, "residual_mm", {N}, torch::kFloat);
  try {
    check_set(s, path);
  } catch (const ConfigError& e) {
    throw FormatError(e.what());
  }
  return s;
}

void write_pose_set(const PoseSet& s, const std::string& path) {
  check_set(s, path);
  auto num = [](const at::Tensor& t, c10::ScalarType d) {
    io::NpyArray a;
    a.tensor = t.detach().to(torch::kCPU, d).contiguous();
    a.shape = a.tensor.sizes().vec();
    return a;
  };
  auto str = [](const std::vector<std::string>& v) {
    io::NpyArray a;
    a.strings = v;
    a.shape = {static_cast<int64_t>(v.size())};
    return a;
  };
  io::write_npz(path,
                std::map<std::string, io::NpyArray>{{"poses", num(s.poses, torch::kHalf)},
                                                    {"betas", num(s.betas, torch::kHalf)},
                                                    {"clip", num(s.clip, torch::kInt)},
                                                    {"frame", num(s.frame, torch::kInt)},
                                                    {"clips", str(s.clips)},
                                                    {"kind", num(s.kind, torch::kInt)},
                                                    {"kinds", str(s.kinds)},
                                                    {"joint_index", num(s.joint_index, torch::kInt)},
                                                    {"joints", num(s.joints, torch::kHalf)},
                                                    {"residual_mm", num(s.residual_mm, torch::kFloat)}},
                /*compress=*/true);
}

PoseFit fit_poses_to_joints(const body::SMPL& model, const at::Tensor& targets_in, const std::vector<int64_t>& smpl_joints,
                            const PoseFitOptions& o) {
  SMPLCAP_CHECK(targets_in.defined() && targets_in.dim() == 3 && targets_in.size(2) == 3 && targets_in.size(0) > 0,
                ConfigError, "fit_poses_to_joints: targets must be [N, M, 3] (metres), got ",
                targets_in.defined() ? smplcap::str(targets_in.sizes()) : std::string("none"));
  const int64_t N = targets_in.size(0), M = targets_in.size(1);
  SMPLCAP_CHECK(static_cast<int64_t>(smpl_joints.size()) == M, ConfigError, "fit_poses_to_joints: ", M,
                " target joints but ", smpl_joints.size(), " SMPL joint indices");
  for (int64_t j : smpl_joints)
    SMPLCAP_CHECK(j >= 0 && j < 24, ConfigError, "fit_poses_to_joints: SMPL joint index ", j, " outside 0..23");
  SMPLCAP_CHECK(torch::isfinite(targets_in).all().item<bool>(), ConfigError, "fit_poses_to_joints: targets hold NaN or Inf");
  SMPLCAP_CHECK(o.iterations() >= 0 && o.lr() > 0, ConfigError, "fit_poses_to_joints: iterations >= 0 and lr > 0");
  const auto dev = model.device();
  const auto dt = model.dtype();
  const at::Tensor targets = targets_in.to(dev, dt);
  const at::Tensor idx = torch::tensor(smpl_joints, torch::kLong).to(dev);

  // Start: the rest pose turned and moved onto the targets (Kabsch on the mapped joints), so Adam
  // never has to find which way the body faces.
  body::SMPLInput rest_in;
  rest_in.pose = torch::zeros({1, kPose}, torch::TensorOptions().device(dev).dtype(dt));
  const at::Tensor rest = model.forward_joints(rest_in).joints[0].index_select(0, idx);  // [M, 3]
  const at::Tensor rc = rest - rest.mean(0, true);
  const at::Tensor tc = targets - targets.mean(1, true);
  const at::Tensor H = torch::matmul(rc.t().unsqueeze(0), tc);  // [N, 3, 3] Σ r tᵀ
  const at::Tensor R0 = geometry::nearest_rotation(H.transpose(1, 2).to(torch::kDouble)).to(dt);  // t ≈ R r
  at::Tensor orient0 = geometry::rotation_matrix_to_axis_angle(R0);  // [N, 3]
  at::Tensor pose = torch::zeros({N, kPose}, targets.options());
  pose.narrow(1, 0, 3).copy_(orient0);
  pose.requires_grad_(true);
  at::Tensor transl = (targets.mean(1) - torch::matmul(R0, rest.mean(0).view({1, 3, 1})).squeeze(2)).detach().clone();
  transl.requires_grad_(true);
  at::Tensor betas = torch::zeros({1, kBetas}, targets.options()).requires_grad_(o.fit_betas());
  std::vector<at::Tensor> params = {pose, transl};
  if (o.fit_betas()) params.push_back(betas);
  torch::optim::Adam adam(params, torch::optim::AdamOptions(o.lr()));
  auto joints_of = [&](const at::Tensor& p, const at::Tensor& b, const at::Tensor& t) {
    body::SMPLInput in;
    in.pose = p;
    in.betas = b.expand({p.size(0), kBetas});
    in.transl = t;
    return model.forward_joints(in).joints.index_select(1, idx);
  };
  std::unique_ptr<Progress> progress;
  if (o.progress()) progress = std::make_unique<Progress>("fitting poses", o.iterations(), "step");
  for (int64_t it = 0; it < o.iterations(); ++it) {
    adam.zero_grad();
    const at::Tensor d = joints_of(pose, betas, transl) - targets;
    at::Tensor loss = d.pow(2).sum(2).mean() + o.pose_prior() * pose.narrow(1, 3, kPose - 3).pow(2).sum(1).mean();
    if (o.fit_betas()) loss = loss + o.betas_prior() * betas.pow(2).sum();
    loss.backward();
    adam.step();
    if (progress) progress->advance();
  }
  PoseFit f;
  torch::NoGradGuard ng;
  f.poses = pose.detach().to(torch::kCPU, torch::kFloat);
  f.betas = betas.detach()[0].to(torch::kCPU, torch::kFloat);
  f.transl = transl.detach().to(torch::kCPU, torch::kFloat);
  f.joints = joints_of(pose, betas, transl).to(torch::kCPU, torch::kFloat);
  f.residual_mm = (f.joints - targets_in.to(torch::kCPU, torch::kFloat)).norm(2, 2).mean(1) * 1000.0;
  return f;
}

}  // namespace smplcap::data
