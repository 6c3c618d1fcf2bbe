// SPDX-License-Identifier: BSD-3-Clause
// A keypoint drawn into the image lands where its transformed label says, after every transform.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <opencv2/imgcodecs.hpp>

#include "smplcap/core/error.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/loader.h"
#include "smplcap/data/preprocess.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::data;

namespace {
// A sample with 19 random keypoints inside a W×H image (a few missing).
Annotation random_annotation(int W, int H, uint64_t seed) {
  torch::manual_seed(seed);
  Annotation a;
  a.keypoints2d = torch::zeros({19, 3});
  a.keypoints2d.select(1, 0).copy_(torch::rand({19}) * (W * 0.6) + W * 0.2);
  a.keypoints2d.select(1, 1).copy_(torch::rand({19}) * (H * 0.6) + H * 0.2);
  a.keypoints2d.select(1, 2).fill_(1);
  a.keypoints2d[12].zero_();  // a missing joint stays missing
  a.keypoints3d = torch::randn({19, 4});
  a.keypoints3d.select(1, 3).fill_(1);
  a.pose = torch::randn({72}) * 0.3;
  a.betas = torch::randn({10});
  a.has_2d = a.has_3d = a.has_smpl = true;
  return a;
}

// Image with one Gaussian blob (σ = 5 px) centred at (x, y), sub-pixel.
at::Tensor blob_image(int W, int H, double x, double y) {
  at::Tensor xs = torch::arange(W, torch::kDouble).view({1, W}), ys = torch::arange(H, torch::kDouble).view({H, 1});
  at::Tensor g = torch::exp(-((xs - x).pow(2) + (ys - y).pow(2)) / (2 * 25.0)) * 255;
  return g.round().clamp(0, 255).to(torch::kUInt8).unsqueeze(-1).expand({H, W, 3}).contiguous();
}

// Intensity-weighted centroid of channel 0 of a [3,S,S] crop around (u, v).
std::pair<double, double> centroid(const at::Tensor& img, double u, double v, int r) {
  const int S = static_cast<int>(img.size(1));
  double sw = 0, sx = 0, sy = 0;
  auto a = img.accessor<float, 3>();
  for (int i = std::max(0, int(v) - r); i <= std::min(S - 1, int(v) + r); ++i)
    for (int j = std::max(0, int(u) - r); j <= std::min(S - 1, int(u) + r); ++j) {
      double w = a[0][i][j];
      sw += w, sx += w * j, sy += w * i;
    }
  return {sx / sw, sy / sw};
}
}  // namespace

TEST(Preprocess, DrawnKeypointLandsOnItsLabel) {
  const int W = 480, H = 400;
  Annotation ann = random_annotation(W, H, 3);
  SampleOptions opt;
  opt.crop().imagenet_normalize(false);  // the centroid weighs raw intensities
  std::vector<AugmentParams> augs = {{}, {1.2, 0, 0, false}, {0.85, 13, -7, false}, {1, 0, 0, true}, {1.1, -11, 15, true}};
  int checked = 0;
  for (const auto& aug : augs) {
    const auto& perm = body::keypoint_flip_permutation();
    for (int s = 0; s < 19; ++s) {
      if (ann.keypoints2d[s][2].item<float>() == 0) continue;
      at::Tensor img = blob_image(W, H, ann.keypoints2d[s][0].item<double>(), ann.keypoints2d[s][1].item<double>());
      Sample out = preprocess(img, ann, opt, aug);
      // The label for source keypoint s is at index perm[s] once flipped (left ↔ right).
      const int k = aug.flip ? perm[s] : s;
      at::Tensor px = out.transform.normalized_to_crop(out.keypoints2d[k]);
      double u = px[0].item<double>(), v = px[1].item<double>();
      if (u < 10 || v < 10 || u > opt.crop().crop_size() - 11 || v > opt.crop().crop_size() - 11) continue;  // blob clipped
      auto [gx, gy] = centroid(out.image, u, v, 9);
      EXPECT_NEAR(gx, u, 0.35) << "keypoint " << s << " flip " << aug.flip << " scale " << aug.scale;
      EXPECT_NEAR(gy, v, 0.35) << "keypoint " << s << " flip " << aug.flip << " scale " << aug.scale;
      ++checked;
    }
  }
  EXPECT_GT(checked, 60);
}

