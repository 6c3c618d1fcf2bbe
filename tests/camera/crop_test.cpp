// SPDX-License-Identifier: BSD-3-Clause
// The one crop (camera/crop.h): its pixel convention against closed forms, and the training path
// (data::preprocess) and inference (nets::HmrImpl::predict) seeing the same pixels.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "smplcap/body/synthetic.h"
#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/data/preprocess.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/npy.h"
#include "smplcap/nets/hmr.h"
#include "test_util.h"

using namespace smplcap;

namespace {
// A plane image I_c(x, y) = 0.5·x + 0.25·y + 20·c (pixel centres at integers), stored as float in
// [0, 1] after / 255: bilinear interpolation reproduces a plane exactly inside the image.
at::Tensor plane_image(int64_t H, int64_t W) {
  auto x = torch::arange(W, torch::kDouble).view({1, 1, W});
  auto y = torch::arange(H, torch::kDouble).view({1, H, 1});
  auto c = torch::arange(3, torch::kDouble).view({3, 1, 1});
  return ((0.5 * x + 0.25 * y + 20 * c) / 255.0).to(torch::kFloat);
}
}  // namespace

TEST(Crop, PixelConventionClosedForm) {
  camera::CropOptions opt;
  opt.crop_size(64).box_diagonal(50).imagenet_normalize(false);
  // Box (100, 80)–(130, 120): centre (115, 100), diagonal 50 → f = 1.
  camera::Box box{100, 80, 130, 120};
  auto t = camera::crop_transform_for_box(box, opt);
  EXPECT_DOUBLE_EQ(t.A[0], 1.0);
  // Box centre → crop centre (S − 1)/2 = 31.5; normalised 0.
  auto c = t.image_to_crop(torch::tensor({{115.0, 100.0}}, torch::kDouble));
  EXPECT_NEAR(c[0][0].item<double>(), 31.5, 1e-12);
  EXPECT_NEAR(t.image_to_normalized(torch::tensor({{115.0, 100.0}}, torch::kDouble)).abs().max().item<double>(), 0,
              1e-12);
  // The crop's outer edges −½ and S − ½ are ±1.
  auto e = t.crop_to_normalized(torch::tensor({{-0.5, 63.5}}, torch::kDouble));
  EXPECT_NEAR(e[0][0].item<double>(), -1, 1e-12);
  EXPECT_NEAR(e[0][1].item<double>(), 1, 1e-12);
  // normalized_to_image and its matrix agree, and invert image_to_normalized.
  auto pts = torch::tensor({{101.25, 83.5}, {129.0, 117.75}, {0.0, 0.0}}, torch::kDouble);
  auto n = t.image_to_normalized(pts);
  EXPECT_TRUE(torch::allclose(t.normalized_to_image(n), pts, 0, 1e-9));
  const auto M = t.normalized_to_image_matrix();
  auto x = n.select(1, 0) * M[0] + n.select(1, 1) * M[1] + M[2];
  EXPECT_TRUE(torch::allclose(x, pts.select(1, 0), 0, 1e-9));
  // Crop pixel (i, j) samples image (x, y) = (j − 31.5)/f + 115, (i − 31.5)/f + 100: on a plane
  // image the crop equals the plane at those points.
  auto img = plane_image(200, 240);
  auto out = camera::crop_image(img, t, opt);
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{3, 64, 64}));
  for (int64_t i : {0, 7, 40, 63})
    for (int64_t j : {0, 13, 31, 63})
      for (int64_t ch = 0; ch < 3; ++ch) {
        const double xi = j - 31.5 + 115, yi = i - 31.5 + 100;
        EXPECT_NEAR(out[ch][i][j].item<float>(), (0.5 * xi + 0.25 * yi + 20 * ch) / 255.0, 1e-5);
      }
  // Flipped: crop column j shows what column S − 1 − j showed.
  camera::CropJitter flip;
  flip.flip = true;
  auto f = camera::crop_image(img, camera::crop_transform_for_box(box, opt, flip), opt);
  EXPECT_TRUE(torch::allclose(f, out.flip({2}), 0, 1e-6));
  // Outside the image: zeros (before normalisation).
  auto far = camera::crop_transform(-500, -500, 50, opt);
  EXPECT_EQ(camera::crop_image(img, far, opt).abs().max().item<float>(), 0);
  // ImageNet normalisation: (v − mean)/std per channel.
  auto norm = camera::crop_image(img, t, camera::CropOptions(opt).imagenet_normalize(true));
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_TRUE(torch::allclose(norm[ch], (out[ch] - camera::kImagenetMean[ch]) / camera::kImagenetStd[ch], 1e-5,
                                1e-5));
  // uint8 HWC RGB and float CHW give the same crop for the same pixels.
  auto u8 = (torch::rand({50, 60, 3}) * 255).round().to(torch::kUInt8);
  auto asf = u8.permute({2, 0, 1}).to(torch::kFloat) / 255;
  auto t2 = camera::crop_transform(30, 25, 40, opt);
  EXPECT_TRUE(torch::allclose(camera::crop_image(u8, t2, opt), camera::crop_image(asf, t2, opt), 1e-6, 1e-6));
}

