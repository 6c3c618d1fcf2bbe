// SPDX-License-Identifier: BSD-3-Clause
// The Eigen face against the torch API it wraps: the same body, prediction and capture result.
#include "smplcap/eigen/eigen.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <random>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/hmr.h"
#include "test_util.h"

using namespace smplcap;

namespace {
double max_diff(const Eigen::MatrixXd& a, const at::Tensor& t) {
  at::Tensor c = t.to(torch::kDouble).contiguous().reshape({a.rows(), a.cols()});
  double m = 0;
  for (int64_t i = 0; i < a.rows(); ++i)
    for (int64_t j = 0; j < a.cols(); ++j) m = std::max(m, std::abs(a(i, j) - c[i][j].item<double>()));
  return m;
}
}  // namespace

TEST(Eigen, BodyForwardIsTheTorchForward) {
  eigen::BodyModel body("synthetic");
  body::SMPL ref(body::make_synthetic_model(), 10, torch::kDouble);
  EXPECT_EQ(body.num_vertices(), ref.num_vertices());
  EXPECT_EQ(body.num_betas(), 10);
  torch::manual_seed(3);
  at::Tensor pose = 0.4 * torch::randn({1, 72}, torch::kDouble), betas = torch::randn({1, 10}, torch::kDouble);
  at::Tensor transl = torch::tensor({{0.1, -0.2, 2.5}}, torch::kDouble);
  Eigen::VectorXd p(72), b(10);
  for (int i = 0; i < 72; ++i) p[i] = pose[0][i].item<double>();
  for (int i = 0; i < 10; ++i) b[i] = betas[0][i].item<double>();
  const auto out = body.forward(p, b, Eigen::Vector3d(0.1, -0.2, 2.5));
  const auto want = ref.forward({.betas = betas, .transl = transl, .pose = pose});
  ASSERT_EQ(out.vertices.rows(), ref.num_vertices());
  EXPECT_LT(max_diff(out.vertices, want.vertices[0]), 1e-12);
  EXPECT_LT(max_diff(out.joints, want.joints[0]), 1e-12);
  EXPECT_LT(max_diff(out.keypoints, want.keypoints[0]), 1e-12);
  EXPECT_EQ(body.forward(p, b, Eigen::Vector3d::Zero(), false).vertices.rows(), 0);
  // Fewer betas are zero-padded; the height is the model's.
  EXPECT_NEAR(body.height(b.head(3)), ref.height(torch::cat({betas.narrow(1, 0, 3), torch::zeros({1, 7}, torch::kDouble)}, 1)).item<double>(), 1e-12);
  const auto faces = body.faces();
  at::Tensor f = ref.faces().to(torch::kLong);
  ASSERT_EQ(faces.rows(), f.size(0));
  EXPECT_EQ(faces(7, 2), f[7][2].item<int64_t>());
  EXPECT_LT(max_diff(body.template_vertices(), ref.v_template()), 1e-15);
  // Bad input: the error names what was expected.
  try {
    body.forward(Eigen::VectorXd::Zero(71), b);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("72"), std::string::npos) << e.what();
  }
  Eigen::VectorXd nan_pose = p;
  nan_pose[4] = std::nan("");
  EXPECT_THROW(body.forward(nan_pose, b), ConfigError);
  EXPECT_THROW(body.forward(p, Eigen::VectorXd::Zero(11)), ConfigError);
  EXPECT_THROW(eigen::BodyModel("/no/such/model.pkl"), Error);
}

