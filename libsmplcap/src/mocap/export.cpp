// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/mocap/export.h"

#include <sys/wait.h>
#include <unistd.h>

#include <torch/types.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::mocap {

namespace {
namespace fs = std::filesystem;
using Quat = std::array<double, 4>;  // x, y, z, w

Quat matrix_to_quat(const double* m) {  // row-major 3×3, Shepperd's method
  Quat q;
  const double tr = m[0] + m[4] + m[8];
  if (tr > 0) {
    const double s = 2 * std::sqrt(tr + 1);
    q = {(m[7] - m[5]) / s, (m[2] - m[6]) / s, (m[3] - m[1]) / s, 0.25 * s};
  } else if (m[0] > m[4] && m[0] > m[8]) {
    const double s = 2 * std::sqrt(1 + m[0] - m[4] - m[8]);
    q = {0.25 * s, (m[1] + m[3]) / s, (m[2] + m[6]) / s, (m[7] - m[5]) / s};
  } else if (m[4] > m[8]) {
    const double s = 2 * std::sqrt(1 + m[4] - m[0] - m[8]);
    q = {(m[1] + m[3]) / s, 0.25 * s, (m[5] + m[7]) / s, (m[2] - m[6]) / s};
  } else {
    const double s = 2 * std::sqrt(1 + m[8] - m[0] - m[4]);
    q = {(m[2] + m[6]) / s, (m[5] + m[7]) / s, 0.25 * s, (m[3] - m[1]) / s};
  }
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& x : q) x /= n;
  return q;
}

Quat slerp(Quat a, Quat b, double t) {
  double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (d < 0) {
    for (double& x : b) x = -x;
    d = -d;
  }
  Quat q;
  if (d > 0.9999995) {
    for (int i = 0; i < 4; ++i) q[static_cast<size_t>(i)] = a[static_cast<size_t>(i)] + t * (b[static_cast<size_t>(i)] - a[static_cast<size_t>(i)]);
  } else {
    const double th = std::acos(d), s = std::sin(th);
    const double wa = std::sin((1 - t) * th) / s, wb = std::sin(t * th) / s;
    for (size_t i = 0; i < 4; ++i) q[i] = wa * a[i] + wb * b[i];
  }
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& x : q) x /= n;
  return q;
}

// Local rotations [T, 24, 3, 3] float64 (contiguous, CPU) of poses [T, 72].
at::Tensor local_rotations(const at::Tensor& poses) {
  const int64_t T = poses.size(0);
  return geometry::batch_rodrigues(poses.to(torch::kCPU, torch::kDouble).reshape({T * 24, 3})).view({T, 24, 3, 3}).contiguous();
}

