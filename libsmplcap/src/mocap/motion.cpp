// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/mocap/motion.h"

#include <torch/types.h>

#include <cmath>
#include <filesystem>

#include "smplcap/body/joint_sets.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/eval/metrics.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::mocap {

namespace {
// A leg is straight when its knee's interior angle (hip, knee, ankle) is above this (the standing test).
constexpr double kStraightLegDeg = 165.0;

// Rotation of the model (camera-aligned, y down) frame into the world frame (y up): 180° about x.
at::Tensor flip() { return torch::diag(torch::tensor({1.0, -1.0, -1.0}, torch::kDouble)); }

at::Tensor rodrigues(const at::Tensor& aa) { return geometry::batch_rodrigues(aa.to(torch::kDouble)); }
}  // namespace

body::SMPL load_result_model(const io::CaptureResult& r, const std::string& path) {
  std::string p = path.empty() ? r.model : path;
  const std::string what = r.source.empty() ? std::string("capture result") : r.source;
  if (p.empty()) {
    log_warning(what, ": no body model given or named by the result: using the synthetic model");
    p = "synthetic";
  }
  if (path.empty() && !body::is_synthetic_model_name(p) && !std::filesystem::exists(p))
    throw IoError(smplcap::str(what, ": the result's body model ", p, " (SHA-256 ",
                               r.model_hash.empty() ? std::string("not recorded") : r.model_hash,
                               ") is not there; pass the model file (CLI --model, Python body=)"));
  body::SMPL model = body::load_body_model(p, 10, torch::kDouble);
  check_result_model(model, r, what);
  return model;
}

void check_result_model(const body::SMPL& model, const io::CaptureResult& r, const std::string& what) {
  if (r.model_hash.empty() || r.model_hash == model.hash()) return;
  auto name = [](const std::string& m) { return m.empty() ? std::string("(a model built in memory)") : m; };
  throw ConfigError(smplcap::str(what, ": the result was captured with the body model ", name(r.model), " (SHA-256 ",
                                 r.model_hash, ") but is being used with ", name(model.source()), " (SHA-256 ",
                                 model.hash(), "); its betas and poses only describe a body on its own model. Pass "
                                 "the capture's model (CLI --model, Python body=)"));
}

double unit_scale(const std::string& unit) {
  if (unit == "cm") return 0.01;
  if (unit == "m") return 1.0;
  if (unit == "mm") return 0.001;
  throw ConfigError(smplcap::str("unit should be \"cm\", \"m\" or \"mm\", got \"", unit, "\""));
}

