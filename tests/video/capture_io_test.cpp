// SPDX-License-Identifier: BSD-3-Clause
// io pieces of the capture pipeline: OpenPose folders, person tracking, crop transforms, the
// capture result file.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "smplcap/body/joint_sets.h"
#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/openpose.h"
#include "smplcap/video/track.h"
#include "test_util.h"

using namespace smplcap;
namespace fs = std::filesystem;

namespace {
void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

/// One OpenPose person with the given joint count, every joint at (x0 + j, y0 + 2j) with conf 0.9.
std::string person(int J, double x0, double y0, double scale = 1.0, const char* key = "pose_keypoints_2d") {
  std::string s = std::string("{\"") + key + "\":[";
  for (int j = 0; j < J; ++j) {
    if (j) s += ",";
    s += std::to_string(x0 + scale * j) + "," + std::to_string(y0 + 2 * scale * j) + ",0.9";
  }
  return s + "]}";
}
}  // namespace

TEST(OpenPose, Body25MatchesTheJointTableAndCoco18MapsTheSameJoints) {
  auto dir = smplcap::testing::temp_dir("openpose_layouts");
  write(dir + "/a_000000000000_keypoints.json", "{\"version\":1.3,\"people\":[" + person(25, 100, 50) + "]}");
  auto raw = io::read_openpose_file(dir + "/a_000000000000_keypoints.json");
  ASSERT_EQ(raw.sizes(), (at::IntArrayRef{1, 25, 3}));
  // Independent expectation: data's BODY_25 column of the joint table.
  auto expect = body::map_joints(raw, body::joint_map("body25"));
  EXPECT_EQ(io::openpose_layout(raw), "body25");
  EXPECT_EQ(body::joint_map("body25").num_source_joints, 25);
  // COCO-18 is BODY_25 without mid-hip (8) and the feet (19..24): build it from the BODY_25 rows.
  std::vector<int64_t> keep = {0, 1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18};
  auto coco = raw.index_select(1, torch::tensor(keep));
  ASSERT_EQ(io::openpose_layout(coco), "coco18");
  EXPECT_TRUE(torch::equal(body::map_joints(coco, body::joint_map("coco18")), expect));
  EXPECT_THROW(io::openpose_layout(torch::zeros({1, 19, 3})), ConfigError);
  EXPECT_EQ(expect.select(1, 13).abs().sum().item<double>(), 0.0);  // head top: no OpenPose joint
}