void check_motion(const body::SMPL& model, const at::Tensor& betas, const at::Tensor& poses, const at::Tensor& transl,
                  double fps, const char* what) {
  SMPLCAP_CHECK(model.num_joints() == body::kNumSmplJoints, ConfigError, what, ": the body model (",
                model.source().empty() ? std::string("built in memory") : model.source(), ") has ", model.num_joints(),
                " joints; export needs SMPL's 24 (--model / body=)");
  SMPLCAP_CHECK(poses.defined() && poses.dim() == 2 && poses.size(1) == 72 && poses.size(0) >= 1, ConfigError, what,
                ": poses should be [T, 72] with T >= 1");
  SMPLCAP_CHECK(transl.defined() && transl.dim() == 2 && transl.size(0) == poses.size(0) && transl.size(1) == 3,
                ConfigError, what, ": transl (the root motion) should be [T, 3] with T = ", poses.size(0));
  SMPLCAP_CHECK(betas.defined() && betas.dim() == 2, ConfigError, what, ": betas should be [1|T, S]");
  SMPLCAP_CHECK(std::isfinite(fps) && fps > 0, ConfigError, what, ": fps should be positive, got ", fps);
  SMPLCAP_CHECK(torch::isfinite(poses).all().item<bool>() && torch::isfinite(transl).all().item<bool>(), ConfigError,
                what, ": poses and the root motion must be finite");
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

std::pair<at::Tensor, at::Tensor> resample_motion(const at::Tensor& poses_in, const at::Tensor& transl_in, double fps_in,
                                                  double fps_out) {
  SMPLCAP_CHECK(std::isfinite(fps_in) && fps_in > 0 && std::isfinite(fps_out) && fps_out > 0, ConfigError,
                "resample: fps should be positive, got ", fps_in, " and ", fps_out);
  SMPLCAP_CHECK(poses_in.dim() == 2 && poses_in.size(1) == 72 && poses_in.size(0) >= 1, ConfigError,
                "resample: poses should be [T, 72]");
  SMPLCAP_CHECK(transl_in.dim() == 2 && transl_in.size(0) == poses_in.size(0) && transl_in.size(1) == 3, ConfigError,
                "resample: transl should be [T, 3]");
  if (std::abs(fps_in - fps_out) < 1e-9 * fps_in) return {poses_in, transl_in};
  const int64_t T = poses_in.size(0);
  const double duration = static_cast<double>(T - 1) / fps_in;
  const int64_t T2 = static_cast<int64_t>(std::floor(duration * fps_out + 1e-9)) + 1;
  at::Tensor R = local_rotations(poses_in);
  at::Tensor tr = transl_in.to(torch::kCPU, torch::kDouble).contiguous();
  const double* Rp = R.data_ptr<double>();
  const double* tp = tr.data_ptr<double>();
  std::vector<Quat> q(static_cast<size_t>(T * 24));
  for (int64_t i = 0; i < T * 24; ++i) q[static_cast<size_t>(i)] = matrix_to_quat(Rp + 9 * i);
  at::Tensor out = torch::empty({T2, 24, 3, 3}, torch::kDouble);
  at::Tensor tout = torch::empty({T2, 3}, torch::kDouble);
  double* op = out.data_ptr<double>();
  double* top = tout.data_ptr<double>();
  for (int64_t k = 0; k < T2; ++k) {
    const double x = static_cast<double>(k) * fps_in / fps_out;
    int64_t i = std::min<int64_t>(static_cast<int64_t>(std::floor(x + 1e-9)), T - 1);
    double a = std::clamp(x - static_cast<double>(i), 0.0, 1.0);
    if (i == T - 1) a = 0;
    const int64_t i1 = std::min(i + 1, T - 1);
    for (int c = 0; c < 3; ++c) top[3 * k + c] = (1 - a) * tp[3 * i + c] + a * tp[3 * i1 + c];
    for (int64_t j = 0; j < 24; ++j) {
      const Quat s = slerp(q[static_cast<size_t>(i * 24 + j)], q[static_cast<size_t>(i1 * 24 + j)], a);
      const double X = s[0], Y = s[1], Z = s[2], W = s[3];
      double* m = op + 9 * (k * 24 + j);
      m[0] = 1 - 2 * (Y * Y + Z * Z), m[1] = 2 * (X * Y - Z * W), m[2] = 2 * (X * Z + Y * W);
      m[3] = 2 * (X * Y + Z * W), m[4] = 1 - 2 * (X * X + Z * Z), m[5] = 2 * (Y * Z - X * W);
      m[6] = 2 * (X * Z - Y * W), m[7] = 2 * (Y * Z + X * W), m[8] = 1 - 2 * (X * X + Y * Y);
    }
  }
  at::Tensor poses = geometry::rotation_matrix_to_axis_angle(out.view({T2 * 24, 3, 3})).view({T2, 72});
  return {poses.to(poses_in.device()), tout.to(transl_in.device())};
}

io::Bvh motion_to_retarget_bvh(const body::SMPL& model, const at::Tensor& betas_in, const at::Tensor& poses_in,
                               const at::Tensor& transl_in, double fps, const ExportOptions& o) {
  check_motion(model, betas_in, poses_in, transl_in, fps, "BVH export");
  const std::string unit = o.unit().empty() ? std::string("cm") : o.unit();
  SMPLCAP_CHECK(unit == "cm" || unit == "m", ConfigError, "BVH export: unit should be \"cm\" or \"m\", got \"", unit, "\"");
  SMPLCAP_CHECK(o.rest_pose() == "smpl" || o.rest_pose() == "tpose", ConfigError,
                "BVH export: rest_pose should be \"smpl\" or \"tpose\", got \"", o.rest_pose(), "\"");
  const auto& names = body::bone_names(o.naming());
  io::Bvh bvh = smpl_motion_to_bvh(model, betas_in, poses_in, transl_in,
                                   BvhExportOptions().order(o.order()).unit(unit).fps(fps));
  const auto& smpl_names = body::smpl_joint_names();
  std::vector<int64_t> smpl_of(bvh.joints.size());  // BVH joint → SMPL joint
  for (size_t k = 0; k < bvh.joints.size(); ++k)
    smpl_of[k] = std::find(smpl_names.begin(), smpl_names.end(), bvh.joints[k].name) - smpl_names.begin();
  if (o.rest_pose() == "tpose") {
    const double scale = 1.0 / unit_scale(unit);
    body::SMPLInput rin;
    rin.betas = betas_in.to(torch::kDouble).mean(0, true).to(model.dtype());
    at::Tensor r = model.forward_joints(rin).joints[0].to(torch::kCPU, torch::kDouble);
    at::Tensor Tl = body::smpl_tpose_rotations(r);  // local T-pose rotations
    const auto& parents = model.parents();
    std::vector<at::Tensor> Q(24);
    for (size_t j = 0; j < 24; ++j)
      Q[j] = parents[j] < 0 ? Tl[static_cast<int64_t>(j)] : torch::matmul(Q[static_cast<size_t>(parents[j])], Tl[static_cast<int64_t>(j)]);
    at::Tensor R = local_rotations(poses_in);
    const auto offsets = bvh.channel_offsets();
    at::Tensor motion = bvh.motion.clone();
    std::string order = o.order();
    for (auto& ch : order) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    for (size_t k = 0; k < bvh.joints.size(); ++k) {
      const int64_t j = smpl_of[k];
      const int64_t p = parents[static_cast<size_t>(j)];
      const at::Tensor Qp = p < 0 ? torch::eye(3, torch::kDouble) : Q[static_cast<size_t>(p)];
      if (p >= 0) {
        at::Tensor off = torch::matmul(Qp, r[j] - r[p]) * scale;
        for (int c = 0; c < 3; ++c) bvh.joints[k].offset[static_cast<size_t>(c)] = off[c].item<double>();
      }
      // R'_j = Q_p · R_j · Q_jᵀ, written where the joint's rotation channels are.
      at::Tensor Rn = torch::matmul(torch::matmul(Qp, R.select(1, j)), Q[static_cast<size_t>(j)].t());
      at::Tensor e = geometry::unwrap_euler(geometry::matrix_to_euler(Rn, order));
      const int64_t first = offsets[k] + (j == 0 ? 3 : 0);
      motion.narrow(1, first, 3).copy_(e);
    }
    for (auto& es : bvh.end_sites) {
      const int64_t j = smpl_of[static_cast<size_t>(es.parent)];
      at::Tensor off = torch::matmul(Q[static_cast<size_t>(j)],
                                     torch::tensor({es.offset[0], es.offset[1], es.offset[2]}, torch::kDouble));
      for (int c = 0; c < 3; ++c) es.offset[static_cast<size_t>(c)] = off[c].item<double>();
    }
    bvh.motion = motion;
  }
  for (size_t k = 0; k < bvh.joints.size(); ++k) bvh.joints[k].name = names[static_cast<size_t>(smpl_of[k])];
  bvh.validate("BVH export");
  return bvh;
}

io::GltfScene motion_to_gltf(const body::SMPL& model, const at::Tensor& betas_in, const at::Tensor& poses_in,
                             const at::Tensor& transl_in, double fps, const ExportOptions& o) {
  check_motion(model, betas_in, poses_in, transl_in, fps, "glb export");
  const auto& names = body::bone_names(o.naming());
  body::SMPLInput rin;
  rin.betas = betas_in.to(torch::kDouble).mean(0, true).to(model.dtype());
  body::SMPLOutput rest = model.forward(rin);
  at::Tensor r = rest.joints[0].to(torch::kCPU, torch::kDouble).contiguous();
  at::Tensor v = rest.vertices[0].to(torch::kCPU, torch::kDouble).contiguous();
  at::Tensor faces = model.faces().to(torch::kCPU, torch::kLong).contiguous();
  const auto& parents = model.parents();
  io::GltfScene s;
  s.generator = "smplcap (mocap/export.h)";
  for (int64_t j = 0; j < 24; ++j) {
    io::GltfNode n;
    n.name = names[static_cast<size_t>(j)];
    n.parent = static_cast<int>(parents[static_cast<size_t>(j)]);
    at::Tensor off = n.parent < 0 ? r[j] : r[j] - r[n.parent];
    for (int c = 0; c < 3; ++c) n.translation[static_cast<size_t>(c)] = static_cast<float>(off[c].item<double>());
    s.nodes.push_back(n);
    s.skin_joints.push_back(static_cast<int>(j));
    // module-deps: not a joint table (the 4×4 identity, column-major; translate(−r_j) below)
    std::array<float, 16> ibm{{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}};
    for (int c = 0; c < 3; ++c) ibm[static_cast<size_t>(12 + c)] = static_cast<float>(-r[j][c].item<double>());
    s.inverse_bind_matrices.insert(s.inverse_bind_matrices.end(), ibm.begin(), ibm.end());
  }
  // Mesh: positions, area-weighted normals, top-4 weights renormalised.
  const int64_t N = v.size(0), F = faces.size(0);
  const double* vp = v.data_ptr<double>();
  const int64_t* fp = faces.data_ptr<int64_t>();
  s.mesh.name = "body";
  s.mesh.positions.resize(static_cast<size_t>(N * 3));
  for (int64_t i = 0; i < N * 3; ++i) s.mesh.positions[static_cast<size_t>(i)] = static_cast<float>(vp[i]);
  std::vector<double> nrm(static_cast<size_t>(N * 3), 0.0);
  for (int64_t f = 0; f < F; ++f) {
    const int64_t a = fp[3 * f], b = fp[3 * f + 1], c = fp[3 * f + 2];
    SMPLCAP_CHECK(a >= 0 && a < N && b >= 0 && b < N && c >= 0 && c < N, ConfigError, "glb export: the body model's face ",
                  f, " indexes a vertex out of range");
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) e1[k] = vp[3 * b + k] - vp[3 * a + k], e2[k] = vp[3 * c + k] - vp[3 * a + k];
    const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (int64_t idx : {a, b, c})
      for (int k = 0; k < 3; ++k) nrm[static_cast<size_t>(3 * idx + k)] += cr[k];
    for (int64_t idx : {a, b, c}) s.mesh.indices.push_back(static_cast<uint32_t>(idx));
  }
  s.mesh.normals.resize(static_cast<size_t>(N * 3));
  for (int64_t i = 0; i < N; ++i) {
    double* n = &nrm[static_cast<size_t>(3 * i)];
    double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len < 1e-20) n[0] = 0, n[1] = 1, n[2] = 0, len = 1;
    for (int k = 0; k < 3; ++k) s.mesh.normals[static_cast<size_t>(3 * i + k)] = static_cast<float>(n[k] / len);
  }
  at::Tensor W = model.lbs_weights().to(torch::kCPU, torch::kDouble).contiguous();
  auto top = W.topk(4, 1);
  at::Tensor tw = std::get<0>(top).clamp_min(0).contiguous(), ti = std::get<1>(top).contiguous();
  const double* twp = tw.data_ptr<double>();
  const int64_t* tip = ti.data_ptr<int64_t>();
  for (int64_t i = 0; i < N; ++i) {
    const double sum = twp[4 * i] + twp[4 * i + 1] + twp[4 * i + 2] + twp[4 * i + 3];
    SMPLCAP_CHECK(sum > 0, ConfigError, "glb export: vertex ", i, " of the body model has no skinning weight");
    float acc = 0;
    for (int k = 0; k < 4; ++k) {
      float w = k < 3 ? static_cast<float>(twp[4 * i + k] / sum) : 1.0f - acc;
      if (w < 0) w = 0;
      acc += w;
      s.mesh.weights.push_back(w);
      s.mesh.joints.push_back(w > 0 ? static_cast<uint16_t>(tip[4 * i + k]) : 0);
    }
  }
  // Animation: local quaternions of every joint, the root's translation (rest pelvis + transl).
  const int64_t T = poses_in.size(0);
  at::Tensor R = local_rotations(poses_in);
  at::Tensor tr = (transl_in.to(torch::kCPU, torch::kDouble) + r[0]).contiguous();
  const double* Rp = R.data_ptr<double>();
  for (int64_t k = 0; k < T; ++k) s.times.push_back(static_cast<float>(static_cast<double>(k) / fps));
  for (int64_t j = 0; j < 24; ++j) {
    io::GltfChannel c{static_cast<int>(j), "rotation", {}};
    Quat prev{{0, 0, 0, 1}};
    for (int64_t k = 0; k < T; ++k) {
      Quat q = matrix_to_quat(Rp + 9 * (k * 24 + j));
      if (q[0] * prev[0] + q[1] * prev[1] + q[2] * prev[2] + q[3] * prev[3] < 0)
        for (double& x : q) x = -x;  // the same rotation, on the short arc from the previous key
      prev = q;
      for (double x : q) c.values.push_back(static_cast<float>(x));
    }
    s.channels.push_back(c);
  }
  io::GltfChannel root{0, "translation", {}};
  const double* tp = tr.data_ptr<double>();
  for (int64_t i = 0; i < T * 3; ++i) root.values.push_back(static_cast<float>(tp[i]));
  s.channels.push_back(root);
  if (o.pose_correctives()) {
    // Morph target k = posedirs row k (N·3); its weight at frame t = SMPL's pose feature k.
    at::Tensor P = model.posedirs().to(torch::kCPU, torch::kFloat).contiguous();
    SMPLCAP_CHECK(P.dim() == 2 && P.size(0) == 23 * 9 && P.size(1) == N * 3, ConfigError,
                  "glb export: the body model's posedirs should be [207, N·3], got ", P.sizes());
    const float* pp = P.data_ptr<float>();
    for (int64_t k = 0; k < P.size(0); ++k) s.mesh.morph_targets.emplace_back(pp + k * N * 3, pp + (k + 1) * N * 3);
    io::GltfChannel wc{-1, "weights", {}};
    wc.values.reserve(static_cast<size_t>(T * 207));
    for (int64_t k = 0; k < T; ++k)
      for (int64_t j = 1; j < 24; ++j)
        for (int e = 0; e < 9; ++e)
          wc.values.push_back(static_cast<float>(Rp[9 * (k * 24 + j) + e] - (e % 4 == 0 ? 1.0 : 0.0)));
    s.channels.push_back(wc);
  }
  s.validate("glb export");
  return s;
}

