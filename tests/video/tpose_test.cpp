// SPDX-License-Identifier: BSD-3-Clause
// The T-pose finder on keypoints projected from the body model: arms down, then held out for
// 0.67 s, then down again; seen from the front and from 60° to the side.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/video/tpose.h"

using namespace smplcap;

namespace {
const body::SMPL& model() {
  static const body::SMPL m(body::make_synthetic_model(), 10, torch::kDouble);
  return m;
}

/// Body poses [T, 72]: rest pose (SMPL's rest pose is a T-pose), with the arms lowered by
/// `arms_down` degrees (per frame) about the forward axis at the shoulders.
at::Tensor poses(const std::vector<double>& arms_down) {
  const int64_t T = static_cast<int64_t>(arms_down.size());
  auto p = torch::zeros({T, 72}, torch::kDouble);
  for (int64_t t = 0; t < T; ++t) {
    const double a = arms_down[static_cast<size_t>(t)] * M_PI / 180;
    p[t][16 * 3 + 2] = -a;  // left shoulder (SMPL joint 16): the left arm (+x) down
    p[t][17 * 3 + 2] = a;   // right shoulder (17)
  }
  return p;
}

/// The 19 keypoints in pixels of a pinhole camera 4 m away at `yaw_deg` around the body.
at::Tensor project(const at::Tensor& pose, double yaw_deg) {
  body::SMPLInput in;
  in.pose = pose;
  in.betas = torch::zeros({pose.size(0), 10}, torch::kDouble);
  auto k = model().forward(in).keypoints;  // [T, 19, 3], y up
  auto R = geometry::batch_rodrigues(torch::tensor({{0.0, yaw_deg * M_PI / 180, 0.0}}, torch::kDouble))[0];
  auto c = k.matmul(R.t());
  const double f = 800, cx = 320, cy = 240, Z = 4.0;
  auto x = f * c.select(2, 0) / (Z + c.select(2, 2)) + cx, y = -f * c.select(2, 1) / (Z + c.select(2, 2)) + cy;
  return torch::stack({x, y, torch::ones_like(x)}, 2);
}

std::vector<double> schedule(int down_before, int tpose, int down_after) {
  std::vector<double> a(static_cast<size_t>(down_before), 75.0);
  a.insert(a.end(), static_cast<size_t>(tpose), 0.0);
  a.insert(a.end(), static_cast<size_t>(down_after), 75.0);
  return a;
}
}  // namespace

TEST(TPose, FoundFromTheFrontAndFromTheSide) {
  const auto p = poses(schedule(10, 20, 10));
  for (double yaw : {0.0, 60.0, -60.0}) {
    const auto t = video::find_tpose(project(p, yaw), 30.0);
    ASSERT_TRUE(t.found()) << "yaw " << yaw;
    EXPECT_EQ(t.start, 10) << yaw;
    EXPECT_EQ(t.end, 30) << yaw;
    EXPECT_EQ(t.frame, 19) << yaw;
    EXPECT_EQ(t.is_tpose.sum().item<int64_t>(), 20) << yaw;
  }
}

TEST(TPose, TooShortRaisedArmsAndMissingJointsAreNotATPose) {
  // 10 frames = 0.33 s at 30 fps: shorter than half a second.
  EXPECT_FALSE(video::find_tpose(project(poses(schedule(5, 10, 5)), 0), 30.0).found());
  // ... but long enough at 15 fps.
  EXPECT_TRUE(video::find_tpose(project(poses(schedule(5, 10, 5)), 0), 15.0).found());
  // Arms raised 60° above the horizontal are not held out.
  EXPECT_FALSE(video::find_tpose(project(poses(std::vector<double>(30, -60.0)), 0), 30.0).found());
  // A T-pose whose left wrist is not detected cannot be confirmed.
  auto kp = project(poses(std::vector<double>(30, 0.0)), 0);
  EXPECT_TRUE(video::find_tpose(kp, 30.0).found());
  kp.select(1, 11).select(1, 2).zero_();
  EXPECT_FALSE(video::find_tpose(kp, 30.0).found());
  EXPECT_THROW(video::find_tpose(torch::zeros({4, 14, 3}), 30.0), ConfigError);
  EXPECT_THROW(video::find_tpose(kp, 0.0), ConfigError);
}