TEST(OpenPose, FoldersEmptyPeopleV1KeyAndErrors) {
  auto dir = smplcap::testing::temp_dir("openpose_folder");
  write(dir + "/v_000000000002_keypoints.json", "{\"people\":[" + person(18, 10, 10, 1, "pose_keypoints") + "]}");
  write(dir + "/v_000000000000_keypoints.json", "{\"people\":[]}");
  write(dir + "/v_000000000001_keypoints.json",
        "{\"people\":[{\"pose_keypoints_2d\":[]}," + person(18, 5, 5) + "]}");
  write(dir + "/notes.txt", "not a keypoint file");
  auto seq = io::read_openpose(dir);
  ASSERT_EQ(seq.people.size(), 3u);
  EXPECT_EQ(seq.frame_index, (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(seq.people[0].sizes(), (at::IntArrayRef{0, 18, 3}));  // nobody: the folder's layout
  EXPECT_EQ(seq.people[1].size(0), 2);
  EXPECT_EQ(seq.people[1][0].abs().sum().item<double>(), 0.0);  // the person without keypoints
  EXPECT_EQ(seq.layout, "coco18");
  auto padded = body::map_joints(io::pad_people(seq.people), body::joint_map(seq.layout));
  EXPECT_EQ(padded.sizes(), (at::IntArrayRef{3, 2, 19, 3}));
  // Right ankle of COCO-18 is joint 10: (10 + 10, 10 + 20).
  EXPECT_FLOAT_EQ(padded[2][0][0][0].item<float>(), 20.0f);
  EXPECT_FLOAT_EQ(padded[2][0][0][1].item<float>(), 30.0f);
  write(dir + "/v_000000000003_keypoints.json", "{\"people\":[{\"pose_keypoints_2d\":[1,2,3,4]}]}");
  try {
    io::read_openpose(dir);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("v_000000000003_keypoints.json"), std::string::npos) << e.what();
  }
  // A BODY_25 person in a COCO-18 folder: one layout per folder, the odd file named.
  write(dir + "/v_000000000003_keypoints.json", "{\"people\":[" + person(25, 1, 1) + "]}");
  try {
    io::read_openpose(dir);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("v_000000000003_keypoints.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("coco18"), std::string::npos) << e.what();
  }
  write(dir + "/v_000000000003_keypoints.json", "{\"people\": [");
  EXPECT_THROW(io::read_openpose(dir), FormatError);
  EXPECT_THROW(io::read_openpose(dir + "/missing"), IoError);
}

namespace {
/// A frame as OpenPose 1.3 writes it (--write_json, BODY_25): "version", and per person
/// "person_id" [-1], the 75 pose values and the face / hand / 3D arrays (empty here), in
/// openpose_body25_seq's layout. Joint b at (200 + 10 b + 3 t, 100 + 12 b + t), confidence
/// 0.3 + 0.02 b; joint 15 (right eye) undetected (0, 0, 0), as in the real file's first frame.
std::string openpose_body25_frame(int t) {
  std::string pose;
  for (int b = 0; b < 25; ++b) {
    if (b) pose += ",";
    if (b == 15) {
      pose += "0,0,0";
      continue;
    }
    pose += std::to_string(200 + 10 * b + 3 * t) + "," + std::to_string(100 + 12 * b + t) + "," +
            std::to_string(0.3 + 0.02 * b);
  }
  return "{\"version\":1.3,\"people\":[{\"person_id\":[-1],\"pose_keypoints_2d\":[" + pose +
         "],\"face_keypoints_2d\":[],\"hand_left_keypoints_2d\":[],\"hand_right_keypoints_2d\":[],"
         "\"pose_keypoints_3d\":[],\"face_keypoints_3d\":[],\"hand_left_keypoints_3d\":[],"
         "\"hand_right_keypoints_3d\":[]}]}";
}
}  // namespace

TEST(OpenPose, Body25SequenceInOpenPoseFormat) {
  const auto dir = smplcap::testing::temp_dir("openpose_body25_format");
  for (int t = 0; t < 4; ++t) {
    char name[64];
    std::snprintf(name, sizeof(name), "/1_%012d_keypoints.json", t);
    write(dir + name, openpose_body25_frame(t));
  }
  auto seq = io::read_openpose(dir);
  EXPECT_EQ(seq.layout, "body25");
  ASSERT_EQ(seq.people.size(), 4u);
  for (int t = 0; t < 4; ++t) {
    ASSERT_EQ(seq.people[size_t(t)].sizes(), (at::IntArrayRef{1, 25, 3})) << t;  // OpenPose's own order
    EXPECT_EQ(seq.frame_index[size_t(t)], t);
    for (int b = 0; b < 25; ++b) {
      const auto j = seq.people[size_t(t)][0][b];
      EXPECT_NEAR(j[0].item<double>(), b == 15 ? 0 : 200 + 10 * b + 3 * t, 1e-3) << t << " " << b;
      EXPECT_NEAR(j[1].item<double>(), b == 15 ? 0 : 100 + 12 * b + t, 1e-3) << t << " " << b;
      EXPECT_NEAR(j[2].item<double>(), b == 15 ? 0 : 0.3 + 0.02 * b, 1e-5) << t << " " << b;
    }
  }
  const auto to19 = [](const io::OpenPoseSequence& q) {  // OpenPose's order → the 19 keypoints (body's table)
    std::vector<at::Tensor> out;
    for (const auto& p : q.people) out.push_back(body::map_joints(p, body::joint_map(q.layout)));
    return out;
  };
  auto kp = video::track_person(to19(seq)).keypoints;
  ASSERT_EQ(kp.size(0), 4);
  EXPECT_GT((kp.select(2, 2) > 0).sum().item<int64_t>(), 4 * 10);

  // The real sequence (not shipped: no licence) when SMPLCAP_EXTERNAL_DATA holds it.
  const auto real = smplcap::testing::shared_data("openpose_body25_seq");
  if (!fs::exists(real)) return;
  auto rs = io::read_openpose(real);
  EXPECT_EQ(rs.layout, "body25");
  ASSERT_EQ(rs.people.size(), 4u);
  EXPECT_GT((video::track_person(to19(rs)).keypoints.select(2, 2) > 0).sum().item<int64_t>(), 4 * 10);
}

TEST(Tracking, LargestFirstThenOverlapAndReacquire) {
  // Person A: small box around x = 100; person B: larger, around x = 400, moving right.
  auto make = [](double cx, double size) {
    auto kp = torch::zeros({19, 3});
    for (int j = 0; j < 19; ++j) {
      kp[j][0] = cx + size * (double(j % 5) / 4.0 - 0.5);
      kp[j][1] = 200 + size * (double(j / 5) / 3.0 - 0.5);
      kp[j][2] = 0.8;
    }
    return kp;
  };
  std::vector<at::Tensor> people;
  for (int t = 0; t < 12; ++t) {
    std::vector<at::Tensor> p = {make(100, 80), make(400 + 10 * t, 200)};
    if (t % 2) std::swap(p[0], p[1]);                     // order changes between frames
    if (t >= 4 && t < 8) p = {make(100, 80)};             // B hidden for 4 frames
    if (t >= 8) p = {make(100, 80), make(700, 200)};      // B reappears far away after being lost
    people.push_back(torch::stack(p));
  }
  auto track = video::track_person(people, video::TrackOptions().reacquire_after(3));
  const auto& kp = track.keypoints;
  const auto& chosen = track.chosen;
  ASSERT_EQ(chosen.size(), 12u);
  // Frames 0..3 follow B (largest first, then overlap); 4..7 only A, which does not overlap B's
  // last box → lost (zeros); from frame 8 on (lost > 3 frames): re-acquired, the largest (B).
  auto mean_x = [](const at::Tensor& k) { return k.select(1, 0).mean().item<double>(); };
  for (int t = 0; t < 4; ++t) EXPECT_NEAR(mean_x(kp[t]), mean_x(make(400 + 10 * t, 200)), 1e-3) << t;
  for (int t = 0; t < 4; ++t) EXPECT_EQ(chosen[size_t(t)], t % 2 ? 0 : 1) << t;  // B's index in each frame
  EXPECT_EQ(chosen[4], -1);
  EXPECT_EQ(kp[4].abs().sum().item<double>(), 0.0);
  EXPECT_EQ(chosen[7], -1);
  EXPECT_NEAR(mean_x(kp[9]), mean_x(make(700, 200)), 1e-3);
}

TEST(CropTransforms, MatchTheDocumentedCropAndRoundTrip) {
  auto kp = torch::zeros({2, 19, 3});
  kp[0][0] = torch::tensor({100.0, 100.0, 1.0});
  kp[0][1] = torch::tensor({130.0, 140.0, 1.0});  // box 30 × 40, diagonal 50, centre (115, 120)
  auto boxes = camera::keypoint_boxes(kp);
  // Frame 1 has no keypoints: it holds frame 0's box.
  EXPECT_TRUE(torch::allclose(boxes[1], boxes[0]));
  auto A = camera::crop_transforms(boxes, 150.0, 224);
  // scale = 150/50 = 3; a normalised unit is 112 crop px = 112/3 image px.
  EXPECT_NEAR(A[0][0][0].item<double>(), 112.0 / 3.0, 1e-9);
  EXPECT_NEAR(A[0][0][2].item<double>(), 115.0, 1e-9);
  EXPECT_NEAR(A[0][1][2].item<double>(), 120.0, 1e-9);
  auto pts = torch::rand({2, 19, 2}, torch::kDouble) * 2 - 1;
  auto img = camera::crop_to_image_points(pts, A);
  EXPECT_TRUE(torch::allclose(camera::image_to_crop_points(img, A), pts, 1e-9, 1e-9));
}

TEST(CropTransforms, BoxesCountConfidentPointsOnlyAndNaNWithoutAny) {
  auto kp = torch::zeros({3, 19, 3});
  kp[0][0] = torch::tensor({10.0, 20.0, 0.9});
  kp[0][1] = torch::tensor({50.0, 80.0, 0.9});
  kp[0][2] = torch::tensor({500.0, 500.0, 0.04});  // below the default 0.05: left out
  kp[0][3] = torch::tensor({0.0, 0.0, 0.9});        // the "missing" marker: left out
  kp[2][0] = torch::tensor({1.0, 2.0, 0.9});        // one point only: no box, frame 2 holds frame 0's
  auto boxes = camera::keypoint_boxes(kp);
  EXPECT_TRUE(torch::allclose(boxes[0], torch::tensor({10.0, 20.0, 50.0, 80.0}, torch::kDouble)));
  EXPECT_TRUE(torch::allclose(boxes[1], boxes[0]) && torch::allclose(boxes[2], boxes[0]));
  auto low = camera::keypoint_boxes(kp, 0.01);  // a lower threshold takes the third point in
  EXPECT_EQ(low[0][2].item<double>(), 500.0);
  auto none = camera::keypoint_boxes(torch::zeros({2, 19, 3}));
  EXPECT_TRUE(torch::isnan(none).all().item<bool>());
  EXPECT_TRUE(torch::isnan(camera::crop_transforms(none)).all().item<bool>());
  EXPECT_THROW(camera::keypoint_boxes(torch::zeros({19, 3})), ConfigError);
  EXPECT_THROW(camera::crop_transforms(torch::zeros({2, 3})), ConfigError);
  EXPECT_THROW(video::track_person({torch::zeros({1, 18, 3})}), ConfigError);
}

TEST(CaptureResult, RoundTripWithTheInterfaceNames) {
  const auto dir = smplcap::testing::temp_dir("capture_result");
  const auto path = dir + "/result.h5";
  torch::manual_seed(0);
  io::CaptureResult r;
  const int64_t N = 5;
  r.theta = torch::randn({N, 85});
  r.theta_init = torch::randn({N, 85});
  r.poses = r.theta.narrow(1, 3, 72);
  r.betas = r.theta.narrow(1, 75, 10);
  r.cameras = r.theta.narrow(1, 0, 3);
  r.joints = torch::randn({N, 24, 3});
  r.keypoints = torch::randn({N, 19, 3});
  r.keypoints_2d = torch::randn({N, 19, 2});
  r.detections = torch::randn({N, 19, 3});
  r.crop_to_image = torch::randn({N, 2, 3}, torch::kDouble);
  r.frame_index = torch::arange(N, torch::kLong) + 10;
  r.loss["total"] = torch::rand({2, 7});
  r.fps = 30;
  r.image_width = 640;
  r.image_height = 480;
  r.height = 1.75;
  r.tpose_frame = 0;
  r.model = "m.h5";
  io::write_capture_result(path, r);
  {
    io::H5File h(path);  // the dataset names of docs/video.md
    for (const char* k : {"theta", "theta_init", "poses", "betas", "cameras", "joints", "keypoints", "keypoints_2d",
                          "detections", "crop_to_image", "frame_index", "loss/total"})
      EXPECT_TRUE(h.has(k)) << k;
    EXPECT_FALSE(h.has("joints_init"));
    EXPECT_TRUE(h.has_attribute("/", "smplcap_version"));
  }
  auto back = io::read_capture_result(path);
  EXPECT_EQ(back.theta.scalar_type(), torch::kDouble);
  EXPECT_EQ(back.source, path);
  EXPECT_TRUE(torch::equal(back.theta.to(torch::kFloat), r.theta));
  EXPECT_TRUE(torch::equal(back.poses_init.to(torch::kFloat), r.theta_init.narrow(1, 3, 72)));  // derived on write
  EXPECT_TRUE(torch::equal(back.crop_to_image, r.crop_to_image));
  EXPECT_EQ(back.crop_to_image.scalar_type(), torch::kDouble);
  EXPECT_TRUE(torch::equal(back.frame_index, r.frame_index));
  EXPECT_TRUE(torch::equal(back.loss.at("total").to(torch::kFloat), r.loss.at("total")));
  EXPECT_FALSE(back.joints_init.defined());
  EXPECT_EQ(back.image_width, 640);
  EXPECT_DOUBLE_EQ(back.height, 1.75);
  EXPECT_EQ(back.tpose_frame, 0);
  EXPECT_EQ(back.projection, "paper");
  // Wrong shapes are refused before anything is written.
  r.joints = torch::randn({N, 23, 3});
  EXPECT_THROW(io::write_capture_result(dir + "/bad.h5", r), ConfigError);
  EXPECT_FALSE(fs::exists(dir + "/bad.h5"));
  // theta and its split must agree.
  r.joints = at::Tensor();
  r.poses = r.poses + 1.0;
  EXPECT_THROW(io::write_capture_result(dir + "/bad.h5", r), ConfigError);
}

TEST(CaptureResult, EitherFormOfTheParametersAndMetaFromOnePlace) {
  const auto dir = smplcap::testing::temp_dir("capture_result_forms");
  const int64_t N = 4;
  at::Tensor theta = torch::randn({N, 85}, torch::kDouble);
  {  // Only poses / betas (one row) / cameras, metadata as meta/ datasets, no fps.
    io::H5File::create_atomic(dir + "/split.h5", [&](io::H5File& h) {
      h.write("poses", theta.narrow(1, 3, 72).contiguous());
      h.write("betas", theta.narrow(1, 75, 10).narrow(0, 0, 1).contiguous());
      h.write("cameras", theta.narrow(1, 0, 3).contiguous());
      h.write("meta/image_width", torch::tensor({int64_t(320)}, torch::kLong));
      h.write_strings("meta/projection", {"hmr"});
    });
    auto r = io::read_capture_result(dir + "/split.h5");
    ASSERT_TRUE(r.theta.defined());
    at::Tensor want = theta.clone();
    want.narrow(1, 75, 10).copy_(theta.narrow(1, 75, 10).narrow(0, 0, 1).expand({N, 10}));
    EXPECT_TRUE(torch::allclose(r.theta, want));
    EXPECT_EQ(r.betas.size(0), N);
    EXPECT_EQ(r.image_width, 320);
    EXPECT_EQ(r.projection, "hmr");
    EXPECT_DOUBLE_EQ(r.fps, 0.0);  // unknown: honest
    EXPECT_DOUBLE_EQ(r.frame_rate(), io::kDefaultFps);
    EXPECT_TRUE(torch::equal(r.frame_index, torch::arange(N, torch::kLong)));
  }
  {  // Only theta: the split is derived.
    io::H5File::create_atomic(dir + "/theta.h5", [&](io::H5File& h) {
      h.write("theta", theta);
      h.write_attribute("/", "fps", 25.0);
    });
    auto r = io::read_capture_result(dir + "/theta.h5");
    EXPECT_TRUE(torch::equal(r.poses, theta.narrow(1, 3, 72)));
    EXPECT_TRUE(torch::equal(r.cameras, theta.narrow(1, 0, 3)));
    EXPECT_DOUBLE_EQ(r.frame_rate(), 25.0);
  }
  {  // Neither: FormatError naming the file and what is expected.
    io::H5File::create_atomic(dir + "/none.h5", [&](io::H5File& h) { h.write("poses", theta.narrow(1, 3, 72).contiguous()); });
    try {
      io::read_capture_result(dir + "/none.h5");
      ADD_FAILURE() << "no error";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("none.h5"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("'theta'"), std::string::npos) << e.what();
    }
  }
  // In memory: slice_frames and to().
  io::CaptureResult m;
  m.theta = theta.to(torch::kFloat);
  auto d = m.to(torch::kDouble);
  EXPECT_EQ(d.poses.scalar_type(), torch::kDouble);
  EXPECT_EQ(d.frame_index.size(0), N);
  auto s = d.slice_frames(1, 2);
  EXPECT_EQ(s.num_frames(), 2);
  EXPECT_TRUE(torch::equal(s.frame_index, torch::tensor({1, 2}, torch::kLong)));
  EXPECT_THROW(d.slice_frames(3, 2), ConfigError);
}

TEST(CaptureResult, NonFiniteParametersAreRefusedOnRead) {
  // A NaN or an infinity in the SMPL parameters names the file, the dataset and the first bad frame
  // (docs/bad_input.md, capture result NaN/Inf), instead of reaching the BVH export or fuse unnamed.
  const auto dir = smplcap::testing::temp_dir("capture_result_nonfinite");
  const int64_t N = 6;
  const at::Tensor theta = torch::randn({N, 85}, torch::kDouble);
  struct Case {
    const char* dataset;
    int64_t row, col;
    double value;
    const char* shown;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const Case& c : {Case{"theta", 3, 50, nan, "nan"}, Case{"poses", 2, 10, inf, "inf"},
                        Case{"cameras", 4, 0, -inf, "-inf"}, Case{"betas", 0, 9, nan, "nan"},
                        Case{"theta_init", 4, 84, inf, "inf"}, Case{"poses_init", 1, 0, nan, "nan"}}) {
    const std::string name = c.dataset;
    const std::string path = dir + "/" + name + ".h5";
    io::H5File::create_atomic(path, [&](io::H5File& h) {
      at::Tensor t = name.rfind("theta", 0) == 0 ? theta.clone()
                     : name.rfind("poses", 0) == 0 ? theta.narrow(1, 3, 72).contiguous()
                     : name == "betas"              ? theta.narrow(1, 75, 10).contiguous()
                                                    : theta.narrow(1, 0, 3).contiguous();
      t[c.row][c.col] = c.value;
      t[N - 1][0] = c.value;  // a later bad frame too: the first is named
      h.write(c.dataset, t);
      if (name != "theta") h.write("theta", theta);  // the split parts need theta beside them
    });
    try {
      io::read_capture_result(path);
      ADD_FAILURE() << name << ": no error";
    } catch (const FormatError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path + ": dataset '" + name + "' holds a non-finite value (" + c.shown + ") at frame " +
                       std::to_string(c.row) + ", column " + std::to_string(c.col) + " (2 of 6 frames); expected finite SMPL parameters"),
                std::string::npos)
          << m;
    }
  }
}