WorldMotion world_motion(const body::SMPL& model, const io::CaptureResult& result, const RootMotionOptions& o) {
  const io::CaptureResult r = result.to(torch::kDouble);
  r.validate(r.source.empty() ? "capture result" : r.source);
  check_result_model(model, r, r.source.empty() ? "capture result" : r.source);
  const int64_t n = r.num_frames();
  WorldMotion w;
  w.fps = r.frame_rate();
  w.metric = std::isfinite(r.height);
  const double W = static_cast<double>(r.image_width), H = static_cast<double>(r.image_height);
  w.focal = o.focal() > 0 ? o.focal() : std::max(W, H);
  if (w.focal <= 0) w.focal = 1000;  // no image size: any focal gives the same motion up to scale
  // Crop → image affine map; without it, the crop is taken as the whole image's square.
  at::Tensor A;
  if (r.crop_to_image.defined()) {
    A = r.crop_to_image;
  } else {
    // No image size: any scale gives the same motion up to scale.
    A = (W > 0 && H > 0 ? camera::whole_image_crop_to_image(r.image_width, r.image_height)
                        : torch::tensor({1.0, 0.0, 0.0, 0.0, 1.0, 0.0}, torch::kDouble).view({2, 3}))
            .view({1, 2, 3})
            .expand({n, 2, 3});
  }
  at::Tensor s = r.cameras.select(1, 0);
  at::Tensor t = r.cameras.narrow(1, 1, 2);
  if (r.projection == "hmr") t = t * s.unsqueeze(1);  // x̂ = s·(Π X + t) = s·Π X + s·t
  SMPLCAP_CHECK((s > 0).all().item<bool>(), FormatError, r.source, ": 'cameras' scale s must be positive");
  at::Tensor A2 = A.narrow(2, 0, 2);
  at::Tensor a = torch::linalg_det(A2).abs().sqrt();                         // px per crop unit
  at::Tensor p0 = torch::matmul(A2, t.unsqueeze(2)).squeeze(2) + A.select(2, 2);  // [n, 2] px
  const auto centre = camera::image_centre(r.image_width, r.image_height);  // the camera's principal point
  at::Tensor c = torch::tensor({centre[0], centre[1]}, torch::kDouble);
  at::Tensor Z = w.focal / (a * s);
  at::Tensor T = torch::cat({(p0 - c) * (Z / w.focal).unsqueeze(1), Z.unsqueeze(1)}, 1);  // [n, 3]
  w.camera_translation = T;

  // Mean shape, world orientation, SMPL translation (the root rotates about J₀).
  // One subject, one shape: the height term's β (its T-pose frame) when the height was given,
  // else the mean over frames.
  const bool tpose_shape = w.metric && r.tpose_frame >= 0 && r.tpose_frame < n;
  at::Tensor betas = tpose_shape ? r.betas.narrow(0, r.tpose_frame, 1).clone() : r.betas.mean(0, true);
  w.shape_frame = tpose_shape ? r.tpose_frame : -1;
  body::SMPLInput rest_in;
  rest_in.betas = betas.to(model.dtype());
  body::SMPLOutput rest = model.forward(rest_in);
  at::Tensor J0 = rest.joints[0][0].to(torch::kDouble);
  const double sole = (rest.joints[0].select(1, 1).min() - rest.vertices[0].select(1, 1).min()).to(torch::kDouble).item<double>();
  SMPLCAP_CHECK(o.up() == "body" || o.up() == "camera", ConfigError, "root motion: unknown up \"", o.up(),
                "\" (expected body or camera)");
  at::Tensor F = flip();
  at::Tensor R0 = rodrigues(r.poses.narrow(1, 0, 3));
  at::Tensor R0w = torch::matmul(F, R0);
  // The vertical (file comment): plumb lines ankles → neck of the standing frames.
  w.up = torch::tensor({0.0, 1.0, 0.0}, torch::kDouble);
  if (o.up() == "body" && n > 0) {
    body::SMPLInput pin;
    pin.pose = r.poses.clone();
    pin.pose.narrow(1, 0, 3).copy_(geometry::rotation_matrix_to_axis_angle(R0w));
    pin.pose = pin.pose.to(model.dtype());
    pin.betas = betas.expand({n, betas.size(1)}).to(model.dtype());
    at::Tensor J = model.forward_joints(pin).joints.to(torch::kDouble);  // [n, 24, 3], y up
    auto straight = [&](int hip, int knee, int ankle) {
      return eval::interior_angle_deg(J.select(1, hip), J.select(1, knee), J.select(1, ankle)) > kStraightLegDeg;
    };
    namespace sj = body::smpl_joint;
    auto plumb = [](const at::Tensor& j) {  // [.., 24, 3] → unit ankles-to-neck [.., 3]
      at::Tensor v = j.select(-2, sj::kNeck) - 0.5 * (j.select(-2, sj::kLeftAnkle) + j.select(-2, sj::kRightAnkle));
      return v / v.norm(2, -1, true).clamp_min(1e-12);
    };
    at::Tensor v = plumb(J);
    // Each leg (hip → ankle) at its rest-pose angle to the plumb line, within 5°: a swinging leg
    // moves the mid-ankle point and tilts the line.
    at::Tensor Jr = rest.joints[0].to(torch::kDouble);
    at::Tensor vr = plumb(Jr);
    auto leg_angle = [](const at::Tensor& j, const at::Tensor& p, int hip, int ankle) {
      at::Tensor l = j.select(-2, hip) - j.select(-2, ankle);
      at::Tensor c = (l * p).sum(-1) / l.norm(2, -1).clamp_min(1e-12);
      return c.clamp(-1, 1).acos();
    };
    auto leg_still = [&](int hip, int ankle) {
      const double rest_angle = leg_angle(Jr, vr, hip, ankle).item<double>();
      return (leg_angle(J, v, hip, ankle) - rest_angle).abs() < 5.0 * M_PI / 180.0;
    };
    at::Tensor standing = straight(sj::kLeftHip, sj::kLeftKnee, sj::kLeftAnkle)
                              .logical_and(straight(sj::kRightHip, sj::kRightKnee, sj::kRightAnkle))
                              .logical_and(leg_still(sj::kLeftHip, sj::kLeftAnkle))
                              .logical_and(leg_still(sj::kRightHip, sj::kRightAnkle))
                              .logical_and(v.select(1, 1) > std::cos(M_PI / 6));
    w.up_frames = standing.sum().item<int64_t>();
    if (w.up_frames > 0) {
      // The rest pose's own lean: D takes its plumb line u₀ onto the model's +y; frame t's
      // correction is R_t·D·R_tᵀ with R_t its global orientation (exact for a straight, unposed body).
      at::Tensor u0 = vr;
      at::Tensor D = geometry::rotation_between(u0, torch::tensor({0.0, 1.0, 0.0}, torch::kDouble));
      at::Tensor Rt = R0w.index_select(0, standing.nonzero().squeeze(1));
      at::Tensor corr = torch::matmul(torch::matmul(Rt, D), Rt.transpose(1, 2));
      at::Tensor ups = torch::matmul(corr, v.index_select(0, standing.nonzero().squeeze(1)).unsqueeze(2)).squeeze(2);
      at::Tensor up = ups.mean(0);
      w.up = up / up.norm();
    } else {
      log_info("root motion", r.source.empty() ? std::string() : " (" + r.source + ")",
               ": no frame with the subject standing straight; the camera is taken as level");
    }
  }
  w.tilt_deg = std::acos(std::clamp(w.up[1].item<double>(), -1.0, 1.0)) * 180.0 / M_PI;
  at::Tensor L = geometry::rotation_between(w.up, torch::tensor({0.0, 1.0, 0.0}, torch::kDouble));  // level ← tilted
  F = torch::matmul(L, F);
  R0w = torch::matmul(F, R0);
  at::Tensor go = geometry::rotation_matrix_to_axis_angle(R0w);
  w.poses = r.poses.clone();
  w.poses.narrow(1, 0, 3).copy_(go);
  at::Tensor pelvis = torch::matmul(T + J0, F.t());  // F·(J₀ + T) per frame [n, 3]
  at::Tensor transl = pelvis - J0;
  body::SMPLInput in;
  in.pose = w.poses.to(model.dtype());
  in.betas = betas.expand({n, betas.size(1)}).to(model.dtype());
  in.transl = transl.to(model.dtype());
  body::SMPLOutput out = model.forward_joints(in);
  at::Tensor joints = out.joints.to(torch::kDouble);
  at::Tensor shift = torch::zeros({3}, torch::kDouble);
  w.floor = joints.select(2, 1).min().item<double>() - sole;
  if (o.ground()) shift[1] = -w.floor;
  if (o.center()) {
    shift[0] = -joints[0][0][0].item<double>();
    shift[2] = -joints[0][0][2].item<double>();
  }
  w.transl = transl + shift;
  w.joints = joints + shift;
  w.keypoints = out.keypoints.to(torch::kDouble) + shift;
  w.betas = betas;
  return w;
}