TEST(Crop, KeypointBoxIgnoresMissingPoints) {
  auto kp = torch::tensor({{10.0, 20.0, 1.0}, {0.0, 0.0, 1.0}, {50.0, 5.0, 0.9}, {400.0, 400.0, 0.0}});
  auto b = camera::keypoint_box(kp);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->x0, 10);
  EXPECT_EQ(b->y0, 5);
  EXPECT_EQ(b->x1, 50);
  EXPECT_EQ(b->y1, 20);
  EXPECT_FALSE(camera::keypoint_box(kp.narrow(0, 0, 2)).has_value());
  EXPECT_THROW(camera::crop_transform(0, 0, 0, camera::CropOptions()), ConfigError);
}

TEST(Crop, TrainingAndPredictSeeTheSamePixels) {
  torch::manual_seed(7);
  const int64_t H = 240, W = 320;
  auto rgb = (torch::rand({H, W, 3}) * 255).round().to(torch::kUInt8);
  data::Annotation ann;
  ann.keypoints2d = torch::zeros({19, 3});
  ann.keypoints2d.select(1, 0).copy_(torch::rand({19}) * 180 + 60);
  ann.keypoints2d.select(1, 1).copy_(torch::rand({19}) * 140 + 40);
  ann.keypoints2d.select(1, 2).fill_(1);
  ann.keypoints2d[4].zero_();  // a missing keypoint
  ann.keypoints3d = torch::zeros({19, 4});
  ann.pose = torch::zeros({72});
  ann.betas = torch::zeros({10});
  ann.has_2d = true;
  // Training path, no augmentation, default options (224 px, ImageNet-normalised).
  data::Sample s = data::preprocess(rgb, ann, data::SampleOptions());
  // Inference: predict takes the same uint8 RGB picture (as io::read_image gives it) and keypoints.
  nets::Hmr hmr(nets::HmrOptions().depth(18));
  auto p = hmr->predict({rgb}, {nets::PersonHint::from_keypoints(ann.keypoints2d)});
  ASSERT_EQ(p.crops.sizes(), (std::vector<int64_t>{1, 3, 224, 224}));
  EXPECT_TRUE(torch::equal(p.crops[0], s.image));
  EXPECT_GT(s.image.abs().sum().item<double>(), 0);
  // The same map: the training labels (normalised) go back to the annotated pixels through
  // predict's crop_to_image.
  auto M = p.crop_to_image[0];
  auto n = s.keypoints2d.narrow(1, 0, 2).to(torch::kDouble);
  auto back = torch::matmul(n, M.narrow(1, 0, 2).t()) + M.select(1, 2);
  auto vis = ann.keypoints2d.select(1, 2) > 0;
  EXPECT_TRUE(torch::allclose(back.index({vis}), ann.keypoints2d.narrow(1, 0, 2).to(torch::kDouble).index({vis}),
                              0, 1e-3));
  // And through the deprecated data alias of the transform.
  EXPECT_TRUE(torch::allclose(s.transform.normalized_to_image(n).index({vis}), back.index({vis}), 0, 1e-9));
}

