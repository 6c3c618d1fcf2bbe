// SPDX-License-Identifier: BSD-3-Clause
// Training-pose sets (data/motions.h): the SMPL fit to joint positions against poses whose joints
// are known, the file's round trip and its errors.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <limits>
#include <random>

#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/data/motions.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/npy.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::data;

namespace {
const body::SMPL& pose_model() {
  static body::SMPL m(body::make_synthetic_model());
  return m;
}
const std::vector<int64_t> kJoints = {1, 2, 4, 5, 7, 8, 10, 11, 12, 15, 16, 17, 18, 19, 20, 21, 22, 23};

// Joints of known poses: plausible body poses, turned about y by any heading and moved.
struct Known {
  at::Tensor pose, transl, joints;
};
Known known_poses(int64_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Known k;
  k.pose = sample_plausible_poses(n, rng).to(torch::kFloat);
  k.pose.select(1, 1).copy_(torch::linspace(-3.0, 3.0, n));  // global orientation: every heading
  k.transl = torch::tensor({0.3f, 0.9f, 4.0f}).expand({n, 3}).clone();
  body::SMPLInput in;
  in.pose = k.pose;
  in.transl = k.transl;
  k.joints = pose_model().forward_joints(in).joints.index_select(1, torch::tensor(kJoints));
  return k;
}
}  // namespace

TEST(PoseFit, RecoversTheJointsOfKnownPoses) {
  const Known k = known_poses(6, 3);
  const PoseFit f = fit_poses_to_joints(pose_model(), k.joints, kJoints, PoseFitOptions().iterations(300).fit_betas(false));
  ASSERT_EQ(f.poses.sizes(), (std::vector<int64_t>{6, 72}));
  // The residual is what it says: the fitted joints against the targets, mm per joint.
  const at::Tensor d = (f.joints - k.joints).norm(2, 2).mean(1) * 1000;
  EXPECT_TRUE(torch::allclose(d, f.residual_mm, 1e-4, 1e-3));
  EXPECT_LT(f.residual_mm.max().item<double>(), 10.0);
  // The forward of the fitted parameters gives the fitted joints.
  body::SMPLInput in;
  in.pose = f.poses;
  in.transl = f.transl;
  const at::Tensor again = pose_model().forward_joints(in).joints.index_select(1, torch::tensor(kJoints));
  EXPECT_TRUE(torch::allclose(again, f.joints, 1e-5, 1e-5));
  // Without iterations the start (rest pose turned onto the targets) is far worse: the fit fits.
  const PoseFit f0 = fit_poses_to_joints(pose_model(), k.joints, kJoints, PoseFitOptions().iterations(0));
  EXPECT_GT(f0.residual_mm.mean().item<double>(), 3 * f.residual_mm.mean().item<double>());
  // The start already faces the targets' way: its residual is that of the rest pose, not of a
  // body turned round (Kabsch on the mapped joints).
  EXPECT_LT(f0.residual_mm.max().item<double>(), 250.0);
}

TEST(PoseFit, BadInputIsNamed) {
  EXPECT_THROW(fit_poses_to_joints(pose_model(), torch::zeros({2, 3, 3}), {1, 2}), ConfigError);
  EXPECT_THROW(fit_poses_to_joints(pose_model(), torch::zeros({2, 2, 3}), {1, 24}), ConfigError);
  EXPECT_THROW(fit_poses_to_joints(pose_model(), torch::full({2, 2, 3}, NAN), {1, 2}), ConfigError);
  EXPECT_THROW(fit_poses_to_joints(pose_model(), torch::zeros({2, 2}), {1, 2}), ConfigError);
}