io::Bvh smpl_motion_to_bvh(const body::SMPL& model, const at::Tensor& betas_in, const at::Tensor& poses_in,
                           const at::Tensor& transl_in, const BvhExportOptions& o) {
  SMPLCAP_CHECK(model.num_joints() == 24, ConfigError, "BVH export needs a 24-joint SMPL model, got ",
                model.num_joints(), " joints");
  SMPLCAP_CHECK(poses_in.defined() && poses_in.dim() == 2 && poses_in.size(1) == 72 && poses_in.size(0) >= 1,
                ConfigError, "BVH export: poses should be [T, 72]",
                poses_in.defined() ? smplcap::str(", got ", poses_in.sizes()) : std::string());
  const int64_t T = poses_in.size(0);
  SMPLCAP_CHECK(betas_in.defined() && betas_in.dim() == 2 && (betas_in.size(0) == 1 || betas_in.size(0) == T),
                ConfigError, "BVH export: betas should be [1, S] or [T, S] with T = ", T,
                betas_in.defined() ? smplcap::str(", got ", betas_in.sizes()) : std::string());
  SMPLCAP_CHECK(!transl_in.defined() || (transl_in.dim() == 2 && transl_in.size(0) == T && transl_in.size(1) == 3),
                ConfigError, "BVH export: transl should be [T, 3] with T = ", T, ", got ",
                transl_in.defined() ? transl_in.sizes() : at::IntArrayRef{});
  std::string order = o.order();
  for (auto& ch : order) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  {
    std::string sorted = order;
    std::sort(sorted.begin(), sorted.end());
    SMPLCAP_CHECK(sorted == "XYZ", ConfigError, "BVH export: order should be a permutation of XYZ (e.g. ZXY), got \"",
                  o.order(), "\"");
  }
  SMPLCAP_CHECK(std::isfinite(o.fps()) && o.fps() > 0, ConfigError, "BVH export: fps should be positive, got ", o.fps());
  const double scale = 1.0 / unit_scale(o.unit());
  at::Tensor poses = poses_in.to(torch::kDouble);
  at::Tensor betas = betas_in.to(torch::kDouble).mean(0, true);
  at::Tensor transl = transl_in.defined() ? transl_in.to(torch::kDouble) : torch::zeros({T, 3}, torch::kDouble);
  SMPLCAP_CHECK(torch::isfinite(poses).all().item<bool>() && torch::isfinite(transl).all().item<bool>() &&
                    torch::isfinite(betas).all().item<bool>(),
                ConfigError, "BVH export: poses, betas and transl must be finite");

  body::SMPLInput rest_in;
  rest_in.betas = betas.to(model.dtype());
  body::SMPLOutput rest = model.forward(rest_in);
  at::Tensor rj = rest.joints[0].to(torch::kDouble), rkp = rest.keypoints[0].to(torch::kDouble);
  const std::vector<int64_t>& parents = model.parents();
  const auto& names = body::smpl_joint_names();

  io::Bvh bvh;
  bvh.num_frames = T;
  bvh.frame_time = 1.0 / o.fps();
  std::vector<std::string> rot_channels;
  for (char ch : order) rot_channels.push_back(std::string(1, ch) + "rotation");
  // SMPL's joints are already depth-first-compatible (parent < child); BVH needs children of one
  // parent listed after the whole subtree of their previous sibling, so emit a DFS order.
  std::vector<std::vector<int64_t>> children(24);
  for (int64_t j = 1; j < 24; ++j) children[static_cast<size_t>(parents[static_cast<size_t>(j)])].push_back(j);
  std::vector<int64_t> dfs, stack{0};
  while (!stack.empty()) {
    int64_t j = stack.back();
    stack.pop_back();
    dfs.push_back(j);
    const auto& ch = children[static_cast<size_t>(j)];
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
  }
  std::vector<int> bvh_of(24, -1);
  for (size_t k = 0; k < dfs.size(); ++k) bvh_of[static_cast<size_t>(dfs[k])] = static_cast<int>(k);
  for (int64_t j : dfs) {
    io::BvhJoint b;
    b.name = names[static_cast<size_t>(j)];
    if (j == 0) {
      b.parent = -1;
      b.channels = {"Xposition", "Yposition", "Zposition"};
    } else {
      const int64_t p = parents[static_cast<size_t>(j)];
      b.parent = bvh_of[static_cast<size_t>(p)];
      at::Tensor off = (rj[j] - rj[p]) * scale;
      for (int k = 0; k < 3; ++k) b.offset[static_cast<size_t>(k)] = off[k].item<double>();
    }
    b.channels.insert(b.channels.end(), rot_channels.begin(), rot_channels.end());
    bvh.joints.push_back(b);
  }
  // End sites at the leaves: head top; toes and hands continued by half their last bone.
  for (int64_t j : dfs) {
    if (!children[static_cast<size_t>(j)].empty()) continue;
    const int64_t p = parents[static_cast<size_t>(j)];
    at::Tensor off = j == 15 ? rkp[13] - rj[15] : 0.5 * (rj[j] - rj[p]);
    io::BvhEndSite e;
    e.parent = bvh_of[static_cast<size_t>(j)];
    for (int k = 0; k < 3; ++k) e.offset[static_cast<size_t>(k)] = off[k].item<double>() * scale;
    bvh.end_sites.push_back(e);
  }
  // Motion: root position = posed pelvis = J₀ + transl; local rotations as Euler angles.
  at::Tensor R = rodrigues(poses.view({T, 24, 3}));  // [T, 24, 3, 3]
  std::vector<at::Tensor> cols;
  for (int64_t j : dfs) {
    if (j == 0) cols.push_back((transl + rj[0]) * scale);
    at::Tensor e = geometry::matrix_to_euler(R.select(1, j), order);
    if (o.unwrap()) e = geometry::unwrap_euler(e);
    cols.push_back(e);
  }
  bvh.motion = torch::cat(cols, 1).contiguous();
  bvh.validate("BVH export");
  return bvh;
}

