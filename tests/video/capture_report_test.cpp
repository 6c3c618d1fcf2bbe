// SPDX-License-Identifier: BSD-3-Clause
// The capture result's body model and report (issue 32): the model hash is stored and checked by the
// consumers, the plausibility numbers against closed forms, a damaged video reported or refused.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/io/frames.h"
#include "smplcap/io/video_writer.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/capture.h"
#include "test_util.h"

using namespace smplcap;
namespace fs = std::filesystem;

namespace {
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

io::CaptureResult zero_result(int64_t n, const at::Tensor& scale = {}) {
  io::CaptureResult r;
  r.theta = torch::zeros({n, 85}, torch::kDouble);
  if (scale.defined()) r.theta.select(1, 0).copy_(scale);
  else r.theta.select(1, 0).fill_(1.0);
  r.derive_parameters();
  return r;
}
}  // namespace

TEST(CaptureReport, ModelHashAndReportRoundTrip) {
  const std::string dir = smplcap::testing::temp_dir("report_round_trip");
  io::CaptureResult r = zero_result(3);
  r.model = "<synthetic>";
  r.model_hash = body::load_body_model("synthetic").hash();
  r.report.frames_declared = 5;
  r.report.frames_missing = 2;
  r.report.first_missing_frame = 3;
  r.report.confidence_median = 0.25;
  r.report.weak_frames = 3;
  r.report.warnings = {"first sentence.", "second: with a colon."};
  io::write_capture_result(dir + "/r.h5", r);
  const io::CaptureResult b = io::read_capture_result(dir + "/r.h5");
  EXPECT_EQ(b.model_hash, r.model_hash);
  EXPECT_EQ(b.report.frames_declared, 5);
  EXPECT_EQ(b.report.frames_missing, 2);
  EXPECT_EQ(b.report.first_missing_frame, 3);
  EXPECT_DOUBLE_EQ(b.report.confidence_median, 0.25);
  EXPECT_TRUE(std::isnan(b.report.root_speed_max));
  EXPECT_EQ(b.report.weak_frames, 3);
  EXPECT_EQ(b.report.warnings, r.report.warnings);
}

TEST(CaptureReport, ConsumersRefuseAnotherBodyModel) {
  const body::SMPL full = body::load_body_model("synthetic", 10, torch::kDouble);
  body::ModelData small_data = body::make_synthetic_model();
  small_data.v_template = small_data.v_template * 0.6;
  small_data.source = "small.h5";
  const body::SMPL small(small_data, 10, torch::kDouble);
  ASSERT_NE(full.hash(), small.hash());
  EXPECT_EQ(full.hash(), full.to(torch::kCPU, torch::kFloat).hash());  // the same for every dtype
  io::CaptureResult r = zero_result(2);
  r.model = "small.h5";
  r.model_hash = small.hash();
  EXPECT_NO_THROW(mocap::check_result_model(small, r, "r.h5"));
  try {
    mocap::check_result_model(full, r, "r.h5");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), small.hash()) && contains(e.what(), full.hash()) && contains(e.what(), "r.h5"))
        << e.what();
  }
  EXPECT_THROW(mocap::world_motion(full, r), ConfigError);  // BVH export, outputs and comparison go through it
  EXPECT_THROW(mocap::load_result_model(r, "synthetic"), ConfigError);
  r.model_hash.clear();  // an older file: not checked
  EXPECT_NO_THROW(mocap::check_result_model(full, r, "r.h5"));
}

TEST(CaptureReport, PlausibilityAgainstClosedForms) {
  // Four frames, crop -> image x = 100 n + (160, 120) on a 320 x 240 image, cameras t = 0: the root is
  // on the optical axis at depth Z = f / (100 s); with f = 320, s = 1 gives 3.2 m and s = 0.5 6.4 m.
  io::CaptureResult r = zero_result(4, torch::tensor({1.0, 1.0, 0.5, 1.0}, torch::kDouble));
  r.crop_to_image = torch::tensor({100.0, 0.0, 159.5, 0.0, 100.0, 119.5}, torch::kDouble).view({1, 2, 3}).expand({4, 2, 3}).clone();
  r.image_width = 320, r.image_height = 240, r.fps = 10;
  r.detections = torch::zeros({4, 19, 3}, torch::kDouble);
  r.detections.narrow(1, 0, 14).select(2, 2).fill_(0.9);
  r.detections[1].narrow(0, 5, 9).select(1, 2).fill_(0.0);  // frame 1: 5 confident body keypoints
  video::assess_plausibility(r, video::PlausibilityOptions().focal(320));
  const io::CaptureReport& q = r.report;
  EXPECT_NEAR(q.root_speed_max, 3.2 * 10, 1e-9);  // 3.2 m in 0.1 s, out and back
  EXPECT_EQ(q.fast_root_steps, 2);
  EXPECT_EQ(q.weak_frames, 1);
  EXPECT_NEAR(q.confidence_max, 0.9, 1e-12);
  EXPECT_NEAR(q.confidence_median, 0.9, 1e-12);  // median of {0.9, 0.32, 0.9, 0.9} (lower middle: 0.9)
  ASSERT_EQ(q.warnings.size(), 1u);
  EXPECT_TRUE(contains(q.warnings[0], "faster than any person") && contains(q.warnings[0], "frames 1-2")) << q.warnings[0];
}

TEST(CaptureReport, DamagedVideoIsReportedAndStrictRefuses) {
  const std::string dir = smplcap::testing::temp_dir("damaged_video");
  std::string path;
  {
    io::VideoWriter w(dir + "/clip.avi", 25);  // Motion-JPEG: each frame its own JPEG, the index last
    for (int t = 0; t < 5; ++t) w.write(torch::randint(0, 255, {120, 160, 3}, torch::kUInt8));
    path = w.close();
  }
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const size_t from = bytes.size() * 6 / 10;
  std::fill(bytes.begin() + static_cast<std::ptrdiff_t>(from), bytes.end(), '\0');
  const std::string bad = dir + "/damaged.avi";
  std::ofstream(bad, std::ios::binary) << bytes;
  int64_t decoded = 0;
  {
    io::FrameReader v(bad);
    EXPECT_EQ(v.count(), 5);
    at::Tensor f;
    while (v.next(f)) ++decoded;
  }
  ASSERT_GT(decoded, 0);
  ASSERT_LT(decoded, 5);
  torch::manual_seed(0);
  nets::Hmr hmr(nets::HmrOptions().depth(18).input_size(64));
  const body::SMPL body = body::load_body_model("synthetic");
  at::Tensor kp = torch::zeros({5, 19, 3});
  kp.select(2, 0).copy_(torch::linspace(50, 110, 19).expand({5, 19}));
  kp.select(2, 1).copy_(torch::linspace(10, 110, 19).expand({5, 19}));
  kp.select(2, 2).fill_(0.9);
  video::CaptureOptions o;
  o.refine().iterations(1).progress(false);
  const io::CaptureResult r = video::capture_from_keypoints(bad, kp, hmr, body, o);
  EXPECT_EQ(r.num_frames(), decoded);
  EXPECT_EQ(r.report.frames_declared, 5);
  EXPECT_EQ(r.report.frames_missing, 5 - decoded);
  EXPECT_EQ(r.report.first_missing_frame, decoded);
  EXPECT_EQ(r.model_hash, body.hash());
  EXPECT_EQ(r.model, "<synthetic>");
  o.strict(true);
  try {
    video::capture_from_keypoints(bad, kp, hmr, body, o);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_TRUE(contains(e.what(), "damaged.avi") && contains(e.what(), "declares 5 frames")) << e.what();
  }
}