TEST(Crop, WholeImageFallbackIsTheCentredSquareCrop) {
  // The fallback of results without a crop: a square of side max(W, H) about ((W − 1)/2, (H − 1)/2),
  // the same map as crop_transform about that centre with the scale that gives that side.
  for (auto [W, H] : {std::pair<int64_t, int64_t>{640, 480}, {480, 640}, {101, 101}}) {
    const at::Tensor M = camera::whole_image_crop_to_image(W, H);
    const double L = static_cast<double>(std::max(W, H));
    camera::CropOptions opt;
    // f = S/L = box_diagonal / diagonal.
    const double diagonal = camera::box_diagonal_px(opt) * L / static_cast<double>(opt.crop_size());
    const auto c = camera::image_centre(W, H);
    EXPECT_DOUBLE_EQ(c[0], 0.5 * static_cast<double>(W - 1));
    const auto want = camera::crop_transform(c[0], c[1], diagonal, opt).normalized_to_image_matrix();
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(M.view({6})[i].item<double>(), want[static_cast<size_t>(i)], 1e-9) << W << "x" << H;
    // The longer side's outer pixel edges are x_n = ±1: −½ and L − ½.
    const at::Tensor edges = camera::crop_to_image_points(torch::tensor({{{-1.0, -1.0}, {1.0, 1.0}}}, torch::kDouble), M.unsqueeze(0));
    const int64_t longer = W >= H ? 0 : 1;
    EXPECT_NEAR(edges[0][0][longer].item<double>(), -0.5, 1e-12);
    EXPECT_NEAR(edges[0][1][longer].item<double>(), L - 0.5, 1e-12);
  }
  EXPECT_THROW(camera::whole_image_crop_to_image(0, 480), ConfigError);
}

TEST(Crop, FramingIsTheSameFractionOfTheCropAtEverySize) {
  // SPEC.md §5 at 224 px: a 150 px diagonal. By default the same fraction at any size.
  EXPECT_DOUBLE_EQ(camera::box_diagonal_px(camera::CropOptions()), 150.0);
  EXPECT_DOUBLE_EQ(camera::box_diagonal_px(camera::CropOptions().crop_size(128)), 150.0 * 128 / 224);
  EXPECT_DOUBLE_EQ(camera::box_diagonal_px(camera::CropOptions().crop_size(128).box_diagonal(90)), 90.0);
  EXPECT_THROW(camera::box_diagonal_px(camera::CropOptions().box_diagonal(-1)), ConfigError);
  EXPECT_THROW(camera::box_diagonal_px(camera::CropOptions().crop_size(0)), ConfigError);
  // Normalised crop coordinates n = 2f(x − c)/S with f = (150/224)·S/d: the same at every S, so a
  // network at 128 px sees the body as HMR's does at 224.
  const camera::Box box{100, 40, 180, 300};
  const auto pts = torch::tensor({{100.0, 40.0}, {180.0, 300.0}, {150.0, 120.0}}, torch::kDouble);
  const auto n224 = camera::crop_transform_for_box(box, camera::CropOptions()).image_to_normalized(pts);
  for (int64_t S : {64, 128, 256}) {
    const auto nS = camera::crop_transform_for_box(box, camera::CropOptions().crop_size(S)).image_to_normalized(pts);
    EXPECT_TRUE(torch::allclose(nS, n224, 0, 1e-12)) << S;
    // crop_transforms (the video path) frames alike.
    const auto A = camera::crop_transforms(torch::tensor({{100.0, 40.0, 180.0, 300.0}}, torch::kDouble), 0.0, S);
    EXPECT_TRUE(torch::allclose(camera::image_to_crop_points(pts.unsqueeze(0), A)[0], n224, 0, 1e-12)) << S;
  }
  // The augmentation's translation (20 px at 224) keeps its fraction too: same draws, scaled by S/224.
  data::SampleOptions a224, a128;
  a224.augment(true);
  a128.augment(true).crop().crop_size(128);
  std::mt19937_64 r1(5), r2(5);
  for (int i = 0; i < 5; ++i) {
    const auto p = data::sample_augment(a224, r1), q = data::sample_augment(a128, r2);
    EXPECT_NEAR(q.tx, p.tx * 128 / 224, 1e-12);
    EXPECT_NEAR(q.ty, p.ty * 128 / 224, 1e-12);
    EXPECT_DOUBLE_EQ(q.scale, p.scale);
  }
}

