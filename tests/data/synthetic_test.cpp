// SPDX-License-Identifier: BSD-3-Clause
// Synthetic sets round-trip: written by the generator in each real format, read by the readers.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>
#include <filesystem>

#include "smplcap/body/joint_sets.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/data/readers.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/openpose.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::data;
namespace fs = std::filesystem;

namespace {
const body::SMPL& model() {
  static body::SMPL m(body::make_synthetic_model());
  return m;
}
SyntheticDataOptions small(const std::string& fmt) {
  SyntheticDataOptions o;
  o.format(fmt);
  o.count(3);
  o.width(160);
  o.height(160);
  o.focal(300);
  o.seed(7);
  return o;
}
}  // namespace

TEST(Synthetic, FormatsRoundTripThroughTheReaders) {
  std::string base = smplcap::testing::temp_dir("synthetic");
  // The reference labels: the h36m format keeps everything (2D, 3D, SMPL).
  std::string h36m = make_synthetic_data(model(), base + "/h36m", small("h36m"));
  ReaderOptions check;
  check.check_images(true);
  Annotations ref = read_h36m(h36m, check);
  ASSERT_EQ(ref.size(), 3);
  EXPECT_TRUE(ref.has_smpl.all().item<bool>());
  EXPECT_TRUE(ref.has_3d.all().item<bool>());
  Annotations npz = read_spin_npz(base + "/h36m/h36m_train.npz", check, "h36m");
  EXPECT_TRUE(torch::allclose(npz.keypoints3d, ref.keypoints3d));
  EXPECT_TRUE(torch::allclose(npz.pose, ref.pose));
  // Keypoints lie in the image and the body is visible.
  at::Tensor vis = ref.keypoints2d.narrow(1, 0, 14).select(-1, 2);
  EXPECT_GT(vis.sum().item<float>(), 30);
  for (const char* fmt : {"lsp", "lsp_ext", "mpii", "coco"}) {
    std::string path = make_synthetic_data(model(), base + "/" + fmt, small(fmt));
    Annotations a = read_annotations(path, "auto", check);
    ASSERT_EQ(a.size(), 3) << fmt;
    // Same seed → same scenes → same labels in every format (as far as the format carries them).
    at::Tensor k = a.keypoints2d.narrow(1, 0, 12), r = ref.keypoints2d.narrow(1, 0, 12);
    EXPECT_TRUE(torch::allclose(k, r, 0, 1e-3)) << fmt;
    EXPECT_TRUE(torch::allclose(a.keypoints2d, ref.keypoints2d.index_select(0, torch::arange(3)) *
                                                   (a.keypoints2d != 0).any(-1, true), 0, 1e-3)) << fmt;
  }
  std::string mocap = make_synthetic_data(model(), base + "/mocap", small("mocap"));
  MocapSet m = read_mocap(mocap);
  EXPECT_EQ(m.size(), 3);
  EXPECT_EQ(m.pose.sizes(), (std::vector<int64_t>{3, 72}));
  // Determinism: the same seed writes the same labels.
  std::string again = make_synthetic_data(model(), base + "/h36m_again", small("h36m"));
  EXPECT_TRUE(torch::equal(read_h36m(again).keypoints2d, ref.keypoints2d));
}

TEST(Synthetic, VideoHasTPoseFirstAndTwoCameras) {
  std::string dir = smplcap::testing::temp_dir("synthetic_video");
  auto o = small("video");
  o.count(4);
  std::string gt = make_synthetic_data(model(), dir, o);
  auto arrays = io::read_npz(gt);
  EXPECT_EQ(arrays.at("pose").tensor.sizes(), (std::vector<int64_t>{4, 72}));
  EXPECT_EQ(arrays.at("keypoints2d").tensor.sizes(), (std::vector<int64_t>{2, 4, 19, 3}));
  EXPECT_EQ(arrays.at("pose").tensor[0].narrow(0, 3, 69).abs().sum().item<double>(), 0);
  EXPECT_TRUE(fs::exists(dir + "/cam0/frame_000000.jpg"));
  EXPECT_TRUE(fs::exists(dir + "/cam1/frame_000003.jpg"));
}

