// SPDX-License-Identifier: BSD-3-Clause
// The T-pose finder (video/tpose.h).
#include "smplcap/video/tpose.h"

#include <torch/types.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/eval/metrics.h"

namespace smplcap::video {

namespace {
using namespace body::keypoint;

struct P {
  double x = 0, y = 0;
  bool ok = false;
};

/// `k`: one frame's keypoints; `knee_deg`: its right and left knees' interior angles (eval's).
bool frame_is_tpose(const P* k, const double* knee_deg, const TPoseOptions& o) {
  for (int j : {kRightAnkle, kRightKnee, kRightHip, kLeftHip, kLeftKnee, kLeftAnkle, kRightWrist, kRightElbow,
                kRightShoulder, kLeftShoulder, kLeftElbow, kLeftWrist, kNeck})
    if (!k[j].ok) return false;
  const double hip_x = 0.5 * (k[kRightHip].x + k[kLeftHip].x), hip_y = 0.5 * (k[kRightHip].y + k[kLeftHip].y);
  const double torso = std::hypot(k[kNeck].x - hip_x, k[kNeck].y - hip_y);
  if (torso <= 0 || k[kNeck].y >= hip_y) return false;  // upright: the neck above the hips (y down)
  const double tol = o.arm_tolerance() * torso;
  for (auto [s, e, w] : {std::array<int, 3>{kRightShoulder, kRightElbow, kRightWrist},
                         std::array<int, 3>{kLeftShoulder, kLeftElbow, kLeftWrist}}) {
    if (std::abs(k[e].y - k[s].y) > tol || std::abs(k[w].y - k[s].y) > tol) return false;
    const double ds = std::abs(k[s].x - hip_x), de = std::abs(k[e].x - hip_x), dw = std::abs(k[w].x - hip_x);
    if (!(dw > de && de > ds)) return false;
  }
  for (auto [h, leg, a] : {std::array<int, 3>{kRightHip, 0, kRightAnkle}, std::array<int, 3>{kLeftHip, 1, kLeftAnkle}}) {
    if (!(knee_deg[leg] >= o.min_knee_angle())) return false;  // NaN (a zero-length thigh or shin) fails too
    const double dx = k[a].x - k[h].x, dy = k[a].y - k[h].y;
    if (dy <= 0 || std::atan2(std::abs(dx), dy) * 180.0 / M_PI > o.leg_tilt_deg()) return false;
  }
  return true;
}
}  // namespace

TPoseFrames find_tpose(const at::Tensor& keypoints, double fps, const TPoseOptions& o) {
  SMPLCAP_CHECK(keypoints.defined() && keypoints.dim() == 3 && keypoints.size(1) == body::kNumKeypoints &&
                    keypoints.size(2) == 3,
                ConfigError, "find_tpose: keypoints are [N, 19, 3] (x px, y px, confidence), got ",
                keypoints.defined() ? smplcap::str(keypoints.sizes()) : std::string("an undefined tensor"));
  SMPLCAP_CHECK(fps > 0 && std::isfinite(fps), ConfigError, "find_tpose: fps must be > 0, got ", fps);
  const at::Tensor kp = keypoints.to(torch::kCPU, torch::kDouble).contiguous();
  const int64_t N = kp.size(0);
  const auto a = kp.accessor<double, 3>();
  // The knees' interior angles of every frame, [N, 2] (right, left), in image coordinates.
  using namespace body::keypoint;
  const auto xy = [&](int j) { return kp.select(1, j).narrow(1, 0, 2); };
  const at::Tensor knees =
      torch::stack({eval::interior_angle_deg(xy(kRightHip), xy(kRightKnee), xy(kRightAnkle)),
                    eval::interior_angle_deg(xy(kLeftHip), xy(kLeftKnee), xy(kLeftAnkle))},
                   1)
          .contiguous();
  const auto knee = knees.accessor<double, 2>();
  TPoseFrames out;
  out.is_tpose = torch::zeros({N}, torch::kBool);
  auto flags = out.is_tpose.accessor<bool, 1>();
  for (int64_t t = 0; t < N; ++t) {
    P k[body::kNumKeypoints];
    for (int j = 0; j < body::kNumKeypoints; ++j)
      k[j] = {a[t][j][0], a[t][j][1],
              a[t][j][2] >= o.min_confidence() && std::isfinite(a[t][j][0]) && std::isfinite(a[t][j][1])};
    const double knee_deg[2] = {knee[t][0], knee[t][1]};
    flags[t] = frame_is_tpose(k, knee_deg, o);
  }
  const int64_t need = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(o.min_duration() * fps)));
  for (int64_t t = 0; t < N;) {
    if (!flags[t]) {
      ++t;
      continue;
    }
    int64_t e = t;
    while (e < N && flags[e]) ++e;
    if (e - t >= need) {
      out.start = t;
      out.end = e;
      out.frame = t + (e - t - 1) / 2;
      break;
    }
    t = e;
  }
  return out;
}

}  // namespace smplcap::video
