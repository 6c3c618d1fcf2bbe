// SPDX-License-Identifier: BSD-3-Clause
// iPi-style sets (BVH + subject.json + frames) and MPI-INF-3DHP camera calibration files.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "smplcap/body/bvh_kinematics.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/bvh_keypoints.h"
#include "smplcap/data/readers.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/npy.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::data;
namespace fs = std::filesystem;

namespace {

const body::SMPL& body_model() {
  static body::SMPL m(body::make_synthetic_model());
  return m;
}

SyntheticDataOptions small_ipi(int64_t frames) {
  SyntheticDataOptions o;
  o.format("ipi");
  o.count(frames);
  o.sequences(2);
  o.width(160);
  o.height(160);
  o.focal(300);
  o.seed(11);
  return o;
}

// A sequence folder with `bvh` as motion.bvh and one camera at (0, 0, −d) looking along +z.
std::string make_sequence(const std::string& dir, const std::string& bvh_text, double height_m, double d) {
  fs::create_directories(dir);
  write_file_atomically(dir + "/motion.bvh", bvh_text);
  nlohmann::json cam = nlohmann::json::object();
  cam["name"] = "c0";
  cam["K"] = nlohmann::json::parse("[[500, 0, 320], [0, 510, 240], [0, 0, 1]]");
  cam["R"] = nlohmann::json::parse("[1, 0, 0, 0, 1, 0, 0, 0, 1]");  // flat row-major is accepted too
  cam["t"] = nlohmann::json::array({0.0, 0.0, d});
  nlohmann::json subject = nlohmann::json::object();
  subject["height_m"] = height_m;
  subject["cameras"] = nlohmann::json::array({cam});
  write_file_atomically(dir + "/subject.json", subject.dump());
  return dir;
}

}  // namespace