std::string find_blender(const std::string& hint) {
  std::string b = hint;
  if (b.empty()) {
    const char* env = std::getenv("SMPLCAP_BLENDER");
    b = env && *env ? env : "blender";
  }
  if (b.find('/') != std::string::npos) return access(b.c_str(), X_OK) == 0 ? b : std::string();
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const std::string p = (dir.empty() ? std::string(".") : dir) + "/" + b;
    if (access(p.c_str(), X_OK) == 0 && fs::is_regular_file(p)) return p;
  }
  return "";
}

namespace {
// Runs argv, its stdout and stderr into `log`; returns the exit status (-1 when it could not start).
int run_process(const std::vector<std::string>& argv, const std::string& log) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    FILE* f = std::freopen(log.c_str(), "w", stdout);
    if (f) dup2(fileno(stdout), fileno(stderr));
    execvp(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

constexpr const char* kBlenderFbxScript = R"PY(
import sys
import numpy
numpy.bool = bool  # Blender 3.4's glTF importer uses np.bool, gone since numpy 1.24 (Debian 12)
import bpy
src, dst, fps = sys.argv[sys.argv.index('--') + 1:][:3]
fps = float(fps)
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = max(1, round(fps))
scene.render.fps_base = scene.render.fps / fps
bpy.ops.import_scene.gltf(filepath=src)
# The importer leaves shape-key sliders at 0..1, which clamps SMPL's pose-corrective weights (R - I,
# in [-2, 1]) and so the values the FBX exporter bakes: open them to Blender's limits.
for mesh in bpy.data.meshes:
    if mesh.shape_keys:
        for kb in mesh.shape_keys.key_blocks:
            kb.slider_min, kb.slider_max = -10.0, 10.0
# Bake exactly the animation's frames (the glTF importer keys time 0 at frame 0; the scene's default
# range 1..250 would drop the first frame and add still ones).
ranges = [a.frame_range for a in bpy.data.actions]
if ranges:
    scene.frame_start = int(round(min(r[0] for r in ranges)))
    scene.frame_end = int(round(max(r[1] for r in ranges)))
bpy.ops.export_scene.fbx(filepath=dst, add_leaf_bones=False, bake_anim=True, bake_anim_use_all_actions=False,
                         bake_anim_use_nla_strips=False, bake_anim_simplify_factor=0.0)
print('smplcap: FBX written')
)PY";

void write_fbx(const io::GltfScene& scene, const std::string& path, double fps, const std::string& blender_hint) {
  const std::string blender = find_blender(blender_hint);
  SMPLCAP_CHECK(!blender.empty(), ConfigError, "FBX export needs Blender (",
                blender_hint.empty() ? std::string("`blender` on PATH or $SMPLCAP_BLENDER") : blender_hint,
                " not found): there is no open FBX writer, so smplcap drives Blender's own exporter. Install it "
                "(`apt-get install blender`, or ./dev.sh deps), pass its path (--blender / blender=), or export "
                "--format glb, which Blender, Maya (with its glTF plug-in), Unity and Unreal import");
  write_atomically(path, [&](const std::string& tmp) {
    const fs::path dir = fs::path(tmp).parent_path() / (fs::path(tmp).filename().string() + ".d");
    fs::create_directories(dir);
    struct Cleanup {
      fs::path d;
      ~Cleanup() {
        std::error_code ec;
        fs::remove_all(d, ec);
      }
    } cleanup{dir};
    const std::string glb = (dir / "motion.glb").string(), fbx = (dir / "motion.fbx").string(),
                      log = (dir / "blender.log").string();
    io::write_glb(scene, glb);
    std::ostringstream f;
    f.precision(17);
    f << fps;
    const int rc = run_process({blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python-expr",
                                kBlenderFbxScript, "--", glb, fbx, f.str()},
                               log);
    std::string out;
    try {
      out = read_file(log);
    } catch (const Error&) {
    }
    if (out.size() > 2000) out = out.substr(out.size() - 2000);
    SMPLCAP_CHECK(rc == 0 && fs::exists(fbx), IoError, path, ": Blender (", blender, ") failed to write the FBX (exit ",
                  rc, "); its output ends:\n", out);
    fs::rename(fbx, tmp);
  });
}
}  // namespace

