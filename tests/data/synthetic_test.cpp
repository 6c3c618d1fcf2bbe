// SPDX-License-Identifier: BSD-3-Clause
// Synthetic sets round-trip: written by the generator in each real format, read by the readers.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "smplcap/body/synthetic.h"
#include "smplcap/data/readers.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/npy.h"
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
  o.format = fmt;
  o.count = 3;
  o.width = 160;
  o.height = 160;
  o.focal = 300;
  o.seed = 7;
  return o;
}
}  // namespace

TEST(Synthetic, FormatsRoundTripThroughTheReaders) {
  std::string base = smplcap::testing::temp_dir("synthetic");
  // The reference labels: the h36m format keeps everything (2D, 3D, SMPL).
  std::string h36m = make_synthetic_data(model(), base + "/h36m", small("h36m"));
  ReaderOptions check;
  check.check_images = true;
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
  o.count = 4;
  std::string gt = make_synthetic_data(model(), dir, o);
  auto arrays = io::read_npz(gt);
  EXPECT_EQ(arrays.at("pose").tensor.sizes(), (std::vector<int64_t>{4, 72}));
  EXPECT_EQ(arrays.at("keypoints2d").tensor.sizes(), (std::vector<int64_t>{2, 4, 19, 3}));
  EXPECT_EQ(arrays.at("pose").tensor[0].narrow(0, 3, 69).abs().sum().item<double>(), 0);
  EXPECT_TRUE(fs::exists(dir + "/cam0/frame_000000.jpg"));
  EXPECT_TRUE(fs::exists(dir + "/cam1/frame_000003.jpg"));
}