TEST(Crop, RenderedStandingSubjectWithArmsDownKeepsBothAnklesInside) {
  // The demo's clip (640×480, focal 650, 3.6 m, the arm-raise script; here at a quarter of the size, the
  // same view), whose last frames stand at rest with the arms down: the keypoint box is then about
  // the body's height, and a 150 px diagonal in a 128 px crop put the ankles outside it (issue 27:
  // 42 % of the slow task's camera-0 frames).
  const std::string dir = smplcap::testing::temp_dir("crop_framing");
  data::SyntheticDataOptions o;
  o.format("ipi").count(60).sequences(1).seed(7).width(160).height(120).focal(162.5);
  o.distance_min(3.6).distance_max(3.6).motion("arm_raise");
  static const body::SMPL model(body::make_synthetic_model());
  data::make_synthetic_data(model, dir, o);
  const auto kp = io::read_npz(dir + "/ground_truth.npz").at("keypoints2d").tensor.to(torch::kFloat);  // [2·60, 19, 3]
  const at::Tensor last = kp[59];  // camera 0, the last frame
  for (int j : {0, 5, 6, 8, 9, 11}) ASSERT_GT(last[j][2].item<float>(), 0) << "keypoint " << j << " not visible";
  // Standing, arms down: both wrists below the shoulders (image y grows down) and the ankles lowest.
  EXPECT_GT(last[6][1].item<float>(), last[8][1].item<float>());   // right wrist below right shoulder
  EXPECT_GT(last[11][1].item<float>(), last[9][1].item<float>());  // left wrist below left shoulder
  EXPECT_GE(std::max(last[0][1].item<float>(), last[5][1].item<float>()), last.select(1, 1).max().item<float>() - 1e-3);
  auto ankles_inside = [&](const camera::CropTransform& t, double margin) {
    const auto n = t.image_to_normalized(last.index({torch::tensor({0, 5})}).narrow(1, 0, 2).to(torch::kDouble));
    return n.abs().max().item<double>() < 1.0 - margin;
  };
  const auto box = camera::keypoint_box(last);
  ASSERT_TRUE(box.has_value());
  // Inference: the crop a 128 px network makes (predict, video capture) ...
  nets::Hmr hmr(nets::HmrOptions().depth(18).input_size(128));
  const auto infer = camera::crop_transform_for_box(*box, hmr->crop_options());
  EXPECT_EQ(infer.crop_size, 128);
  EXPECT_TRUE(ankles_inside(infer, 0.2));
  // ... and the one its training samples get.
  data::Annotation ann;
  ann.keypoints2d = last.clone();
  data::SampleOptions so;
  so.crop().crop_size(128);
  const auto train = data::crop_transform(ann, so.crop(), {});
  EXPECT_TRUE(torch::allclose(torch::tensor(std::vector<double>(train.A.begin(), train.A.end())),
                              torch::tensor(std::vector<double>(infer.A.begin(), infer.A.end())), 0, 1e-9));
  // With the largest training augmentation (scale 1.25, a 20/224 shift down) they stay inside.
  camera::CropJitter worst;
  worst.scale = so.scale_max();
  worst.ty = so.translate_max() * 128 / 224;
  EXPECT_TRUE(ankles_inside(camera::crop_transform_for_box(*box, so.crop(), worst), 0.0));
  // The old framing, 150 px kept at 128, loses them: the test can fail.
  EXPECT_FALSE(ankles_inside(camera::crop_transform_for_box(*box, hmr->crop_options(camera::CropOptions().box_diagonal(150))), 0.0));
}
