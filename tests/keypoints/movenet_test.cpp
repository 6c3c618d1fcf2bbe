// SPDX-License-Identifier: BSD-3-Clause
// MoveNet's pre- and post-processing: COCO-17 → 19, the tutorial's letterbox and crop region, TF's
// crop_and_resize, the missing-model error, and detect() on frames with nobody and odd channel counts.
#include "smplcap/keypoints/movenet.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "models_util.h"
#include "smplcap/core/error.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::keypoints;

TEST(MoveNet, CocoToNineteenKeypoints) {
  auto coco = torch::zeros({17, 3});
  for (int j = 0; j < 17; ++j) coco[j] = torch::tensor({10.f * j, 100.f + j, 0.5f + 0.01f * j});
  coco[kLeftEar][2] = 0.1;  // below the threshold
  auto kp = coco_to_keypoints(coco, 0.2);
  ASSERT_EQ(kp.sizes(), (std::vector<int64_t>{19, 3}));
  // body/joint_sets.h order: right ankle first, left ear 17, right ear 18.
  EXPECT_TRUE(torch::equal(kp[0], coco[kRightAnkle]));
  EXPECT_TRUE(torch::equal(kp[3], coco[kLeftHip]));
  EXPECT_TRUE(torch::equal(kp[8], coco[kRightShoulder]));
  EXPECT_TRUE(torch::equal(kp[14], coco[kNose]));
  EXPECT_TRUE(torch::equal(kp[18], coco[kRightEar]));
  EXPECT_TRUE(torch::equal(kp[17], torch::zeros({3})));  // left ear below threshold: all zero
  // Neck: the shoulders' midpoint, the smaller confidence; head top: none.
  auto ls = coco[kLeftShoulder], rs = coco[kRightShoulder];
  EXPECT_FLOAT_EQ(kp[12][0].item<float>(), 0.5f * (ls[0] + rs[0]).item<float>());
  EXPECT_FLOAT_EQ(kp[12][1].item<float>(), 0.5f * (ls[1] + rs[1]).item<float>());
  EXPECT_FLOAT_EQ(kp[12][2].item<float>(), std::min(ls[2].item<float>(), rs[2].item<float>()));
  EXPECT_TRUE(torch::equal(kp[13], torch::zeros({3})));
  coco[kRightShoulder][2] = 0.05;
  EXPECT_TRUE(torch::equal(coco_to_keypoints(coco.unsqueeze(0), 0.2)[0][12], torch::zeros({3})));
}

TEST(MoveNet, LetterboxAndCropRegion) {
  // 480 × 640: a 640-px square centred on the image (rows −80 … 559 in pixel centres).
  auto r = MoveNetImpl::letterbox(480, 640);
  EXPECT_DOUBLE_EQ(r.x0, 0);
  EXPECT_DOUBLE_EQ(r.x1, 639);
  EXPECT_DOUBLE_EQ(r.y0, -80);
  EXPECT_DOUBLE_EQ(r.y1, 559);
  // No torso seen → letterbox.
  auto coco = torch::zeros({17, 3});
  auto n = MoveNetImpl::next_region(coco, 480, 640, 0.2);
  EXPECT_DOUBLE_EQ(n.y0, -80);
  // A standing person: hips at (300, 300) ± 20, shoulders 100 px above, ankles 200 px below.
  auto set = [&](int j, double x, double y) { coco[j] = torch::tensor({x, y, 0.9}); };
  set(kLeftHip, 320, 300);
  set(kRightHip, 280, 300);
  set(kLeftShoulder, 330, 200);
  set(kRightShoulder, 270, 200);
  set(kLeftAnkle, 320, 450);
  set(kRightAnkle, 280, 450);
  n = MoveNetImpl::next_region(coco, 480, 640, 0.2);
  // Half size: max(1.9 · torso (100 px up), 1.2 · body (150 px down)) = 190, centred on the hips.
  EXPECT_DOUBLE_EQ(n.x0, 300 - 190);
  EXPECT_DOUBLE_EQ(n.x1, 300 + 190);
  EXPECT_DOUBLE_EQ(n.y0, 300 - 190);
  EXPECT_DOUBLE_EQ(n.y1, 300 + 190);
}