TEST(Synthetic, VideoWritesOpenPoseThatTheReaderTakesBack) {
  // Clean: the OpenPose files are the ground-truth 2D labels (head top: no BODY_25 joint).
  std::string dir = smplcap::testing::temp_dir("synthetic_video_openpose");
  auto o = small("video");
  o.count(5);
  std::string gt = make_synthetic_data(model(), dir + "/clean", o);
  const at::Tensor labels = io::read_npz(gt).at("keypoints2d").tensor.to(torch::kFloat);  // [2, 5, 19, 3]
  for (int c = 0; c < 2; ++c) {
    io::OpenPoseSequence seq = io::read_openpose(dir + "/clean/openpose_cam" + std::to_string(c));
    ASSERT_EQ(seq.people.size(), 5u);
    EXPECT_EQ(seq.layout, "body25");
    for (int64_t t = 0; t < 5; ++t) {
      EXPECT_EQ(seq.frame_index[static_cast<size_t>(t)], t);
      ASSERT_EQ(seq.people[static_cast<size_t>(t)].size(0), 1);
      const at::Tensor got = body::map_joints(seq.people[static_cast<size_t>(t)][0], body::joint_map(seq.layout)),
                       want = labels[c][t];
      const at::Tensor vis = want.select(1, 2) > 0;
      vis[13] = false;  // head top
      EXPECT_TRUE(torch::allclose(got.index({vis}).narrow(1, 0, 2), want.index({vis}).narrow(1, 0, 2), 0, 1e-3));
      EXPECT_TRUE(torch::allclose(got.index({vis}).select(1, 2), torch::full({vis.sum().item<int64_t>()}, 0.9f)));
      EXPECT_EQ(got[13][2].item<float>(), 0.0f);
    }
  }
  // Detector-like: the same frames, keypoints moved by about the noise, some dropped, some frames swapped.
  o.count(40);
  o.keypoint_noise(2.0);
  o.keypoint_drop(0.1);
  o.keypoint_swap(0.1);
  std::string gt2 = make_synthetic_data(model(), dir + "/noisy", o);
  const at::Tensor ref = io::read_npz(gt2).at("keypoints2d").tensor.to(torch::kFloat)[0];  // camera 0 [40, 19, 3]
  io::OpenPoseSequence seq = io::read_openpose(dir + "/noisy/openpose_cam0");
  int64_t visible = 0, dropped = 0, swapped = 0;
  double err2 = 0;
  int64_t n_err = 0;
  for (int64_t t = 0; t < 40; ++t) {
    const at::Tensor got = body::map_joints(seq.people[static_cast<size_t>(t)][0], body::joint_map(seq.layout));
    // A swapped frame has its right wrist where the left one is (x differs by the body's width).
    const bool swap = (got[6][2].item<float>() > 0 && ref[t][11][2].item<float>() > 0 &&
                       (got[6].narrow(0, 0, 2) - ref[t][11].narrow(0, 0, 2)).norm().item<double>() < 10 &&
                       (ref[t][6].narrow(0, 0, 2) - ref[t][11].narrow(0, 0, 2)).norm().item<double>() > 30);
    swapped += swap;
    for (int j = 0; j < 13; ++j) {
      if (ref[t][j][2].item<float>() <= 0) continue;
      ++visible;
      if (got[j][2].item<float>() == 0) {
        ++dropped;
        continue;
      }
      const double e2 = (got[j].narrow(0, 0, 2) - ref[t][j].narrow(0, 0, 2)).pow(2).sum().item<double>();
      if (!swap && e2 < 15.0 * 15.0) {  // (a swapped joint the heuristic above missed is tens of px off)
        err2 += e2;
        ++n_err;
      }
    }
  }
  ASSERT_GT(visible, 300);
  const double drop_rate = double(dropped) / double(visible);
  EXPECT_GT(drop_rate, 0.04);
  EXPECT_LT(drop_rate, 0.2);
  EXPECT_GE(swapped, 1);
  EXPECT_LE(swapped, 12);
  // Per-axis standard deviation of the noise: sqrt(E[dx² + dy²] / 2) ≈ 2 px.
  const double sigma = std::sqrt(err2 / double(n_err) / 2);
  EXPECT_GT(sigma, 1.5);
  EXPECT_LT(sigma, 2.6);
}
