// SPDX-License-Identifier: BSD-3-Clause
// Detections that hold (issue 28): video::check_detections flags partial, off-size, jumping and
// missing detections against their neighbours and interpolates them; in a capture a planted partial
// detection does not move the root (against the same clip without it).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <string>

#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/io/video_writer.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/capture.h"
#include "smplcap/video/track.h"
#include "test_util.h"

using namespace smplcap;

namespace {
// A person of 19 keypoints on a line from (x, 100) to (x + 20, 300) px, all confident.
at::Tensor person(int64_t n, double x0, double dx) {
  at::Tensor k = torch::zeros({n, 19, 3});
  for (int64_t t = 0; t < n; ++t) {
    k[t].select(1, 0).copy_(torch::linspace(x0 + dx * double(t), x0 + dx * double(t) + 20, 19));
    k[t].select(1, 1).copy_(torch::linspace(100, 300, 19));
  }
  k.select(2, 2).fill_(0.9);
  return k;
}
}  // namespace

TEST(DetectionCheck, FlagsPartialSizeJumpMissingAndInterpolates) {
  const int64_t n = 20;
  at::Tensor k = person(n, 100, 2);
  at::Tensor in = k.clone();
  in[3].narrow(0, 0, 10).select(1, 2).fill_(0.1);  // partial: 4 of the 14 body keypoints confident
  in[7].select(1, 1).copy_(torch::linspace(180, 230, 19));      // a box 4x smaller (diagonal)
  in[11].select(1, 0).add_(300);                                // a jump of 1.5 diagonals
  in[15].zero_();                                               // missing
  const video::DetectionCheck c = video::check_detections(in);
  const auto flags = c.flags;
  EXPECT_EQ(c.flagged, 4);
  EXPECT_TRUE(c.repaired);
  EXPECT_EQ(flags[3].item<int64_t>(), video::kDetectionPartial);
  EXPECT_EQ(flags[7].item<int64_t>() & video::kDetectionSize, video::kDetectionSize);
  EXPECT_EQ(flags[11].item<int64_t>(), video::kDetectionJump);
  EXPECT_EQ(flags[15].item<int64_t>(), video::kDetectionMissing);
  for (int64_t t : {0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 16, 19}) EXPECT_EQ(flags[t].item<int64_t>(), 0) << t;
  // The person moves linearly, so the repair (linear between the good neighbours) is the truth. A
  // frame only partial keeps its keypoints with repair_partial(false).
  const auto kept = video::check_detections(in, video::DetectionCheckOptions().repair_partial(false));
  EXPECT_TRUE(torch::equal(kept.keypoints[3], in[3]));
  EXPECT_TRUE(torch::allclose(kept.keypoints[7].narrow(1, 0, 2), k[7].narrow(1, 0, 2), 1e-4, 1e-3));
  for (int64_t t : {3, 7, 11, 15}) {
    EXPECT_TRUE(torch::allclose(c.keypoints[t].narrow(1, 0, 2), k[t].narrow(1, 0, 2), 1e-4, 1e-3)) << t;
    EXPECT_NEAR(c.keypoints[t].select(1, 2).max().item<double>(), 0.45, 1e-6) << t;  // 0.9 x repaired_weight
  }
  EXPECT_TRUE(torch::equal(c.keypoints[5], in[5]));
  // Disabled: nothing flagged, the input kept; every frame bad: flagged, not repaired.
  const auto off = video::check_detections(in, video::DetectionCheckOptions().enabled(false));
  EXPECT_EQ(off.flagged, 0);
  EXPECT_TRUE(torch::equal(off.keypoints, in));
  const auto none = video::check_detections(torch::zeros({4, 19, 3}));
  EXPECT_EQ(none.flagged, 4);
  EXPECT_FALSE(none.repaired);
  EXPECT_THROW(video::check_detections(torch::zeros({4, 17, 3})), ConfigError);
}

TEST(DetectionCheck, APlantedPartialDetectionDoesNotMoveTheRoot) {
  // A walking subject seen by a 320 x 240 camera: the detections are the body's own projected
  // keypoints (mocap::synthetic_capture_result), the frames grey.
  const body::SMPL body = body::load_body_model("synthetic");
  const body::SMPL model64 = body::load_body_model("synthetic", 10, torch::kDouble);
  const int64_t T = 16;
  at::Tensor poses = torch::zeros({T, 72}, torch::kDouble), transl = torch::zeros({T, 3}, torch::kDouble);
  transl.select(1, 0).copy_(torch::linspace(-0.3, 0.3, T, torch::kDouble));
  transl.select(1, 1).fill_(0.9);
  const auto cam = mocap::SyntheticCameraOptions().width(320).height(240).focal(300).distance(4);
  const io::CaptureResult truth =
      mocap::synthetic_capture_result(model64, poses, torch::zeros({1, 10}, torch::kDouble), transl, cam);
  at::Tensor det = torch::cat({truth.keypoints_2d.to(torch::kFloat), torch::full({T, 19, 1}, 0.9f)}, 2);
  const std::string dir = smplcap::testing::temp_dir("planted_partial");
  std::string video;
  {
    io::VideoWriter w(dir + "/clip.avi", 30);
    for (int64_t t = 0; t < T; ++t) w.write(torch::full({240, 320, 3}, 128, torch::kUInt8));
    video = w.close();
  }
  const int64_t k = 8;
  at::Tensor planted = det.clone();
  planted[k].narrow(0, 0, 12).zero_();  // only the neck, head top and face: 2 body keypoints, a small box
  torch::manual_seed(0);
  nets::Hmr hmr(nets::HmrOptions().depth(18).input_size(64));
  video::CaptureOptions o;
  o.refine().iterations(5).progress(false);
  o.fix_left_right(false);
  auto root = [&](const at::Tensor& d, const video::CaptureOptions& opt) {
    io::CaptureResult r = video::capture_from_keypoints(video, d, hmr, body, opt);
    r.image_width = 320, r.image_height = 240;
    auto wm = mocap::world_motion(model64, r.to(torch::kDouble),
                                  mocap::RootMotionOptions().focal(300).ground(false).center(false).up("camera"));
    return std::make_pair(wm.camera_translation, r);
  };
  const auto [clean, r_clean] = root(det, o);
  const auto [fixed, r_fixed] = root(planted, o);
  EXPECT_EQ(r_clean.report.detections_flagged, 0);
  EXPECT_EQ(r_fixed.report.detections_flagged, 1);
  ASSERT_TRUE(r_fixed.detection_flags.defined());
  EXPECT_NE(r_fixed.detection_flags[k].item<int64_t>() & video::kDetectionPartial, 0);
  const double moved = (fixed[k] - clean[k]).norm().item<double>();
  EXPECT_LT(moved, 0.05) << "the repaired frame's root moved " << moved << " m";
  // Without the check, the same plant moves the root far (what the check exists for).
  video::CaptureOptions raw = o;
  raw.check().enabled(false);
  const auto [unchecked, r_raw] = root(planted, raw);
  const double jumped = (unchecked[k] - clean[k]).norm().item<double>();
  EXPECT_GT(jumped, 0.5) << "without the check the root moved only " << jumped << " m";
}