TEST(Ipi, SyntheticSetRoundTripsThroughTheReader) {
  const std::string root = smplcap::testing::temp_dir("ipi_synth");
  const int64_t T = 4;
  ASSERT_EQ(make_synthetic_data(body_model(), root, small_ipi(T)), root);
  ReaderOptions check;
  check.check_images(true);
  Annotations a = read_ipi(root, check);
  // 2 sequences × 2 cameras × 4 frames, sequence-major, then camera, then frame.
  ASSERT_EQ(a.size(), 2 * 2 * T);
  EXPECT_EQ(a.dataset, "ipi");
  EXPECT_EQ(a.image_paths[0], "subject01/frames/cam0/frame_000001.jpg");  // first_frame = 1
  EXPECT_EQ(a.image_paths[static_cast<size_t>(T)], "subject01/frames/cam1/frame_000001.jpg");
  EXPECT_EQ(a.image_paths[static_cast<size_t>(2 * T + T - 1)], "subject02/frames/cam0/frame_000004.jpg");
  EXPECT_TRUE(a.has_3d.all().item<bool>());
  EXPECT_TRUE(a.has_height.all().item<bool>());
  EXPECT_FALSE(a.has_smpl.any().item<bool>());
  auto gt = io::read_npz(root + "/ground_truth.npz");
  at::Tensor g3 = gt.at("keypoints3d").tensor, g2 = gt.at("keypoints2d").tensor;
  ASSERT_EQ(g3.sizes(), a.keypoints3d.sizes());
  // Through BVH text (6 decimals of cm and degrees) and float32: 0.1 mm and 0.01 px.
  EXPECT_TRUE(torch::allclose(a.keypoints3d.to(torch::kDouble), g3, 0, 1e-4));
  EXPECT_TRUE(torch::allclose(a.keypoints2d.to(torch::kDouble), g2, 0, 1e-2));
  EXPECT_GT(a.keypoints2d.narrow(1, 0, 14).select(2, 2).sum().item<float>(), 0.8 * 14 * 16);
  // The skeleton has no face points: visibility 0.
  EXPECT_EQ(a.keypoints3d.narrow(1, 14, 5).abs().sum().item<float>(), 0);
  EXPECT_EQ(a.keypoints2d.narrow(1, 14, 5).abs().sum().item<float>(), 0);
  // Heights: f_h(β) of each subject, recomputed here from the stored betas.
  at::Tensor betas = gt.at("betas").tensor;
  at::Tensor h = body_model().height(betas.to(torch::kFloat)).to(torch::kDouble);
  EXPECT_NEAR(a.height[0].item<float>(), h[0].item<double>(), 1e-5);
  EXPECT_NEAR(a.height[2 * T].item<float>(), h[1].item<double>(), 1e-5);
  EXPECT_NE(h[0].item<double>(), h[1].item<double>());
  // Intrinsics: the generator's pinhole camera.
  EXPECT_TRUE(torch::allclose(a.intrinsics[0], torch::tensor({300.f, 300.f, 79.5f, 79.5f})));
  // Independent of the generator's labels: SMPL's joints for the stored pose, moved into camera 1
  // of subject 2 with the stored extrinsics, against the reader's LSP keypoints.
  const int64_t s = 1, c = 1;
  body::SMPLInput in;
  in.pose = gt.at("pose").tensor[s].to(torch::kFloat);
  in.betas = betas[s].expand({T, 10}).to(torch::kFloat);
  in.transl = gt.at("transl").tensor[s].to(torch::kFloat);
  at::Tensor joints = body_model().forward_joints(in).joints.to(torch::kDouble);  // [T, 24, 3]
  at::Tensor R = gt.at("R").tensor[s][c], t = gt.at("t").tensor[s][c];
  const int64_t smpl_of_lsp[13] = {8, 5, 2, 1, 4, 7, 21, 19, 17, 16, 18, 20, 12};
  for (int k = 0; k < 13; ++k) {
    at::Tensor expect = torch::matmul(joints.select(1, smpl_of_lsp[k]), R.t()) + t;  // [T, 3]
    at::Tensor got = a.keypoints3d.narrow(0, (2 * s + c) * T, T).select(1, k).narrow(1, 0, 3).to(torch::kDouble);
    EXPECT_TRUE(torch::allclose(got, expect, 0, 2e-4)) << "keypoint " << k;
  }
  // Head top lies above the neck (camera y points down) in the first frame (T-pose).
  EXPECT_LT(a.keypoints3d[0][13][1].item<float>(), a.keypoints3d[0][12][1].item<float>());
  // frame_step keeps every n-th BVH frame.
  Annotations stepped = read_ipi(root, {}, 2);
  ASSERT_EQ(stepped.size(), 2 * 2 * 2);
  EXPECT_EQ(stepped.image_paths[1], "subject01/frames/cam0/frame_000003.jpg");
  EXPECT_TRUE(torch::allclose(stepped.keypoints3d[1], a.keypoints3d[2]));
  // One sequence folder alone, and read_annotations' auto detection.
  EXPECT_EQ(read_ipi(root + "/subject02").size(), 2 * T);
  EXPECT_EQ(read_ipi(root + "/subject02").image_paths[0], "subject02/frames/cam0/frame_000001.jpg");
  EXPECT_EQ(read_annotations(root).dataset, "ipi");
  // The BVH it wrote has iPi's names and 22 joints.
  io::Bvh bvh = io::read_bvh(root + "/subject01/motion.bvh");
  EXPECT_EQ(bvh.joints.size(), 22u);
  EXPECT_EQ(bvh.joints[0].name, "Hip");
  EXPECT_GE(bvh.find_joint("LShin"), 0);
  EXPECT_EQ(bvh.num_frames, T);
}