TEST(Preprocess, BoxDiagonalAndFlipOfLabels) {
  Annotation ann = random_annotation(640, 480, 5);
  SampleOptions opt;
  Sample s = preprocess(torch::zeros({480, 640, 3}, torch::kUInt8), ann, opt);
  at::Tensor px = s.transform.normalized_to_crop(s.keypoints2d);
  at::Tensor vis = s.keypoints2d.select(1, 2) > 0;
  at::Tensor x = px.select(1, 0).masked_select(vis), y = px.select(1, 1).masked_select(vis);
  double diag = std::hypot((x.max() - x.min()).item<double>(), (y.max() - y.min()).item<double>());
  EXPECT_NEAR(diag, 150, 1e-3);
  EXPECT_NEAR(((x.max() + x.min()) / 2).item<double>(), 111.5, 1e-3);
  EXPECT_EQ(s.keypoints2d[12].abs().sum().item<float>(), 0);  // missing stays missing
  Sample f = preprocess(torch::zeros({480, 640, 3}, torch::kUInt8), ann, opt, {1, 0, 0, true});
  EXPECT_TRUE(torch::allclose(f.pose, body::flip_smpl_pose(ann.pose)));
  EXPECT_NEAR(f.keypoints3d[0][0].item<float>(), -ann.keypoints3d[5][0].item<float>(), 1e-6);
  // Normalised x of a flipped sample is the mirror of the unflipped one (with labels swapped).
  at::Tensor mirrored = body::flip_keypoints(s.keypoints2d, 0);
  EXPECT_TRUE(torch::allclose(f.keypoints2d, mirrored, 1e-5, 1e-5));
  // Inverse maps back to the original pixels.
  EXPECT_TRUE(torch::allclose(s.transform.crop_to_image(px).masked_select(vis.unsqueeze(1)),
                              ann.keypoints2d.masked_select(vis.unsqueeze(1)), 1e-3, 1e-3));
}

TEST(Preprocess, AugmentRanges) {
  SampleOptions opt;
  opt.augment(true);
  std::mt19937_64 rng(1);
  int flips = 0;
  for (int i = 0; i < 2000; ++i) {
    auto a = sample_augment(opt, rng);
    EXPECT_GE(a.scale, 0.8);
    EXPECT_LE(a.scale, 1.25);
    EXPECT_LE(std::hypot(a.tx, a.ty), 20 + 1e-9);
    flips += a.flip;
  }
  EXPECT_NEAR(flips, 1000, 120);
}

TEST(Loader, DeterministicForASeedWhateverTheWorkers) {
  std::string dir = smplcap::testing::temp_dir("loader");
  const int N = 6;
  Annotations a = Annotations::zeros(N);
  a.dataset = "toy";
  a.source = dir + "/toy";
  a.image_root = dir;
  for (int i = 0; i < N; ++i) {
    Annotation r = random_annotation(320, 240, 10 + i);
    a.keypoints2d[i].copy_(r.keypoints2d);
    a.pose[i].copy_(r.pose);
    a.has_2d[i] = true;
    a.image_paths[i] = "im" + std::to_string(i) + ".jpg";
    at::Tensor img = (torch::rand({240, 320, 3}) * 255).to(torch::kUInt8);
    cv::Mat m(240, 320, CV_8UC3, img.data_ptr<uint8_t>());
    cv::imwrite(dir + "/" + a.image_paths[i], m);
  }
  MocapSet mocap;
  mocap.pose = torch::randn({50, 72});
  mocap.betas = torch::randn({50, 10});
  LoaderOptions o;
  o.batch_size(8);
  o.seed(42);
  std::vector<std::vector<Batch>> runs;
  for (int workers : {0, 1, 3}) {
    o.num_workers(workers);
    MixedLoader loader({a, a}, {1, 3}, {mocap}, o);
    runs.emplace_back();
    for (int b = 0; b < 4; ++b) runs.back().push_back(loader.next());
  }
  for (size_t r = 1; r < runs.size(); ++r)
    for (int b = 0; b < 4; ++b) {
      EXPECT_EQ(runs[r][b].index, b);
      EXPECT_TRUE(torch::equal(runs[r][b].images, runs[0][b].images));
      EXPECT_TRUE(torch::equal(runs[r][b].keypoints2d, runs[0][b].keypoints2d));
      EXPECT_TRUE(torch::equal(runs[r][b].mocap_pose, runs[0][b].mocap_pose));
      EXPECT_TRUE(torch::equal(runs[r][b].dataset, runs[0][b].dataset));
    }
  EXPECT_EQ(runs[0][0].mocap_pose.size(0), 24);
  EXPECT_EQ(runs[0][0].images.sizes(), (std::vector<int64_t>{8, 3, 224, 224}));
  o.seed(43);
  o.num_workers(2);
  MixedLoader other({a, a}, {1, 3}, {mocap}, o);
  EXPECT_FALSE(torch::equal(other.next().images, runs[0][0].images));
  // A missing image names the file and the sample.
  Annotations bad = a;
  bad.image_paths[0] = "missing.jpg";
  bad = bad.select(torch::tensor({0}, torch::kLong));
  o.num_workers(1);
  MixedLoader broken({bad}, {}, {}, o);
  try {
    broken.next();
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.jpg"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("sample 0"), std::string::npos);
  }
}
