// SPDX-License-Identifier: BSD-3-Clause
// The floor and the feet (issue 28): a tilted floor found to 1° on a synthetic clip seen by a
// pitched camera despite a bad frame; contacts with hysteresis against a closed sequence; a clip
// where nobody stands still, or the feet are never seen, gives a message and no contacts.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <string>

#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/mocap/world.h"
#include "test_util.h"

using namespace smplcap;

namespace {
const body::SMPL& world_model() {
  static const body::SMPL m(smplcap::testing::synthetic_model(), 10, torch::kDouble);
  return m;
}

// A standing subject drifting slowly (0.16 m/s) over about 0.3 m x 0.3 m, seen by a camera pitched down.
io::CaptureResult drifting(int64_t T, double pitch_deg, double speed_scale = 1.0) {
  const auto f = torch::arange(T, torch::kDouble);
  at::Tensor transl = torch::zeros({T, 3}, torch::kDouble);
  transl.select(1, 0).copy_(0.4 * torch::sin(speed_scale * f / 120.0));
  transl.select(1, 1).fill_(0.9);
  transl.select(1, 2).copy_(0.4 * torch::sin(speed_scale * f / 100.0));
  at::Tensor poses = torch::zeros({T, 72}, torch::kDouble);
  auto cam = mocap::SyntheticCameraOptions().pitch_deg(pitch_deg).fps(30);
  return mocap::synthetic_capture_result(world_model(), poses, torch::zeros({1, 10}, torch::kDouble), transl, cam);
}
bool has_text(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST(WorldFloor, ATiltedFloorIsFoundToOneDegreeDespiteABadFrame) {
  const int64_t T = 90;
  io::CaptureResult r = drifting(T, 8.0);
  // Five bad frames: the whole body 0.5 m lower (128 px down in the image at 4 m), as the issue's
  // turned_left frame 3 put an ankle 0.81 m under the others; the single lowest ankle would put the
  // floor there. Their middle three rest there (candidates off the floor plane: RANSAC leaves them out).
  r.cameras.narrow(0, 40, 5).select(1, 2).add_(0.4);
  r.theta = at::Tensor();
  r.derive_parameters();
  const auto focal = mocap::WorldOptions().focal(1000);  // the synthetic camera's
  const mocap::WorldAssessment w = mocap::assess_world(world_model(), r, focal);
  ASSERT_TRUE(w.floor.found) << w.floor.message;
  EXPECT_GE(w.floor.candidates - w.floor.inliers, 6);  // the bad frames' resting ankles were candidates
  EXPECT_TRUE(w.floor.tilt_fitted);
  EXPECT_NEAR(w.floor.tilt_deg, 8.0, 1.0);
  EXPECT_NEAR(r.report.floor_tilt_deg, w.floor.tilt_deg, 1e-12);
  // The plane passes through the resting ankles (all frames but the bad ones and their neighbours).
  const at::Tensor h = w.heights.abs();
  for (int64_t t = 0; t < T; ++t)
    if (t < 39 || t > 45) ASSERT_LT(h[t].max().item<double>(), 0.01) << t;
  ASSERT_TRUE(r.contacts.defined());
  EXPECT_EQ(r.contacts.sizes(), (std::vector<int64_t>{T, 2}));
  EXPECT_GE(r.report.contact_frames, T - 8);
  EXPECT_EQ(r.contacts.narrow(0, 40, 5).sum().item<int64_t>(), 0);  // the bad frames are far off the floor
  // A level camera: no tilt.
  io::CaptureResult level = drifting(T, 0.0);
  EXPECT_NEAR(mocap::assess_world(world_model(), level, focal).floor.tilt_deg, 0.0, 1.0);
}

TEST(WorldFloor, ContactsHaveHysteresis) {
  // Heights in m at 1 fps (speeds ≤ 0.1 m/s): enter below 0.05, leave above 0.08.
  const std::vector<double> h{0, 0, 0, 0.06, 0.06, 0.1, 0.1, 0.06, 0.06, 0, 0};
  const std::vector<bool> expected{true, true, true, true, true, false, false, false, false, true, true};
  at::Tensor feet = torch::zeros({int64_t(h.size()), 1, 3}, torch::kDouble);
  feet.select(1, 0).select(1, 1).copy_(torch::tensor(h, torch::kDouble));
  mocap::Floor fl;
  fl.found = true;
  fl.normal = torch::tensor({0.0, 1.0, 0.0}, torch::kDouble);
  const at::Tensor c = mocap::foot_contacts(feet, fl, 1.0);
  for (size_t t = 0; t < h.size(); ++t) EXPECT_EQ(c[int64_t(t)][0].item<bool>(), expected[t]) << t;
  // Fast: never in contact, even on the floor.
  feet.select(1, 0).select(1, 0).copy_(torch::arange(int64_t(h.size()), torch::kDouble));
  EXPECT_FALSE(mocap::foot_contacts(feet, fl, 1.0).any().item<bool>());
  EXPECT_FALSE(mocap::foot_contacts(feet, mocap::Floor(), 1.0).any().item<bool>());
}

TEST(WorldFloor, NobodyStillOrFeetUnseenGivesAMessageAndNoContacts) {
  // Running about: the feet move at 2+ m/s in every frame.
  io::CaptureResult r = drifting(40, 5.0, 20.0);
  const mocap::WorldAssessment w = mocap::assess_world(world_model(), r);
  EXPECT_FALSE(w.floor.found);
  EXPECT_TRUE(has_text(w.floor.message, "no foot rests")) << w.floor.message;
  EXPECT_FALSE(r.contacts.defined());
  EXPECT_TRUE(std::isnan(r.report.floor_tilt_deg));
  ASSERT_FALSE(r.report.warnings.empty());
  EXPECT_TRUE(has_text(r.report.warnings.back(), "no floor was found")) << r.report.warnings.back();
  EXPECT_FALSE(std::isnan(r.report.jitter));  // jitter needs no floor
  // Standing still but the ankles never detected.
  io::CaptureResult unseen = drifting(40, 5.0);
  unseen.detections = torch::zeros({40, 19, 3}, torch::kDouble);
  unseen.detections.select(2, 2).fill_(0.9);
  unseen.detections.select(1, body::keypoint::kLeftAnkle).select(1, 2).fill_(0.0);
  unseen.detections.select(1, body::keypoint::kRightAnkle).select(1, 2).fill_(0.1);
  const mocap::WorldAssessment u = mocap::assess_world(world_model(), unseen);
  EXPECT_FALSE(u.floor.found);
  EXPECT_TRUE(has_text(u.floor.message, "never seen")) << u.floor.message;
  EXPECT_FALSE(unseen.contacts.defined());
  EXPECT_THROW(mocap::fit_floor(torch::zeros({4, 2}), 30), ConfigError);
}