TEST(Ipi, RealSkeletonsMapByName) {
  const std::string base = smplcap::testing::temp_dir("ipi_real");
  struct Case {
    const char* file;
    std::vector<std::string> names;  // expected joint per LSP keypoint 0..12
  };
  const std::vector<Case> cases = {
      {"cmu_12_01_walk.bvh",
       {"RightFoot", "RightLeg", "RightUpLeg", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightHand", "RightForeArm",
        "RightArm", "LeftArm", "LeftForeArm", "LeftHand", "Neck"}},
      {"bvh_test2.bvh",
       {"RightAnkle", "RightKnee", "RightHip", "LeftHip", "LeftKnee", "LeftAnkle", "RightWrist", "RightElbow",
        "RightShoulder", "LeftShoulder", "LeftElbow", "LeftWrist", "Neck"}},
      {"bvh_test3.bvh",
       {"RightFoot", "RightLeg", "RightUpLeg", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightHand", "RightForeArm",
        "RightArm", "LeftArm", "LeftForeArm", "LeftHand", "Neck"}},
  };
  const double unit = 0.05, d = 8.0;
  for (const auto& c : cases) {
    const std::string text = read_file(smplcap::testing::shared_data(std::string("bvh/") + c.file));
    const std::string dir = make_sequence(base + "/" + fs::path(c.file).stem().string(), text, 1.8, d);
    Annotations a = read_ipi(dir, {}, 50, unit);
    io::Bvh bvh = io::read_bvh(dir + "/motion.bvh");
    ASSERT_EQ(a.size(), (bvh.num_frames + 49) / 50) << c.file;
    at::Tensor p = body::bvh_global_positions(bvh).index_select(0, torch::arange(0, bvh.num_frames, 50));
    for (int k = 0; k < 13; ++k) {
      const int j = bvh.find_joint(c.names[static_cast<size_t>(k)]);
      ASSERT_GE(j, 0) << c.names[static_cast<size_t>(k)];
      at::Tensor expect = p.select(1, j) * unit + torch::tensor({0.0, 0.0, d}, torch::kDouble);  // R = I
      EXPECT_TRUE(torch::allclose(a.keypoints3d.select(1, k).narrow(1, 0, 3).to(torch::kDouble), expect, 1e-5, 1e-5))
          << c.file << " keypoint " << k << " = " << c.names[static_cast<size_t>(k)];
      // 2D: u = fx·x/z + cx, v = fy·y/z + cy.
      at::Tensor u = expect.select(1, 0) / expect.select(1, 2) * 500 + 320,
                 v = expect.select(1, 1) / expect.select(1, 2) * 510 + 240;
      EXPECT_TRUE(torch::allclose(a.keypoints2d.select(1, k).select(1, 0).to(torch::kDouble), u, 1e-5, 1e-2));
      EXPECT_TRUE(torch::allclose(a.keypoints2d.select(1, k).select(1, 1).to(torch::kDouble), v, 1e-5, 1e-2));
    }
    // Head top: the End Site of Head.
    const int head = bvh.find_joint("Head");
    int site = -1;
    for (size_t e = 0; e < bvh.end_sites.size() && site < 0; ++e)
      if (bvh.end_sites[e].parent == head) site = static_cast<int>(e);
    ASSERT_GE(site, 0) << c.file;
    at::Tensor top =
        body::bvh_end_site_positions(bvh).index_select(0, torch::arange(0, bvh.num_frames, 50)).select(1, site);
    EXPECT_TRUE(torch::allclose(a.keypoints3d.select(1, 13).narrow(1, 0, 3).to(torch::kDouble),
                                top * unit + torch::tensor({0.0, 0.0, d}, torch::kDouble), 1e-5, 1e-5))
        << c.file;
    EXPECT_TRUE(torch::allclose(a.height, torch::full({a.size()}, 1.8f)));
    EXPECT_TRUE(torch::allclose(a.intrinsics[0], torch::tensor({500.f, 510.f, 320.f, 240.f})));
    EXPECT_EQ(a.image_paths[1], fs::path(c.file).stem().string() + "/frames/c0/frame_000050.jpg");
  }
  // Aliases: normalisation drops case, separators and rig prefixes.
  EXPECT_EQ(body::normalize_joint_name("mixamorig:LeftUpLeg"), "leftupleg");
  EXPECT_EQ(body::normalize_joint_name("m_avg_L_Hip"), "lhip");
  EXPECT_EQ(body::normalize_joint_name("Bip01 R Thigh"), "rthigh");
  EXPECT_EQ(body::normalize_joint_name("Left_knee"), "leftknee");
}