TEST(Eigen, PredictTakesRgbAsThePixelsSay) {
  // A fresh generator; its prediction on interleaved RGB bytes must equal predict() on the same
  // picture as a uint8 [H, W, 3] RGB tensor (the torch API's other input form).
  const auto dir = smplcap::testing::temp_dir("eigen_predict");
  torch::manual_seed(5);
  nets::Hmr hmr(nets::HmrOptions().depth(18).input_size(64));
  const std::string ck = dir + "/ckpt.pt";
  nets::save_checkpoint(ck, *hmr);
  eigen::Generator gen(ck);
  EXPECT_EQ(gen.input_size(), 64);
  eigen::BodyModel body("synthetic");
  const int W = 96, H = 80;
  std::vector<std::uint8_t> rgb(size_t(W * H * 3));
  std::mt19937 rng(1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {  // a left-to-right red ramp, a top-to-bottom blue one, green noise
      auto* px = &rgb[size_t((y * W + x) * 3)];
      px[0] = std::uint8_t(255 * x / (W - 1));
      px[1] = std::uint8_t(rng() % 256);
      px[2] = std::uint8_t(255 * y / (H - 1));
    }
  const Eigen::Vector4d box(20, 10, 70, 75);
  const auto p = gen.predict(rgb.data(), W, H, box, body);
  const at::Tensor rgb_t = torch::from_blob(rgb.data(), {H, W, 3}, torch::kUInt8).clone();
  const at::Tensor bgr = rgb_t.flip({2}).contiguous();
  auto loaded = nets::HmrImpl::load(ck);
  loaded->eval();
  const body::SMPL& native = body.native();
  const auto want = loaded->predict({rgb_t}, {nets::PersonHint::from_box(20, 10, 70, 75)}, nets::PredictOptions().smpl(&native));
  EXPECT_LT(max_diff(p.pose.transpose(), want.pose[0].unsqueeze(0)), 1e-5);
  EXPECT_LT(max_diff(p.betas.transpose(), want.betas[0].unsqueeze(0)), 1e-5);
  EXPECT_LT(max_diff(p.camera.transpose(), want.cam[0].unsqueeze(0)), 1e-5);
  EXPECT_LT(max_diff(p.keypoints_2d, want.keypoints2d[0]), 1e-3);
  EXPECT_LT(max_diff(p.joints, want.joints[0]), 1e-5);
  // Swapping red and blue changes the prediction (the channels are not read as BGR).
  const auto swapped = gen.predict(bgr.data_ptr<std::uint8_t>(), W, H, box, body);
  EXPECT_GT((swapped.pose - p.pose).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_THROW(gen.predict(rgb.data(), W, H, Eigen::Vector4d(50, 10, 20, 75), body), ConfigError);
}

TEST(Eigen, MotionIsTheCaptureResult) {
  const auto dir = smplcap::testing::temp_dir("eigen_motion");
  body::SMPL model(body::make_synthetic_model(), 10, torch::kDouble);
  const int64_t T = 12;
  at::Tensor poses = 0.2 * torch::randn({T, 72}, torch::kDouble);
  at::Tensor transl = torch::zeros({T, 3}, torch::kDouble);
  transl.select(1, 1).fill_(0.9);
  io::CaptureResult r = mocap::synthetic_capture_result(model, poses, torch::zeros({1, 10}, torch::kDouble), transl,
                                                         mocap::SyntheticCameraOptions().fps(25));
  r.frame_index = torch::arange(T, torch::kLong) * 2 + 7;
  const std::string path = dir + "/result.h5";
  io::write_capture_result(path, r);
  const auto m = eigen::read_capture_result(path);
  const auto back = io::read_capture_result(path);
  ASSERT_EQ(m.poses.rows(), T);
  EXPECT_LT(max_diff(m.poses, back.poses), 1e-12);
  EXPECT_LT(max_diff(m.cameras, back.cameras), 1e-12);
  EXPECT_LT(max_diff(m.betas, back.betas.expand({T, 10})), 1e-12);
  EXPECT_LT(max_diff(m.joints, back.joints.reshape({T, -1})), 1e-12);
  EXPECT_LT(max_diff(m.keypoints_2d, back.keypoints_2d.reshape({T, -1})), 1e-12);
  EXPECT_EQ(m.frame_index.front(), 7);
  EXPECT_EQ(m.frame_index.back(), 7 + 2 * (T - 1));
  EXPECT_DOUBLE_EQ(m.fps, 25);
  EXPECT_EQ(m.image_width, 640);
  EXPECT_THROW(eigen::read_capture_result(dir + "/missing.h5"), IoError);
}
