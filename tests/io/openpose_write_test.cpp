// SPDX-License-Identifier: BSD-3-Clause
// io::write_openpose_file: what it writes, read_openpose_file + body's COCO-18 map read back.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <nlohmann/json.hpp>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/openpose.h"
#include "test_util.h"

using namespace smplcap;

TEST(OpenPoseWrite, RoundTripsTheNineteenKeypoints) {
  const auto dir = smplcap::testing::temp_dir("openpose_write");
  torch::manual_seed(2);
  auto kp = torch::rand({2, 19, 3}) * 100;
  kp.select(1, 13).zero_();  // head top: COCO-18 has none
  kp[1][4].zero_();          // an undetected keypoint
  const std::string path = dir + "/clip_000000000000_keypoints.json";
  const auto& coco18 = body::joint_map("coco18");
  io::write_openpose_file(path, body::unmap_joints(kp, coco18));
  auto j = nlohmann::json::parse(read_file(path));
  ASSERT_EQ(j["people"].size(), 2u);
  EXPECT_EQ(j["people"][0]["pose_keypoints_2d"].size(), 54u);  // COCO-18
  auto back = body::map_joints(io::read_openpose_file(path), coco18);
  EXPECT_TRUE(torch::allclose(back, kp));
  auto seq = io::read_openpose(dir);
  EXPECT_EQ(seq.layout, "coco18");
  EXPECT_EQ(seq.frame_index[0], 0);
  io::write_openpose_file(path, torch::zeros({0, 18, 3}));  // nobody
  EXPECT_EQ(io::read_openpose_file(path).size(0), 0);
  EXPECT_THROW(io::write_openpose_file(path, torch::zeros({1, 17, 3})), ConfigError);
  EXPECT_THROW(io::write_openpose_file(path, torch::zeros({1, 19, 3})), ConfigError);  // map through body first
}
