// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/data/synthetic.h"
// The motions are synthetic_motions.cpp; here: the scenes (backgrounds, floors, posing) and the writers.

#include <torch/types.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "smplcap/body/joint_sets.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/core/progress.h"
#include "smplcap/data/readers.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/image.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/openpose.h"
#include "smplcap/render/body_colors.h"
#include "smplcap/render/rasterizer.h"
#include "data/synthetic_scene.h"

namespace fs = std::filesystem;

namespace smplcap::data {

namespace {

using namespace detail;  // the scene (synthetic_scene.h)

// Smooth motion [T, 72] (global orientation zero): key poses every 15 frames, eased with a
// cosine; key 0 is the T-pose.
at::Tensor smooth_motion(int64_t T, std::mt19937_64& rng) {
  const int64_t nkeys = std::max<int64_t>(2, T / 15 + 2);
  at::Tensor keys = sample_plausible_poses(nkeys, rng);
  keys[0].zero_();
  at::Tensor pose = torch::zeros({T, 72});
  for (int64_t t = 0; t < T; ++t) {
    double s = static_cast<double>(t) / 15.0;
    int64_t k = std::min<int64_t>(static_cast<int64_t>(s), nkeys - 2);
    double a = std::clamp(s - static_cast<double>(k), 0.0, 1.0);
    a = 0.5 - 0.5 * std::cos(M_PI * a);
    pose[t].copy_(keys[k] * (1 - a) + keys[k + 1] * a);
  }
  return pose;
}

}  // namespace

namespace {
/// body::kSyntheticDataMarker in `out_dir`: training and capture tell synthetic renders by it.
void mark_synthetic(const std::string& out_dir, const body::SMPL& model, const std::string& fmt) {
  const nlohmann::json j = {{"generator", "smplcap make-synthetic-data"}, {"format", fmt},
                            {"body_model", model.source()}, {"body_model_hash", model.hash()}};
  write_file_atomically((fs::path(out_dir) / body::kSyntheticDataMarker).string(), j.dump(1) + "\n");
}
std::string make_synthetic_images(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& o);
}  // namespace

std::string make_synthetic_data(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& o) {
  const std::string path = make_synthetic_images(model, out_dir, o);
  mark_synthetic(out_dir, model, o.format());
  return path;
}

namespace {
std::string make_synthetic_images(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& o) {
  const std::string& fmt = o.format();
  if (fmt == "video") return make_synthetic_video(model, out_dir, o);
  if (fmt == "ipi") return make_synthetic_ipi(model, out_dir, o);
  SMPLCAP_CHECK(fmt == "lsp" || fmt == "lsp_ext" || fmt == "mpii" || fmt == "coco" || fmt == "h36m" || fmt == "mocap",
                ConfigError, "make-synthetic-data: unknown format '", fmt,
                "' (expected lsp, lsp_ext, mpii, coco, h36m, mocap, video or ipi)");
  SMPLCAP_CHECK(o.count() >= 1, ConfigError, "make-synthetic-data: count must be >= 1, got ", o.count());
  fs::create_directories(out_dir);
  std::mt19937_64 rng(o.seed());
  std::uniform_real_distribution<double> u01(0, 1);
  const int64_t n = o.count();
  at::Tensor body_pose = sample_plausible_poses(n, rng);
  at::Tensor betas = torch::zeros({n, 10});  // drawn from `rng` below (not torch's global generator)
  {
    std::normal_distribution<double> g(0, 0.8);
    auto b = betas.accessor<float, 2>();
    for (int64_t i = 0; i < n; ++i)
      for (int k = 0; k < 10; ++k) b[i][k] = static_cast<float>(std::clamp(g(rng), -2.0, 2.0));
  }
  if (fmt == "mocap") {
    MocapSet set;
    set.pose = body_pose.clone();
    for (int64_t i = 0; i < n; ++i) set.pose[i].narrow(0, 0, 3).copy_(global_orient(2 * M_PI * u01(rng)));
    set.betas = betas;
    std::string path = (fs::path(out_dir) / "mocap.npz").string();
    write_mocap(set, path);
    log_info("make-synthetic-data: wrote ", n, " mocap samples to ", path);
    return path;
  }
  const int W = o.width(), H = o.height();
  render::PinholeCamera cam{o.focal(), o.focal(), 0.5 * (W - 1), 0.5 * (H - 1)};
  at::Tensor colors = render::body_colors(model);
  at::Tensor faces = model.faces();
  Annotations ann = Annotations::zeros(n);
  ann.dataset = fmt;
  ann.image_root = out_dir;
  Progress progress("rendering " + fmt, n, "img");
  for (int64_t i = 0; i < n; ++i) {
    at::Tensor pose = body_pose[i].clone();
    pose.narrow(0, 0, 3).copy_(global_orient(2 * M_PI * u01(rng) * 0.5 - M_PI * 0.5));  // ±90° yaw
    // Place the body centre at the sampled distance, slightly off the optical axis.
    Posed rest = pose_body(model, pose, betas[i], torch::zeros({3}));
    at::Tensor centre = (rest.keypoints.narrow(0, 0, 14).amax(0) + rest.keypoints.narrow(0, 0, 14).amin(0)) / 2;
    const double d = o.distance_min() + (o.distance_max() - o.distance_min()) * u01(rng);
    const double ox = (u01(rng) - 0.5) * 0.15 * d, oy = (u01(rng) - 0.5) * 0.15 * d;
    at::Tensor transl = torch::tensor({ox, oy, d}, torch::kDouble) - centre;
    at::Tensor vertices = rest.vertices + transl, kp3 = rest.keypoints + transl;
    cv::Mat bg = make_background(W, H, rng);
    render::RenderOutput r = render::render_mesh(to_tensor_rgb(bg), vertices, faces, colors, cam);
    ann.image_paths[static_cast<size_t>(i)] = image_name(fmt, i);
    write_jpeg((fs::path(out_dir) / ann.image_paths[static_cast<size_t>(i)]).string(), r.image, o.jpeg_quality());
    ann.keypoints2d[i].copy_(labels2d(kp3, cam, W, H));
    ann.keypoints3d[i].narrow(1, 0, 3).copy_(kp3);
    ann.keypoints3d[i].select(1, 3).fill_(1);
    ann.pose[i].copy_(pose);
    ann.betas[i].copy_(betas[i]);
    progress.advance();
  }
  ann.has_2d.fill_(true);
  ann.has_3d.fill_(true);
  ann.has_smpl.fill_(true);
  // Centre/scale from the keypoint box (SPIN's rule), as the real preprocessors store them.
  {
    at::Tensor vis = ann.keypoints2d.select(2, 2) > 0;
    for (int64_t i = 0; i < n; ++i) {
      at::Tensor m = vis[i];
      if (m.sum().item<int64_t>() == 0) continue;
      at::Tensor x = ann.keypoints2d[i].select(1, 0).masked_select(m), y = ann.keypoints2d[i].select(1, 1).masked_select(m);
      ann.center[i][0] = (x.max() + x.min()) / 2;
      ann.center[i][1] = (y.max() + y.min()) / 2;
      ann.scale[i] = 1.2 * std::max((x.max() - x.min()).item<float>(), (y.max() - y.min()).item<float>()) / 200;
    }
  }
  std::string path;
  if (fmt == "lsp" || fmt == "lsp_ext") {
    path = (fs::path(out_dir) / "joints.mat").string();
    write_lsp(ann, path, fmt == "lsp_ext");
  } else if (fmt == "mpii") {
    path = (fs::path(out_dir) / "annot" / "train.h5").string();
    write_mpii_h5(ann, path);
  } else if (fmt == "coco") {
    path = (fs::path(out_dir) / "annotations" / "person_keypoints_train2017.json").string();
    Annotations named = ann;
    for (auto& p : named.image_paths) p = fs::path(p).filename().string();  // COCO file_name has no folder
    std::vector<int> sizes;
    for (int64_t i = 0; i < n; ++i) sizes.push_back(W), sizes.push_back(H);
    write_coco(named, path, sizes);
  } else {
    path = (fs::path(out_dir) / "h36m_train.h5").string();
    write_h36m_h5(ann, path);
    write_spin_npz(ann, (fs::path(out_dir) / "h36m_train.npz").string());
  }
  log_info("make-synthetic-data: wrote ", n, " ", fmt, " samples to ", out_dir);
  return path;
}
}  // namespace

namespace {
/// openpose_cam<c>/ beside each camera's frames: `kp2d` [C, T, 19, 3] (px, visibility) as BODY_25
/// files with confidence 0.9 where visible, corrupted as the options say. Its own random stream
/// (seed + 1), so the rendered frames do not depend on the corruption.
void write_synthetic_openpose(const at::Tensor& kp2d, const std::string& out_dir, const SyntheticDataOptions& o) {
  SMPLCAP_CHECK(o.keypoint_noise() >= 0 && std::isfinite(o.keypoint_noise()), ConfigError,
                "make-synthetic-data: keypoint noise must be >= 0 px, got ", o.keypoint_noise());
  SMPLCAP_CHECK(o.keypoint_drop() >= 0 && o.keypoint_drop() <= 1, ConfigError,
                "make-synthetic-data: keypoint drop must be a fraction in [0, 1], got ", o.keypoint_drop());
  SMPLCAP_CHECK(o.keypoint_swap() >= 0 && o.keypoint_swap() <= 1, ConfigError,
                "make-synthetic-data: keypoint swap must be a fraction in [0, 1], got ", o.keypoint_swap());
  std::mt19937_64 rng(o.seed() + 1);
  std::normal_distribution<double> noise(0, 1);
  std::uniform_real_distribution<double> u01(0, 1);
  const auto& flip = body::keypoint_flip_permutation();
  const body::JointMap& body25 = body::joint_map("body25");
  for (int64_t c = 0; c < kp2d.size(0); ++c) {
    std::vector<at::Tensor> frames;
    for (int64_t t = 0; t < kp2d.size(1); ++t) {
      at::Tensor k = kp2d[c][t].to(torch::kDouble).clone();  // [19, 3]
      auto a = k.accessor<double, 2>();
      for (int64_t j = 0; j < k.size(0); ++j) {
        if (a[j][2] <= 0) {
          a[j][0] = a[j][1] = a[j][2] = 0;
          continue;
        }
        a[j][2] = 0.9;
        a[j][0] += o.keypoint_noise() * noise(rng);
        a[j][1] += o.keypoint_noise() * noise(rng);
        if (u01(rng) < o.keypoint_drop()) a[j][0] = a[j][1] = a[j][2] = 0;
      }
      if (u01(rng) < o.keypoint_swap()) k = k.index_select(0, torch::tensor(flip, torch::kLong));
      frames.push_back(body::unmap_joints(k, body25).unsqueeze(0));  // [1, 25, 3]
    }
    io::write_openpose((fs::path(out_dir) / str("openpose_cam", c)).string(), frames, "frame");
  }
}
}  // namespace

std::string make_synthetic_video(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& o) {
  SMPLCAP_CHECK(o.count() >= 2, ConfigError, "make-synthetic-data --format video: count (frames) must be >= 2");
  fs::create_directories(out_dir);
  std::mt19937_64 rng(o.seed());
  const int64_t T = o.count();
  const int W = o.width(), H = o.height();
  // Key poses every ~15 frames, interpolated with a smooth (cosine) ease; frame 0 = T-pose.
  at::Tensor pose = smooth_motion(T, rng);
  for (int64_t t = 0; t < T; ++t) pose[t].narrow(0, 0, 3).copy_(global_orient(0.3 * std::sin(0.05 * t)));
  at::Tensor betas = torch::zeros({T, 10});
  {
    std::normal_distribution<double> g(0, 0.7);
    for (int k = 0; k < 10; ++k) betas.select(1, k).fill_(std::clamp(g(rng), -2.0, 2.0));
  }
  const double d = 0.5 * (o.distance_min() + o.distance_max());
  // World = camera 0's frame. Camera 1 looks at the body centre from 40° to the side.
  const double ang = 40.0 * M_PI / 180;
  at::Tensor centre = torch::tensor({0.0, 0.0, d}, torch::kDouble);
  at::Tensor R1 = geometry::batch_rodrigues(torch::tensor({0.0, ang, 0.0}, torch::kDouble).view({1, 3}))[0];
  at::Tensor t1 = centre - R1.matmul(centre);
  at::Tensor R = torch::stack({torch::eye(3, torch::kDouble), R1}), tt = torch::stack({torch::zeros({3}, torch::kDouble), t1});
  render::PinholeCamera cam{o.focal(), o.focal(), 0.5 * (W - 1), 0.5 * (H - 1)};
  at::Tensor K = torch::tensor({o.focal(), 0.0, cam.cx, 0.0, o.focal(), cam.cy, 0.0, 0.0, 1.0}, torch::kDouble).view({3, 3});
  at::Tensor colors = render::body_colors(model);
  cv::Mat bg0 = make_background(W, H, rng), bg1 = make_background(W, H, rng);
  at::Tensor joints3d = torch::zeros({2, T, 19, 3}), kp2d = torch::zeros({2, T, 19, 3}), transl = torch::zeros({T, 3});
  // Root placement from the first frame, then a slow walk sideways.
  Posed first = pose_body(model, pose[0], betas[0], torch::zeros({3}));
  at::Tensor c0 = (first.keypoints.narrow(0, 0, 14).amax(0) + first.keypoints.narrow(0, 0, 14).amin(0)) / 2;
  Progress progress("rendering video", T, "frame");
  char name[64];
  for (int64_t t = 0; t < T; ++t) {
    at::Tensor tr = centre - c0 + torch::tensor({0.3 * std::sin(0.03 * t), 0.0, 0.0}, torch::kDouble);
    transl[t].copy_(tr);
    Posed p = pose_body(model, pose[t], betas[t], tr.to(torch::kFloat));
    for (int c = 0; c < 2; ++c) {
      at::Tensor v = p.vertices.matmul(R[c].t()) + tt[c], k = p.keypoints.matmul(R[c].t()) + tt[c];
      render::RenderOutput r = render::render_mesh(to_tensor_rgb(c ? bg1 : bg0), v, model.faces(), colors, cam);
      std::snprintf(name, sizeof(name), "cam%d/frame_%06lld.jpg", c, static_cast<long long>(t));
      write_jpeg((fs::path(out_dir) / name).string(), r.image, o.jpeg_quality());
      joints3d[c][t].copy_(k);
      kp2d[c][t].copy_(labels2d(k, cam, W, H));
    }
    progress.advance();
  }
  write_synthetic_openpose(kp2d, out_dir, o);
  at::Tensor height = model.height(betas.narrow(0, 0, 1).to(model.dtype())).to(torch::kDouble);
  std::string path = (fs::path(out_dir) / "ground_truth.npz").string();
  io::write_npz(path, std::map<std::string, at::Tensor>{
                          {"pose", pose.to(torch::kDouble)}, {"betas", betas.to(torch::kDouble)}, {"transl", transl.to(torch::kDouble)},
                          {"height", height.reshape({1})}, {"joints3d", joints3d.to(torch::kDouble)},
                          {"keypoints2d", kp2d.to(torch::kDouble)}, {"K", torch::stack({K, K})}, {"R", R}, {"t", tt},
                          {"fps", torch::tensor({30.0}, torch::kDouble)}});
  log_info("make-synthetic-data: wrote a ", T, "-frame two-camera video to ", out_dir);
  return path;
}

namespace {
// SMPL joints in BVH (depth-first) order with iPi Mocap Studio names; SMPL's L_Hand/R_Hand (22/23)
// become End Sites of the wrists, so the skeleton has iPi's 22 joints.
struct IpiJoint {
  int smpl;
  const char* name;
};
constexpr IpiJoint kIpiJoints[] = {
    {0, "Hip"},          {1, "LThigh"},      {4, "LShin"},       {7, "LFoot"},      {10, "LToe"},
    {2, "RThigh"},       {5, "RShin"},       {8, "RFoot"},       {11, "RToe"},      {3, "LowerSpine"},
    {6, "MiddleSpine"},  {9, "Chest"},       {12, "Neck"},       {15, "Head"},      {13, "LClavicle"},
    {16, "LShoulder"},   {18, "LForearm"},   {20, "LHand"},      {14, "RClavicle"}, {17, "RShoulder"},
    {19, "RForearm"},    {21, "RHand"},
};
// The SMPL joint of each LSP keypoint is body::kLspFromSmpl (the reader's name table applied to the
// names above); head top (13) is the Head's End Site, the face points are missing.

/// The ground truth (world, m) of an iPi sequence, [T, 19, 4] (x, y, z, present): the SMPL joints
/// of the LSP keypoints, and the head top rigid with the head at its rest-pose offset.
at::Tensor ipi_ground_truth(const at::Tensor& joints, const at::Tensor& Rglob, const at::Tensor& head_top_offset) {
  namespace kp = body::keypoint;
  const int64_t T = joints.size(0);
  at::Tensor world = torch::zeros({T, body::kNumKeypoints, 4}, torch::kDouble);
  for (int k = 0; k < kp::kHeadTop; ++k)
    world.select(1, k).narrow(1, 0, 3).copy_(joints.select(1, body::kLspFromSmpl[static_cast<size_t>(k)]));
  world.select(1, kp::kHeadTop).narrow(1, 0, 3).copy_(joints.select(1, body::smpl_joint::kHead) +
                                                      torch::matmul(Rglob.select(1, body::smpl_joint::kHead), head_top_offset));
  world.narrow(1, 0, body::kNumLsp).select(2, 3).fill_(1);
  return world;
}

/// The sequence's BVH: cm, iPi names, root YXZ + position, the others ZXY; the feet, the head top
/// and the hands as End Sites.
io::Bvh ipi_bvh(const at::Tensor& joints, const at::Tensor& rot, const at::Tensor& rest_joints,
                const at::Tensor& head_top_offset, const std::vector<int64_t>& parents, int64_t T) {
  const int64_t J = static_cast<int64_t>(sizeof(kIpiJoints) / sizeof(kIpiJoints[0]));
  std::vector<int64_t> smpl_of(static_cast<size_t>(J)), bvh_of(24, -1);
  for (int64_t j = 0; j < J; ++j) {
    smpl_of[static_cast<size_t>(j)] = kIpiJoints[j].smpl;
    bvh_of[static_cast<size_t>(kIpiJoints[j].smpl)] = j;
  }
  io::Bvh bvh;
  bvh.num_frames = T;
  bvh.frame_time = 1.0 / 30.0;
  for (int64_t j = 0; j < J; ++j) {
    const int64_t sj = smpl_of[static_cast<size_t>(j)];
    io::BvhJoint b;
    b.name = kIpiJoints[j].name;
    b.parent = sj == 0 ? -1 : static_cast<int>(bvh_of[static_cast<size_t>(parents[static_cast<size_t>(sj)])]);
    if (sj != 0) {
      at::Tensor off = (rest_joints[sj] - rest_joints[parents[static_cast<size_t>(sj)]]) * 100.0;
      for (int k = 0; k < 3; ++k) b.offset[static_cast<size_t>(k)] = off[k].item<double>();
      b.channels = {"Zrotation", "Xrotation", "Yrotation"};
    } else {
      b.channels = {"Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation"};
    }
    bvh.joints.push_back(b);
  }
  auto end_site = [&](int64_t smpl_parent, const at::Tensor& offset_m) {
    io::BvhEndSite e;
    e.parent = static_cast<int>(bvh_of[static_cast<size_t>(smpl_parent)]);
    for (int k = 0; k < 3; ++k) e.offset[static_cast<size_t>(k)] = offset_m[k].item<double>() * 100.0;
    bvh.end_sites.push_back(e);
  };
  namespace sm = body::smpl_joint;
  end_site(sm::kLeftFoot, torch::zeros({3}, torch::kDouble));
  end_site(sm::kRightFoot, torch::zeros({3}, torch::kDouble));
  end_site(sm::kHead, head_top_offset);
  end_site(sm::kLeftWrist, rest_joints[sm::kLeftHand] - rest_joints[sm::kLeftWrist]);
  end_site(sm::kRightWrist, rest_joints[sm::kRightHand] - rest_joints[sm::kRightWrist]);
  std::stable_sort(bvh.end_sites.begin(), bvh.end_sites.end(),
                   [](const io::BvhEndSite& a, const io::BvhEndSite& b) { return a.parent < b.parent; });
  std::vector<at::Tensor> columns;
  for (int64_t j = 0; j < J; ++j) {
    const int64_t sj = smpl_of[static_cast<size_t>(j)];
    if (sj == 0) {
      columns.push_back(joints.select(1, 0) * 100.0);
      columns.push_back(geometry::matrix_to_euler(rot.select(1, 0), "YXZ"));
    } else {
      columns.push_back(geometry::matrix_to_euler(rot.select(1, sj), "ZXY"));
    }
  }
  bvh.motion = torch::cat(columns, 1).contiguous();
  return bvh;
}

/// Two cameras on a horizontal circle of radius `d` around `c0`, looking at it (image y down; the
/// second pitched by camera_tilt_deg): their rotations and translations into R_out [C, 3, 3] and
/// t_out [C, 3], and the subject.json "cameras" list.
nlohmann::json ipi_cameras(const at::Tensor& c0, double d, const at::Tensor& K, int W, int H,
                           const SyntheticDataOptions& o, at::Tensor R_out, at::Tensor t_out) {
  nlohmann::json cams = nlohmann::json::array();
  for (int64_t c = 0; c < R_out.size(0); ++c) {
    const double phi = c * o.camera_separation_deg() * M_PI / 180.0;
    at::Tensor z = torch::tensor({-std::sin(phi), 0.0, -std::cos(phi)}, torch::kDouble);
    at::Tensor y = torch::tensor({0.0, -1.0, 0.0}, torch::kDouble);
    at::Tensor R = torch::stack({torch::cross(y, z, 0), y, z});
    if (c == 1 && o.camera_tilt_deg() != 0) {  // pitched down about the camera's own x axis
      const double a = o.camera_tilt_deg() * M_PI / 180.0;
      at::Tensor pitch = torch::tensor({1.0, 0.0, 0.0, 0.0, std::cos(a), -std::sin(a), 0.0, std::sin(a), std::cos(a)},
                                       torch::kDouble).view({3, 3});
      R = torch::matmul(pitch, R);
    }
    at::Tensor P = c0 - d * z;
    at::Tensor t = -torch::matmul(R, P);
    R_out[c].copy_(R);
    t_out[c].copy_(t);
    auto rows = [](const at::Tensor& m) {
      nlohmann::json a = nlohmann::json::array();
      for (int64_t i = 0; i < m.size(0); ++i) {
        nlohmann::json r = nlohmann::json::array();
        for (int64_t j = 0; j < m.size(1); ++j) r.push_back(m[i][j].item<double>());
        a.push_back(r);
      }
      return a;
    };
    cams.push_back({{"name", "cam" + std::to_string(c)}, {"width", W}, {"height", H}, {"K", rows(K)}, {"R", rows(R)},
                    {"t", {t[0].item<double>(), t[1].item<double>(), t[2].item<double>()}}});
  }
  return cams;
}
}  // namespace

std::string make_synthetic_ipi(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& o) {
  SMPLCAP_CHECK(o.count() >= 1, ConfigError, "make-synthetic-data --format ipi: count (frames) must be >= 1, got ",
                o.count());
  SMPLCAP_CHECK(o.sequences() >= 1, ConfigError, "make-synthetic-data --format ipi: sequences must be >= 1, got ",
                o.sequences());
  SMPLCAP_CHECK(model.num_joints() == 24, ConfigError,
                "make-synthetic-data --format ipi needs a 24-joint SMPL model, got ", model.num_joints(), " joints");
  const bool scripted = std::find(complex_motions().begin(), complex_motions().end(), o.motion()) != complex_motions().end();
  SMPLCAP_CHECK(o.motion() == "random" || o.motion() == "arm_raise" || o.motion() == "arm_raise_fast" || scripted, ConfigError,
                "make-synthetic-data --format ipi: motion must be 'random', 'arm_raise', 'arm_raise_fast', "
                "'crossing_arms', 'kneel', 'jump' or 'walk', got '", o.motion(), "'");
  SMPLCAP_CHECK(std::isfinite(o.subject_offset_x()) && std::isfinite(o.subject_offset_z()) && std::isfinite(o.subject_yaw_deg()) &&
                    std::abs(o.subject_offset_x()) < 0.5 * o.distance_min() && std::abs(o.subject_offset_z()) < 0.5 * o.distance_min(),
                ConfigError, "make-synthetic-data --format ipi: the subject offset must be finite and within half the camera distance");
  fs::create_directories(out_dir);
  std::mt19937_64 rng(o.seed());
  const int64_t T = o.count(), S = o.sequences();
  constexpr int kCams = 2, kFirstFrame = 1;
  const int W = o.width(), H = o.height();
  const double d = 0.5 * (o.distance_min() + o.distance_max());
  render::PinholeCamera cam{o.focal(), o.focal(), 0.5 * (W - 1), 0.5 * (H - 1)};
  at::Tensor K =
      torch::tensor({o.focal(), 0.0, cam.cx, 0.0, o.focal(), cam.cy, 0.0, 0.0, 1.0}, torch::kDouble).view({3, 3});
  at::Tensor colors = render::body_colors(model);
  const std::vector<int64_t>& parents = model.parents();
  const auto f64 = torch::kDouble;
  at::Tensor all_pose = torch::zeros({S, T, 72}, f64), all_betas = torch::zeros({S, 10}, f64),
             all_transl = torch::zeros({S, T, 3}, f64), all_height = torch::zeros({S}, f64),
             all_R = torch::zeros({S, kCams, 3, 3}, f64), all_t = torch::zeros({S, kCams, 3}, f64);
  std::vector<at::Tensor> gt3, gt2;
  Progress progress("rendering ipi", S * T, "frame");
  char name[64];
  for (int64_t s = 0; s < S; ++s) {
    std::snprintf(name, sizeof(name), "subject%02lld", static_cast<long long>(s + 1));
    const std::string seq = name;
    const fs::path dir = fs::path(out_dir) / seq;
    // Subject: shape and motion (world: SMPL's y up, facing +z; a slow yaw and sideways sway).
    at::Tensor betas = torch::zeros({1, 10});
    {
      std::normal_distribution<double> g(0, 0.7);
      for (int k = 0; k < 10; ++k) betas[0][k] = std::clamp(g(rng), -2.0, 2.0);
    }
    // Scripted tasks (the arm raise and the complex ones) on a plain background; "random" elsewhere.
    const bool arm_raise = o.motion() == "arm_raise" || o.motion() == "arm_raise_fast" || scripted;
    ScriptedMotion script;
    if (scripted) script = complex_motion(o.motion(), T);
    at::Tensor pose = scripted    ? script.pose.to(torch::kFloat)
                      : arm_raise ? arm_raise_motion(T, o.motion() == "arm_raise_fast")
                                  : smooth_motion(T, rng);
    const double phase = 2 * M_PI * std::uniform_real_distribution<double>(0, 1)(rng);
    const double yaw = o.subject_yaw_deg() * M_PI / 180.0;
    for (int64_t t = 0; t < T; ++t) {  // the root turns about y only (arm_raise: none but the facing)
      const double sway = arm_raise ? 0.0 : 0.3 * std::sin(0.05 * static_cast<double>(t) + phase);
      const double own = scripted ? script.pose[t][1].item<double>() : 0.0;  // a scripted turn (walk)
      pose[t].narrow(0, 0, 3).copy_(torch::tensor({0.0, yaw + sway + own, 0.0}));
    }
    body::SMPLInput rest_in;
    rest_in.betas = betas.to(model.dtype());
    body::SMPLOutput rest = model.forward(rest_in);
    at::Tensor rest_joints = rest.joints[0].to(torch::kDouble), rest_verts = rest.vertices[0].to(torch::kDouble);
    at::Tensor rest_kp = rest.keypoints[0].to(torch::kDouble);
    const double floor_y = -rest_verts.select(1, 1).min().item<double>();
    at::Tensor transl = torch::zeros({T, 3}, torch::kDouble);
    for (int64_t t = 0; t < T; ++t) {
      transl[t][0] = arm_raise ? 0.0 : 0.3 * std::sin(0.03 * static_cast<double>(t));
      transl[t][1] = floor_y;
      transl[t][0] += o.subject_offset_x();
      transl[t][2] = o.subject_offset_z();
    }
    if (scripted) {
      // The script's path (turned with the subject) and floor contact: in every frame the lowest
      // vertex on the floor, raised by the script's lift (a jump's flight).
      const double c = std::cos(yaw), sn = std::sin(yaw);
      body::SMPLInput pin;
      pin.pose = pose.to(model.dtype());
      pin.betas = betas.expand({T, 10}).to(model.dtype());
      at::Tensor low = model.forward(pin).vertices.select(2, 1).amin(1).to(torch::kDouble);  // [T]
      for (int64_t t = 0; t < T; ++t) {
        const double px = script.path[t][0].item<double>(), pz = script.path[t][2].item<double>();
        transl[t][0] = o.subject_offset_x() + c * px + sn * pz;
        transl[t][2] = o.subject_offset_z() - sn * px + c * pz;
        transl[t][1] = -low[t].item<double>() + script.lift[t].item<double>();
      }
    }
    body::SMPLInput in;
    in.pose = pose.to(model.dtype());
    in.betas = betas.expand({T, 10}).to(model.dtype());
    in.transl = transl.to(model.dtype());
    body::SMPLOutput out = model.forward(in);
    at::Tensor joints = out.joints.to(torch::kDouble), rot = out.rot_mats.to(torch::kDouble);
    at::Tensor Rglob = out.transforms.to(torch::kDouble).narrow(2, 0, 3).narrow(3, 0, 3);  // [T, 24, 3, 3]
    at::Tensor head_top_offset = rest_kp[body::keypoint::kHeadTop] - rest_joints[body::smpl_joint::kHead];
    at::Tensor world = ipi_ground_truth(joints, Rglob, head_top_offset);
    io::BvhWriteOptions wo;
    wo.precision(6);
    io::write_bvh(ipi_bvh(joints, rot, rest_joints, head_top_offset, parents, T), (dir / "motion.bvh").string(), wo);
    // Cameras on a horizontal circle around the body centre, looking at it (image y down).
    // (The centre point: where the subject would stand without subject_offset.)
    at::Tensor centre_shift = torch::tensor({o.subject_offset_x(), 0.0, o.subject_offset_z()}, torch::kDouble);
    at::Tensor c0 = (rest_kp.narrow(0, 0, 14).amax(0) + rest_kp.narrow(0, 0, 14).amin(0)) / 2 + transl[0] - centre_shift;
    const nlohmann::json cams = ipi_cameras(c0, d, K, W, H, o, all_R[s], all_t[s]);
    at::Tensor height = model.height(betas.to(model.dtype())).to(torch::kDouble);
    nlohmann::json subject = {{"subject", seq}, {"height_m", height[0].item<double>()}, {"first_frame", kFirstFrame},
                              {"cameras", cams}};
    write_file_atomically((dir / "subject.json").string(), subject.dump(2) + "\n");
    // Frames and the labels read_ipi must give back, camera by camera.
    std::vector<cv::Mat> backgrounds;
    for (int c = 0; c < kCams; ++c) backgrounds.push_back(arm_raise ? plain_background(W, H) : make_background(W, H, rng));
    at::Tensor vertices = out.vertices.to(torch::kDouble);
    // The floor (y = 0 around the subject) is drawn with the body as one mesh, so it is occluded right.
    FloorMesh floor;
    at::Tensor faces = model.faces(), face_colors = colors;
    if (o.floor()) {
      floor = floor_mesh(transl[0][0].item<double>(), transl[0][2].item<double>(), 2.5, 10);
      faces = torch::cat({model.faces().to(torch::kLong), floor.faces + model.num_vertices()});
      face_colors = torch::cat({colors.to(torch::kFloat), floor.colors});
    }
    for (int c = 0; c < kCams; ++c) {
      at::Tensor R = all_R[s][c], t = all_t[s][c];
      at::Tensor Xc = torch::matmul(world.narrow(2, 0, 3), R.t()) + t;  // [T, 19, 3]
      at::Tensor present = world.select(2, 3).unsqueeze(2);
      at::Tensor uv = torch::matmul(Xc, K.t());
      uv = uv.narrow(2, 0, 2) / torch::where(present > 0, uv.narrow(2, 2, 1), torch::ones_like(present));
      at::Tensor vis = (present.squeeze(2) > 0) & (Xc.select(2, 2) > 0) & (uv.select(2, 0) >= 0) &
                       (uv.select(2, 0) <= W - 1) & (uv.select(2, 1) >= 0) & (uv.select(2, 1) <= H - 1);
      at::Tensor v2 = vis.to(torch::kDouble).unsqueeze(2);
      gt3.push_back(torch::cat({Xc * present, present}, 2));
      gt2.push_back(torch::cat({uv * v2, v2}, 2));
      for (int64_t f = 0; f < T; ++f) {
        at::Tensor v = torch::matmul(o.floor() ? torch::cat({vertices[f], floor.vertices}) : vertices[f], R.t()) + t;
        render::RenderOutput r =
            render::render_mesh(to_tensor_rgb(backgrounds[static_cast<size_t>(c)]), v, faces, face_colors, cam);
        std::snprintf(name, sizeof(name), "frame_%06lld.jpg", static_cast<long long>(f + kFirstFrame));
        write_jpeg((dir / "frames" / ("cam" + std::to_string(c)) / name).string(), r.image, o.jpeg_quality());
        if (c == kCams - 1) progress.advance();
      }
    }
    all_pose[s].copy_(pose);
    all_betas[s].copy_(betas[0]);
    all_transl[s].copy_(transl);
    all_height[s] = height[0];
  }
  const std::string gt = (fs::path(out_dir) / "ground_truth.npz").string();
  io::write_npz(gt, std::map<std::string, at::Tensor>{
                        {"keypoints3d", torch::cat(gt3)}, {"keypoints2d", torch::cat(gt2)}, {"pose", all_pose},
                        {"betas", all_betas}, {"transl", all_transl}, {"height", all_height}, {"R", all_R},
                        {"t", all_t}, {"K", torch::stack({K, K})}});
  log_info("make-synthetic-data: wrote ", S, " iPi-style sequences of ", T, " frames x ", kCams, " cameras to ",
           out_dir);
  return out_dir;
}

}  // namespace smplcap::data