io::Bvh capture_result_to_bvh(const body::SMPL& model, const io::CaptureResult& r, BvhExportOptions options,
                              const RootMotionOptions& root) {
  WorldMotion w = world_motion(model, r, root);
  if (!w.metric)
    log_info("BVH export: subject height unknown; the root motion is in the body model's units (metres "
             "if the recovered shape is right), focal ", w.focal, " px");
  if (w.up_frames > 0)
    log_info("BVH export: the vertical estimated from ", w.up_frames, " standing frames; camera tilt ", w.tilt_deg,
             " deg corrected");
  options.fps(w.fps);
  return smpl_motion_to_bvh(model, w.betas, w.poses, w.transl, options);
}

io::Bvh write_result_bvh(const body::SMPL& model, const io::CaptureResult& r, const std::string& path,
                         const BvhExportOptions& options, const RootMotionOptions& root, const io::BvhWriteOptions& text) {
  io::Bvh b = capture_result_to_bvh(model, r, options, root);
  io::write_bvh(b, path, text);
  return b;
}

}  // namespace smplcap::mocap

namespace smplcap::mocap {

at::Tensor synthetic_camera_rotation(const SyntheticCameraOptions& c) {
  const double phi = c.yaw_deg() * M_PI / 180.0;
  // Camera at C = (d sin φ, h, d cos φ) looking at the y axis: R = F · Ry(−φ).
  at::Tensor Ry = torch::tensor({std::cos(phi), 0.0, -std::sin(phi), 0.0, 1.0, 0.0, std::sin(phi), 0.0, std::cos(phi)},
                                torch::kDouble)
                      .view({3, 3});
  at::Tensor level = torch::matmul(torch::diag(torch::tensor({1.0, -1.0, -1.0}, torch::kDouble)), Ry);
  // Pitched down by p: the level camera's forward axis (0, 0, 1) is seen at (0, −sin p, cos p).
  const double p = c.pitch_deg() * M_PI / 180.0;
  at::Tensor Rx = torch::tensor({1.0, 0.0, 0.0, 0.0, std::cos(p), -std::sin(p), 0.0, std::sin(p), std::cos(p)}, torch::kDouble)
                      .view({3, 3});
  return torch::matmul(Rx, level);
}

io::CaptureResult synthetic_capture_result(const body::SMPL& model, const at::Tensor& poses_in, const at::Tensor& betas_in,
                                      const at::Tensor& transl_in, const SyntheticCameraOptions& c) {
  SMPLCAP_CHECK(poses_in.dim() == 2 && poses_in.size(1) == 72, ConfigError, "synthetic result: poses should be [T, 72]");
  const int64_t n = poses_in.size(0);
  SMPLCAP_CHECK(transl_in.dim() == 2 && transl_in.size(0) == n && transl_in.size(1) == 3, ConfigError,
                "synthetic result: transl should be [T, 3]");
  SMPLCAP_CHECK(betas_in.dim() == 2 && (betas_in.size(0) == 1 || betas_in.size(0) == n), ConfigError,
                "synthetic result: betas should be [1|T, 10]");
  at::Tensor betas = betas_in.to(torch::kDouble).expand({n, betas_in.size(1)}).contiguous();
  const double phi = c.yaw_deg() * M_PI / 180.0;
  at::Tensor Rc = synthetic_camera_rotation(c);
  at::Tensor C = torch::tensor({c.distance() * std::sin(phi), c.camera_height(), c.distance() * std::cos(phi)}, torch::kDouble);
  at::Tensor poses = poses_in.to(torch::kDouble).clone();
  at::Tensor R0 = geometry::batch_rodrigues(poses.narrow(1, 0, 3));
  poses.narrow(1, 0, 3).copy_(geometry::rotation_matrix_to_axis_angle(torch::matmul(Rc, R0)));
  body::SMPLInput rin;
  rin.betas = betas.to(model.dtype());
  at::Tensor J0 = model.forward_joints(rin).joints.select(1, 0).to(torch::kDouble);  // [n, 3]
  at::Tensor pelvis_w = transl_in.to(torch::kDouble) + J0;
  at::Tensor T = torch::matmul(pelvis_w - C, Rc.t()) - J0;  // model origin in the camera frame
  io::CaptureResult r;
  r.poses = poses;
  r.betas = betas;
  r.fps = c.fps();
  r.image_width = c.width();
  r.image_height = c.height();
  const double half = 0.5 * static_cast<double>(std::max(c.width(), c.height()));
  const auto centre = camera::image_centre(c.width(), c.height());
  r.crop_to_image = camera::whole_image_crop_to_image(c.width(), c.height()).view({1, 2, 3}).expand({n, 2, 3}).contiguous();
  at::Tensor Z = T.select(1, 2);
  SMPLCAP_CHECK((Z > 0.1).all().item<bool>(), ConfigError, "synthetic result: the body is behind the camera");
  at::Tensor s = c.focal() / (half * Z);
  at::Tensor t = T.narrow(1, 0, 2) * (c.focal() / Z).unsqueeze(1) / half;  // (p0 − centre)/a
  r.cameras = torch::cat({s.unsqueeze(1), t}, 1);
  body::SMPLInput in;
  in.pose = poses.to(model.dtype());
  in.betas = betas.to(model.dtype());
  body::SMPLOutput out = model.forward_joints(in);
  r.joints = out.joints.to(torch::kDouble);
  r.keypoints = out.keypoints.to(torch::kDouble);
  r.keypoints_2d = (s.view({n, 1, 1}) * r.keypoints.narrow(2, 0, 2) + t.unsqueeze(1)) * half +
                   torch::tensor({centre[0], centre[1]}, torch::kDouble);
  r.frame_index = torch::arange(n, torch::kLong);
  r.model = "<synthetic>";
  r.derive_parameters();
  return r;
}

}  // namespace smplcap::mocap
