// SPDX-License-Identifier: BSD-3-Clause
// The floor, foot contacts and the world motion's quality (mocap/world.h).
#include "smplcap/mocap/world.h"

#include <torch/types.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/mocap/motion.h"

namespace smplcap::mocap {

namespace {
constexpr double kPi = 3.14159265358979323846;
using V3 = std::array<double, 3>;

V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 cross(const V3& a, const V3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Per-frame speed (m/s) of `x` [T, F, 3]: the larger of the steps to the previous and the next frame
// (one step at the ends), so a frame that jumps away and back is fast, as a central difference is not. [T, F].
at::Tensor speeds(const at::Tensor& x, double fps) {
  const int64_t T = x.size(0);
  if (T < 2) return torch::zeros({T, x.size(1)}, x.options());
  const at::Tensor step = (x.narrow(0, 1, T - 1) - x.narrow(0, 0, T - 1)).norm(2, -1);  // [T-1, F]
  at::Tensor v = torch::empty({T, x.size(1)}, x.options());
  v[0] = step[0];
  v[T - 1] = step[T - 2];
  if (T > 2) v.narrow(0, 1, T - 2).copy_(torch::maximum(step.narrow(0, 0, T - 2), step.narrow(0, 1, T - 2)));
  return v * fps;
}

void check_feet(const at::Tensor& feet, double fps, const char* what) {
  SMPLCAP_CHECK(feet.defined() && feet.dim() == 3 && feet.size(2) == 3, ConfigError, what,
                ": feet must be [T, F, 3] (metres, y up), got ", feet.defined() ? smplcap::str(feet.sizes()) : std::string("none"));
  SMPLCAP_CHECK(std::isfinite(fps) && fps > 0, ConfigError, what, ": fps must be > 0, got ", fps);
}
}  // namespace

at::Tensor Floor::height(const at::Tensor& points) const {
  SMPLCAP_CHECK(found, ConfigError, "Floor::height: no floor was found (", message, ")");
  const at::Tensor p = points.to(torch::kDouble);
  return (p * normal.to(p.device())).sum(-1) - offset;
}

Floor fit_floor(const at::Tensor& feet_in, double fps, const FloorOptions& o, const at::Tensor& visible) {
  check_feet(feet_in, fps, "fit_floor");
  const at::Tensor feet = feet_in.to(torch::kCPU, torch::kDouble).contiguous();
  const int64_t T = feet.size(0), F = feet.size(1);
  at::Tensor seen = torch::isfinite(feet).all(-1);
  if (visible.defined()) {
    SMPLCAP_CHECK(visible.dim() == 2 && visible.size(0) == T && visible.size(1) == F, ConfigError,
                  "fit_floor: visible must be [T, F] = [", T, ", ", F, "], got ", visible.sizes());
    seen = seen & (visible.to(torch::kCPU) != 0);
  }
  Floor fl;
  if (!seen.any().item<bool>()) {
    fl.message = "the feet are never seen (no ankle detected in any frame)";
    return fl;
  }
  const at::Tensor still = (speeds(torch::nan_to_num(feet), fps) < o.still_speed()) & seen;
  const at::Tensor pts_t = feet.index({still});  // [P, 3]
  fl.candidates = pts_t.size(0);
  if (fl.candidates < o.min_points()) {
    fl.message = smplcap::str("no foot rests long enough to find the floor (", fl.candidates, " resting foot samples, ",
                              o.min_points(), " needed; a foot rests when slower than ", o.still_speed(),
                              " m/s): nobody stands still, or the feet are hardly seen");
    return fl;
  }
  std::vector<V3> p(size_t(fl.candidates));
  const double* d = pts_t.contiguous().data_ptr<double>();
  for (size_t i = 0; i < p.size(); ++i) p[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
  const double cos_max = std::cos(o.max_tilt_deg() * kPi / 180.0);
  auto count = [&](const V3& n, double off, std::vector<char>* in) {
    int64_t c = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      const bool ok = std::abs(dot(n, p[i]) - off) < o.inlier_m();
      c += ok;
      if (in) (*in)[i] = ok;
    }
    return c;
  };
  // The level plane at the median height: the start (and the answer when no area is spanned).
  std::vector<double> ys;
  for (const auto& q : p) ys.push_back(q[1]);
  std::nth_element(ys.begin(), ys.begin() + std::ptrdiff_t(ys.size() / 2), ys.end());
  V3 best_n{0, 1, 0};
  double best_off = ys[ys.size() / 2];
  int64_t best = count(best_n, best_off, nullptr);
  std::mt19937_64 rng(uint64_t(o.seed()));
  std::uniform_int_distribution<size_t> pick(0, p.size() - 1);
  for (int64_t it = 0; it < o.iterations(); ++it) {
    const V3 &a = p[pick(rng)], &b = p[pick(rng)], &c = p[pick(rng)];
    V3 n = cross(sub(b, a), sub(c, a));
    const double len = std::sqrt(dot(n, n));
    if (len < 1e-6) continue;
    for (auto& v : n) v /= len;
    if (n[1] < 0) for (auto& v : n) v = -v;
    if (n[1] < cos_max) continue;
    const double off = dot(n, a);
    const int64_t k = count(n, off, nullptr);
    if (k > best) best = k, best_n = n, best_off = off;
  }
  // Least squares on the inliers: the smallest principal direction of their scatter.
  std::vector<char> in(p.size(), 0);
  count(best_n, best_off, &in);
  std::vector<double> sel;
  for (size_t i = 0; i < p.size(); ++i)
    if (in[i]) sel.insert(sel.end(), p[i].begin(), p[i].end());
  fl.inliers = int64_t(sel.size() / 3);
  at::Tensor X = torch::tensor(sel, torch::kDouble).view({-1, 3});
  const at::Tensor mean = X.mean(0);
  at::Tensor n = torch::tensor({0.0, 1.0, 0.0}, torch::kDouble);
  if (fl.inliers >= 3) {
    const auto svd = torch::linalg_svd(X - mean, false);
    const at::Tensor S = std::get<1>(svd) / std::sqrt(double(fl.inliers));
    const at::Tensor Vh = std::get<2>(svd);
    if (S[1].item<double>() >= o.min_spread_m()) {
      n = Vh[2].clone();
      if (n[1].item<double>() < 0) n = -n;
      fl.tilt_fitted = n[1].item<double>() >= cos_max;
      if (!fl.tilt_fitted) n = torch::tensor({0.0, 1.0, 0.0}, torch::kDouble);
    }
  }
  fl.found = true;
  fl.normal = n;
  fl.offset = fl.tilt_fitted ? (mean * n).sum().item<double>()
                             : X.select(1, 1).median().item<double>();
  fl.tilt_deg = std::acos(std::min(1.0, n[1].item<double>())) * 180.0 / kPi;
  return fl;
}

at::Tensor foot_contacts(const at::Tensor& feet_in, const Floor& floor, double fps, const ContactOptions& o) {
  check_feet(feet_in, fps, "foot_contacts");
  const int64_t T = feet_in.size(0), F = feet_in.size(1);
  at::Tensor out = torch::zeros({T, F}, torch::kBool);
  if (!floor.found) return out;
  const at::Tensor feet = feet_in.to(torch::kCPU, torch::kDouble);
  const at::Tensor h = floor.height(feet).contiguous(), v = speeds(feet, fps).contiguous();
  const double *hp = h.data_ptr<double>(), *vp = v.data_ptr<double>();
  bool* c = out.data_ptr<bool>();
  for (int64_t f = 0; f < F; ++f) {
    bool on = false;
    for (int64_t t = 0; t < T; ++t) {
      const double ht = hp[t * F + f], vt = vp[t * F + f];
      if (!std::isfinite(ht) || !std::isfinite(vt)) on = false;
      else if (on) on = std::abs(ht) <= o.exit_height_m() && vt <= o.exit_speed();
      else on = std::abs(ht) < o.enter_height_m() && vt < o.enter_speed();
      c[t * F + f] = on;
    }
  }
  return out;
}

WorldAssessment assess_world(const body::SMPL& model, io::CaptureResult& r, const WorldOptions& o) {
  WorldAssessment w;
  const WorldMotion wm = world_motion(model, r.to(torch::kDouble),
                                      RootMotionOptions().focal(o.focal()).up("camera").ground(false).center(false));
  const int64_t T = wm.joints.size(0);
  w.feet = wm.joints.index_select(1, torch::tensor({kLeftFootJoint, kRightFootJoint}, torch::kLong)).to(torch::kDouble);
  at::Tensor visible;
  if (r.detections.defined() && r.detections.size(0) == T) {
    const at::Tensor conf = r.detections.to(torch::kCPU, torch::kDouble).select(2, 2);
    visible = torch::stack({conf.select(1, body::keypoint::kLeftAnkle), conf.select(1, body::keypoint::kRightAnkle)}, 1) >=
              o.min_ankle_confidence();
  }
  const double fps = r.frame_rate();
  r.report.jitter = eval::jitter(wm.joints, fps);
  w.floor = fit_floor(w.feet, fps, o.floor(), visible);
  r.contacts = at::Tensor();
  if (!w.floor.found) {
    r.report.foot_sliding_mm = r.report.below_floor_fraction = r.report.floor_tilt_deg = std::nan("");
    r.report.contact_frames = -1;
    r.report.warnings.push_back(smplcap::str("no floor was found: ", w.floor.message,
                                             "; the result has no foot contacts and the motion is not grounded on one."));
    return w;
  }
  w.contacts = foot_contacts(w.feet, w.floor, fps, o.contact());
  w.heights = w.floor.height(w.feet);
  r.contacts = w.contacts.to(torch::kLong);
  r.report.floor_tilt_deg = w.floor.tilt_deg;
  r.report.contact_frames = w.contacts.any(1).sum().item<int64_t>();
  r.report.foot_sliding_mm = eval::foot_sliding_mm(w.feet, w.contacts, w.floor.normal);
  r.report.below_floor_fraction = eval::below_floor_fraction(w.heights, o.quality());
  return w;
}

}  // namespace smplcap::mocap