ExportSummary export_result(const body::SMPL& model, const io::CaptureResult& r, const std::string& path,
                            const ExportOptions& o) {
  const std::string what = r.source.empty() ? std::string("capture result") : r.source;
  std::string format = lower(o.format());
  if (format.empty()) {
    const std::string ext = file_extension(path);
    format = ext.empty() ? std::string() : ext.substr(1);
  }
  SMPLCAP_CHECK(format == "glb" || format == "bvh" || format == "fbx", ConfigError,
                "export: format should be glb, bvh or fbx (--format / format=), got \"", format.empty() ? o.format() : format,
                "\"", o.format().empty() ? smplcap::str(" from the extension of ", path) : std::string());
  body::bone_names(o.naming());  // refuse an unknown naming before any work
  SMPLCAP_CHECK(o.rest_pose() == "smpl" || o.rest_pose() == "tpose", ConfigError,
                "export: rest_pose should be \"smpl\" or \"tpose\" (--rest-pose / rest_pose=), got \"", o.rest_pose(), "\"");
  SMPLCAP_CHECK(o.unit().empty() || o.unit() == "cm" || o.unit() == "m", ConfigError,
                "export: unit should be \"cm\" or \"m\" (--unit / unit=), got \"", o.unit(), "\"");
  SMPLCAP_CHECK(format == "bvh" || o.unit().empty() || o.unit() == "m", ConfigError, "export: unit \"", o.unit(),
                "\" is for BVH; ", format, " is written in metres (glTF's unit)");
  SMPLCAP_CHECK(format == "bvh" || o.rest_pose() == "smpl", ConfigError, "export: rest_pose \"tpose\" is for BVH; ", format,
                " binds the mesh in SMPL's rest pose (--rest-pose smpl)");
  SMPLCAP_CHECK(o.fps() == 0 || (std::isfinite(o.fps()) && o.fps() > 0), ConfigError,
                "export: fps should be positive (--fps / fps=; 0 = the clip's), got ", o.fps());
  SMPLCAP_CHECK(model.num_joints() == body::kNumSmplJoints, ConfigError, "export: the body model (",
                model.source().empty() ? std::string("built in memory") : model.source(), ") has ", model.num_joints(),
                " joints; export needs SMPL's 24 (--model / body=)");
  SMPLCAP_CHECK(r.num_frames() >= 1, ConfigError, what, ": no frames, so no motion to export");
  SMPLCAP_CHECK(!path.empty(), ConfigError, "export: the output path (--out / path=) is empty");
  const fs::path parent = fs::path(path).parent_path();
  SMPLCAP_CHECK(!fs::is_directory(path), IoError, path, ": is a folder; pass a file path (--out / path=)");
  SMPLCAP_CHECK(parent.empty() || !fs::exists(parent) || fs::is_directory(parent), IoError, path, ": ", parent.string(),
                " is not a folder (--out / path=)");
  WorldMotion w = world_motion(model, r, o.root());
  SMPLCAP_CHECK(w.transl.defined() && w.transl.size(0) == r.num_frames() && torch::isfinite(w.transl).all().item<bool>(),
                ConfigError, what, ": no root motion could be recovered ('cameras' give no finite translation)");
  const double fps = o.fps() > 0 ? o.fps() : w.fps;
  auto [poses, transl] = resample_motion(w.poses, w.transl, w.fps, fps);
  ExportSummary sum;
  sum.path = path;
  sum.format = format;
  sum.num_frames = poses.size(0);
  sum.fps = fps;
  if (format == "bvh") {
    io::Bvh b = motion_to_retarget_bvh(model, w.betas, poses, transl, fps, o);
    io::write_bvh(b, path, io::BvhWriteOptions().precision(o.precision()));
  } else {
    io::GltfScene s = motion_to_gltf(model, w.betas, poses, transl, fps, o);
    if (format == "glb") io::write_glb(s, path);
    else write_fbx(s, path, fps, o.blender());
  }
  return sum;
}

}  // namespace smplcap::mocap