TEST(PoseSet, RoundTripsAndRefusesBadFiles) {
  const std::string dir = smplcap::testing::temp_dir("pose_set");
  PoseSet s;
  const int64_t N = 5, M = 3;
  s.poses = torch::randn({N, 72}) * 0.3;
  s.betas = torch::randn({N, 10});
  s.clip = torch::tensor({0, 0, 1, 1, 1});
  s.frame = torch::arange(N);
  s.clips = {"cmu_a", "cmu_b"};
  s.kind = torch::tensor({0, 1, 1, 0, 0});
  s.kinds = {"walk", "jump"};
  s.joint_index = torch::tensor({1, 2, 4});
  s.joints = torch::randn({N, M, 3});
  s.residual_mm = torch::rand({N}) * 10;
  const std::string path = dir + "/set.npz";
  write_pose_set(s, path);
  const PoseSet r = read_pose_set(path);
  EXPECT_EQ(r.clips, s.clips);
  EXPECT_EQ(r.kinds, s.kinds);
  EXPECT_TRUE(torch::equal(r.clip, s.clip));
  EXPECT_TRUE(torch::equal(r.joint_index, s.joint_index));
  EXPECT_TRUE(torch::allclose(r.poses, s.poses, 0, 2e-3));  // float16
  EXPECT_TRUE(torch::allclose(r.residual_mm, s.residual_mm));
  // Stored as the file comment says.
  auto z = io::read_npz(path);
  EXPECT_EQ(z.at("poses").descr, "<f2");
  EXPECT_EQ(z.at("joints").descr, "<f2");
  // Bad files name the file and the key.
  auto expect_format_error = [&](std::map<std::string, io::NpyArray> arrays, const std::string& key) {
    const std::string bad = dir + "/bad.npz";
    io::write_npz(bad, arrays);
    try {
      read_pose_set(bad);
      ADD_FAILURE() << "no error for " << key;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos) << e.what();
    }
  };
  auto without = z;
  without.erase("kinds");
  expect_format_error(without, "kinds");
  auto out_of_range = z;
  out_of_range.at("clip").tensor = torch::tensor({0, 0, 1, 1, 2}, torch::kInt);
  expect_format_error(out_of_range, "clip");
  auto wrong_shape = z;
  wrong_shape.at("betas").tensor = torch::zeros({N, 9});
  wrong_shape.at("betas").shape = {N, 9};
  expect_format_error(wrong_shape, "betas");
  auto not_finite = z;
  not_finite.at("poses").tensor = torch::full({N, 72}, NAN);
  expect_format_error(not_finite, "poses");
  // A write of an inconsistent set is refused before a byte is written.
  PoseSet w = s;
  w.kind = torch::tensor({0, 1, 2, 0, 0});
  EXPECT_THROW(write_pose_set(w, dir + "/never.npz"), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(dir + "/never.npz"));
}

// The shipped set (data/poses/cmu_poses.npz, tools/fit_cmu_poses.py; SOURCES.md beside it).
namespace {
std::string shipped_pose_set() {
  return (std::filesystem::path(SMPLCAP_SAMPLES).parent_path().parent_path() / "data" / "poses" / "cmu_poses.npz")
      .string();
}
}  // namespace

TEST(PoseSet, ShippedPosesReproduceTheirFittedJoints) {
  const PoseSet s = read_pose_set(shipped_pose_set());
  ASSERT_GT(s.size(), 1000);
  EXPECT_LT(std::filesystem::file_size(shipped_pose_set()), 5u << 20);
  body::SMPLInput in;
  in.pose = s.poses;
  in.betas = s.betas;
  const at::Tensor j = pose_model().forward_joints(in).joints.index_select(1, s.joint_index);
  const at::Tensor d = (j - s.joints).norm(2, 2).mean(1) * 1000;  // mm per joint, per frame
  // Within the fit's residual, plus float16's rounding of the stored poses and joints.
  EXPECT_LT((d - s.residual_mm).max().item<double>(), 3.0);
  EXPECT_LT((d - s.residual_mm).abs().mean().item<double>(), 1.0);
  EXPECT_LT(s.residual_mm.mean().item<double>(), 10.0);
}

TEST(PoseSet, NoEvaluationClipIsInTheTrainingPoses) {
  const PoseSet s = read_pose_set(shipped_pose_set());
  // The evaluation clips (demo and reproduce, demo/reproduce.cpp's tasks) are scripted motions
  // rendered with seed 7; the training poses are CMU's, by name ...
  std::vector<std::string> scripted = complex_motions();
  scripted.push_back("arm_raise");
  scripted.push_back("arm_raise_fast");
  for (const auto& c : s.clips) {
    EXPECT_EQ(c.rfind("cmu_", 0), 0u) << c;
    for (const auto& m : scripted) EXPECT_EQ(c.find(m), std::string::npos) << c << " names " << m;
  }
  // ... and by content: no training pose within 0.05 rad (every body joint) of a frame of any of them.
  std::vector<at::Tensor> frames = {arm_raise_motion(264, false), arm_raise_motion(264, true)};
  for (const auto& m : complex_motions()) frames.push_back(complex_motion(m, 264).pose);
  const at::Tensor eval = torch::cat(frames).narrow(1, 3, 69).to(torch::kFloat);
  const at::Tensor train = s.poses.narrow(1, 3, 69);
  const at::Tensor dist = torch::cdist(train, eval, std::numeric_limits<double>::infinity());
  EXPECT_GT(dist.min().item<double>(), 0.05);
  // The test bites: a scripted frame slipped into the set would be found.
  const at::Tensor leaked = torch::cat({train.narrow(0, 0, 10), eval.narrow(0, 100, 1)});
  EXPECT_LT(torch::cdist(leaked, eval, std::numeric_limits<double>::infinity()).min().item<double>(), 0.05);
}