TEST(Ipi, MissingJointsAndBadSubjectFilesAreNamed) {
  const std::string base = smplcap::testing::temp_dir("ipi_bad");
  const std::string two =
      "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "JOINT Spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 5 0\n}\n}\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0 0 0 0 0 0 0\n";
  const std::string dir = make_sequence(base + "/seq", two, 1.7, 5);
  try {
    read_ipi(dir);
    FAIL();
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("motion.bvh"), std::string::npos) << m;
    EXPECT_NE(m.find("right_ankle (accepted: RAnkle, RightAnkle, RFoot, RightFoot)"), std::string::npos) << m;
    EXPECT_NE(m.find("head_top (accepted: HeadTop"), std::string::npos) << m;
    EXPECT_NE(m.find("Joints in the file: Hips, Spine"), std::string::npos) << m;
  }
  // subject.json without height_m, with a bad K, or missing.
  const std::string cmu = read_file(smplcap::testing::shared_data("bvh/cmu_12_01_walk.bvh"));
  const std::string ok = make_sequence(base + "/cmu", cmu, 1.7, 5);
  write_file_atomically(
      ok + "/subject.json",
      R"({"cameras": [{"name": "c", "K": [1,0,0,0,1,0,0,0,1], "R": [1,0,0,0,1,0,0,0,1], "t": [0,0,1]}]})");
  try {
    read_ipi(ok);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("subject.json: 'height_m'"), std::string::npos) << e.what();
  }
  write_file_atomically(
      ok + "/subject.json",
      R"({"height_m": 1.7, "cameras": [{"name": "c", "K": [1,0,0,0,1,0], "R": [1,0,0,0,1,0,0,0,1], "t": [0,0,1]}]})");
  try {
    read_ipi(ok);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras[0].K has 6 values, expected 3x3"), std::string::npos) << e.what();
  }
  fs::remove(ok + "/subject.json");
  EXPECT_THROW(read_ipi(ok), IoError);
  EXPECT_THROW(read_ipi(base + "/nothing"), IoError);
  EXPECT_THROW(read_ipi(smplcap::testing::temp_dir("ipi_empty")), IoError);
}

TEST(Mpi3dhpCalibration, ReadsTheSkeletoolFormat) {
  const std::string dir = smplcap::testing::temp_dir("3dhp_calib");
  // Layout of the real file: a header line, 7 lines per camera (values of S1/Seq1 camera 0).
  const std::string text =
      "Skeletool Camera Calibration File V1.0\n"
      "name          0\n"
      "  sensor      10 10\n"
      "  size        2048 2048\n"
      "  animated    0\n"
      "  intrinsic   1497.693 0 1024.704 0 0 1497.103 1051.394 0 0 0 1 0 0 0 0 1 \n"
      "  extrinsic   0.9650164 0.00488022 0.262144 -562.8666 -0.004488356 -0.9993728 0.0351275 1398.138 0.262151 "
      "-0.03507521 -0.9643893 3852.623 0 0 0 1 \n"
      "  radial      0\n"
      "name          1\r\n"
      "  sensor      10 10\r\n"
      "  size        1024 768\r\n"
      "  animated    0\r\n"
      "  intrinsic   1000 0 512 0 0 1001 384 0 0 0 1 0 0 0 0 1\r\n"
      "  extrinsic   1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\r\n"
      "  radial      0\r\n";
  write_file_atomically(dir + "/camera.calibration", text);
  auto cams = read_mpi_inf_3dhp_calibration(dir + "/camera.calibration");
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[0].name, "0");
  EXPECT_EQ(cams[0].width, 2048);
  EXPECT_DOUBLE_EQ(cams[0].fx(), 1497.693);
  EXPECT_DOUBLE_EQ(cams[0].fy(), 1497.103);
  EXPECT_DOUBLE_EQ(cams[0].cx(), 1024.704);
  EXPECT_DOUBLE_EQ(cams[0].cy(), 1051.394);
  EXPECT_DOUBLE_EQ(cams[0].extrinsic[3], -562.8666);
  EXPECT_DOUBLE_EQ(cams[0].extrinsic[11], 3852.623);
  EXPECT_EQ(cams[1].height, 768);
  EXPECT_DOUBLE_EQ(cams[1].fy(), 1001);
  // A truncated intrinsic line (line 6) and a camera without extrinsic are named.
  std::string bad = text;
  bad.replace(bad.find(" 0 0 0 1 \n"), 10, "\n");
  write_file_atomically(dir + "/bad.calibration", bad);
  try {
    read_mpi_inf_3dhp_calibration(dir + "/bad.calibration");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.calibration:6: 'intrinsic' of camera 0 has 12 values, expected 16"),
              std::string::npos)
        << e.what();
  }
  std::string no_ext = text.substr(0, text.find("  extrinsic"));
  write_file_atomically(dir + "/noext.calibration", no_ext);
  try {
    read_mpi_inf_3dhp_calibration(dir + "/noext.calibration");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("noext.calibration:2: camera 0 has no 'extrinsic' line"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_mpi_inf_3dhp_calibration(dir + "/missing.calibration"), IoError);
}