TEST(MoveNet, CropAndResizeAsTensorFlow) {
  auto img = torch::arange(4 * 6 * 3, torch::kInt32).to(torch::kByte).view({4, 6, 3});
  // The region of the image's pixel centres with as many samples as pixels: the image itself.
  auto same = crop_and_resize(img.narrow(1, 0, 4).contiguous(), CropRegion{0, 0, 3, 3}, 4);
  EXPECT_TRUE(torch::equal(same, img.narrow(1, 0, 4).to(torch::kFloat)));
  // Half-way samples interpolate; samples outside the image are 0.
  auto c = crop_and_resize(img, CropRegion{-1, 0.5, 1, 1.5}, 3);  // x −1, 0, 1 at y 0.5, 1, 1.5
  auto f = img.to(torch::kFloat);
  EXPECT_TRUE(torch::equal(c[0][0], torch::zeros({3})));
  EXPECT_TRUE(torch::allclose(c[0][1], 0.5 * (f[0][0] + f[1][0])));
  EXPECT_TRUE(torch::allclose(c[2][2], 0.25 * (f[1][1] + f[2][1] + f[1][1] + f[2][1])));
  EXPECT_THROW(crop_and_resize(img.view({4, 18}), CropRegion{}, 3), ConfigError);
}

TEST(MoveNet, MissingModelNamesTheFetchCommand) {
  const auto dir = smplcap::testing::temp_dir("no_models");
  try {
    MoveNet net(MoveNetOptions().models_dir(dir));
    FAIL() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("tools/fetch_models.sh"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("./dev.sh deps"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MoveNet(MoveNetOptions().variant("medium")), ConfigError);
}

TEST(MoveNet, NobodyGivesZerosAndOddChannelsWork) {
  SMPLCAP_REQUIRE_MOVENET("lightning", false);
  MoveNet net;
  EXPECT_EQ(net->input_size(), 192);
  EXPECT_THROW(net->forward(torch::zeros({1, 100, 100, 3}, torch::kByte)), ConfigError);
  EXPECT_THROW(net->forward(torch::zeros({1, 192, 192, 3})), ConfigError);  // float: not 0–255 ints
  auto raw = net->forward(torch::full({2, 192, 192, 3}, 128, torch::kByte));
  EXPECT_EQ(raw.sizes(), (std::vector<int64_t>{2, 1, 17, 3}));
  // An empty grey wall: no keypoint passes the threshold; results are zeros, never NaN.
  auto frames = torch::full({3, 120, 200, 3}, 90, torch::kByte);
  auto det = net->detect(frames);
  EXPECT_EQ(det.keypoints.sizes(), (std::vector<int64_t>{3, 19, 3}));
  EXPECT_FALSE(det.keypoints.isnan().any().item<bool>());
  auto conf = det.keypoints.select(-1, 2);
  EXPECT_TRUE(((conf == 0) | (conf >= 0.2)).all().item<bool>());
  // Gray [H, W] and RGBA frames are the RGB frame's result.
  torch::manual_seed(1);
  auto rgb = torch::randint(0, 256, {150, 100, 1}, torch::kInt32).to(torch::kByte).expand({150, 100, 3}).contiguous();
  auto want = net->detect(std::vector<at::Tensor>{rgb}).coco;
  EXPECT_TRUE(torch::equal(net->detect(std::vector<at::Tensor>{rgb.select(2, 0)}).coco, want));
  auto rgba = torch::cat({rgb, torch::full({150, 100, 1}, 7, torch::kByte)}, 2);
  EXPECT_TRUE(torch::equal(net->detect(std::vector<at::Tensor>{rgba}).coco, want));
  EXPECT_THROW(net->detect(std::vector<at::Tensor>{torch::zeros({0, 5, 3}, torch::kByte)}), ConfigError);
  EXPECT_THROW(net->detect(std::vector<at::Tensor>{torch::zeros({5, 5, 2}, torch::kByte)}), ConfigError);
}
