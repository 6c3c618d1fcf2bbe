// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>

#include "smplcap/camera/theta.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/io/npy.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/nets/regressor.h"
#include "smplcap/nets/resnet.h"
#include "smplcap/nets/theta.h"
#include "smplcap/nets/weights.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::nets;
using namespace smplcap::camera;  // the 85-parameter theta layout

namespace {
int64_t count_params(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}
double rel_err(const at::Tensor& a, const at::Tensor& b) {
  return ((a - b).norm() / b.norm().clamp_min(1e-12)).item<double>();
}
}  // namespace

TEST(ResNet, TorchvisionNamesAndCounts) {
  ResNet net(ResNetOptions().depth(50));
  auto sd = module_state_dict(*net);
  for (const char* k : {"conv1.weight", "bn1.running_mean", "layer1.0.conv2.weight", "layer1.0.downsample.0.weight",
                        "layer1.0.downsample.1.running_var", "layer4.2.bn3.bias", "layer3.5.conv3.weight",
                        "bn1.num_batches_tracked"})
    EXPECT_TRUE(sd.count(k)) << k;
  // torchvision resnet50 has 25,557,032 parameters, of which fc holds 2,049,000.
  EXPECT_EQ(count_params(*net), 25557032 - 2049000);
  EXPECT_EQ(net->feature_dim(), 2048);
  // 4.1 G multiply-accumulates = 8.2 GFLOP (the "4.1 GFLOPs" usually quoted counts MACs).
  EXPECT_NEAR(net->flops_per_image() / 2e9, 4.1, 0.1);
  ResNet r18(ResNetOptions().depth(18));
  EXPECT_EQ(count_params(*r18), 11689512 - 513000);
  EXPECT_THROW(ResNet(ResNetOptions().depth(20)), ConfigError);
}

TEST(ResNet, FusedMatchesEval) {
  torch::manual_seed(1);
  for (int depth : {18, 50}) {
    ResNet net(ResNetOptions().depth(depth).input_size(64));
    {  // non-trivial statistics
      torch::NoGradGuard g;
      for (auto& b : net->named_buffers())
        if (b.key().find("running_mean") != std::string::npos) b.value().uniform_(-0.1, 0.1);
        else if (b.key().find("running_var") != std::string::npos) b.value().uniform_(0.5, 1.5);
    }
    net->eval();
    auto x = torch::randn({2, 3, 64, 64});
    at::Tensor ref;
    {
      torch::NoGradGuard g;
      ref = net->forward(x);
    }
    for (bool cl : {false, true}) {
      auto fused = net->fuse(cl);
      auto y = fused.forward(x);
      EXPECT_EQ(y.sizes(), ref.sizes());
      EXPECT_LT(rel_err(y, ref), 1e-4) << "depth " << depth << " channels_last " << cl;
    }
  }
}

TEST(ResNet, MatchesTorchvision) {
  if (std::system("/usr/bin/python3 -c 'import torchvision' >/dev/null 2>&1") != 0)
    SMPLCAP_SKIP("no python3-torchvision");
  const auto dir = smplcap::testing::temp_dir("torchvision");
  // __FILE__ may be relative to the folder the test was compiled in (the parent of SMPLCAP_TEST_TMP).
  std::filesystem::path src(__FILE__);
  if (src.is_relative()) src = std::filesystem::path(SMPLCAP_TEST_TMP).parent_path() / src;
  const std::string script = (src.parent_path() / "torchvision_fixture.py").string();
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script + " " + dir + " 50").c_str()), 0);
  auto images = io::read_npy(dir + "/images.npy").tensor;
  auto expected = io::read_npy(dir + "/features.npy").tensor;

  Hmr hmr(HmrOptions().encoder_weights(dir + "/resnet50.npz"));
  hmr->eval();
  at::Tensor slow, fast;
  {
    torch::NoGradGuard g;
    slow = hmr->encoder->forward(images);
    fast = hmr->encode(images);  // fused path
  }
  EXPECT_LT(rel_err(slow, expected), 1e-4);
  EXPECT_LT(rel_err(fast, expected), 1e-4);

  // The same weights straight from torch.save's .pth (an OrderedDict), by the restricted unpickler.
  auto sd = read_state_dict(dir + "/resnet50.pth");
  EXPECT_EQ(sd.count("fc.weight"), 1u);
  ResNet net;
  load_state_dict(*net, sd, true, {"fc."}, "resnet50.pth");
  net->eval();
  torch::NoGradGuard g;
  EXPECT_LT(rel_err(net->forward(images), expected), 1e-4);
  // Wrong shapes are a clear error naming the key.
  ResNet r18(ResNetOptions().depth(18));
  try {
    load_state_dict(*r18, sd, false, {"fc."}, "resnet50.pth");
    ADD_FAILURE() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("has shape"), std::string::npos) << e.what();
  }
}

TEST(Regressor, ShapesCountsIterations) {
  Regressor reg;
  EXPECT_EQ(reg->fc1->weight.sizes(), (std::vector<int64_t>{1024, 2048 + 85}));
  EXPECT_EQ(reg->fc3->weight.sizes(), (std::vector<int64_t>{85, 1024}));
  EXPECT_EQ(count_params(*reg), 2185216 + 1049600 + 87125);
  auto mean = reg->mean_theta;
  EXPECT_FLOAT_EQ(mean[0].item<float>(), 0.9f);
  EXPECT_NEAR(mean[3].item<float>(), M_PI, 1e-6);
  EXPECT_EQ(mean.narrow(0, 4, 81).abs().sum().item<float>(), 0.f);
  reg->eval();
  auto z = torch::randn({4, 2048});
  auto out = reg->forward(z);
  ASSERT_EQ(out.thetas.size(), 3u);
  EXPECT_EQ(out.theta.sizes(), (std::vector<int64_t>{4, 85}));
  EXPECT_TRUE(out.theta.equal(out.thetas.back()));
  // Small initial weights: Θ starts near the mean.
  EXPECT_LT((out.theta - mean).abs().max().item<float>(), 0.5f);
  // Error feedback: each iteration adds fc3(...) to the previous Θ.
  auto t1 = reg->forward(z, out.thetas[0]).thetas[0];
  EXPECT_TRUE(torch::allclose(t1, out.thetas[1], 1e-5, 1e-6));
  EXPECT_THROW(reg->forward(torch::randn({4, 100})), ConfigError);
}

TEST(Regressor, ThetaViews) {
  auto t = torch::arange(85, torch::kFloat).unsqueeze(0).repeat({2, 1});
  EXPECT_EQ(theta_cam(t)[0][2].item<float>(), 2.f);
  EXPECT_EQ(theta_global_orient(t)[0][0].item<float>(), 3.f);
  EXPECT_EQ(theta_body_pose(t)[0][0].item<float>(), 6.f);
  EXPECT_EQ(theta_pose(t).size(1), 72);
  EXPECT_EQ(theta_betas(t)[1][9].item<float>(), 84.f);
  EXPECT_TRUE(make_theta(theta_cam(t), theta_pose(t), theta_betas(t)).equal(t));
}

TEST(Regressor, SpinMeanParams) {
  SMPLCAP_REQUIRE_SAMPLE("smpl_mean/smpl_mean_params.npz");
  const auto path = smplcap::testing::shared_data("smpl_mean/smpl_mean_params.npz");
  auto theta = load_mean_theta(path);
  auto arrays = io::read_npz(path);
  EXPECT_EQ(theta.numel(), 85);
  EXPECT_TRUE(torch::allclose(theta.narrow(0, 75, 10), arrays["shape"].tensor.to(torch::kFloat).reshape({10})));
  EXPECT_TRUE(torch::allclose(theta.narrow(0, 0, 3), arrays["cam"].tensor.to(torch::kFloat).reshape({3})));
  // The 6D rotations round-trip through axis-angle.
  auto R6 = geometry::rot6d_to_rotmat(arrays["pose"].tensor.to(torch::kFloat).view({24, 6}));
  auto R = geometry::batch_rodrigues(theta.narrow(0, 3, 72).view({24, 3}));
  EXPECT_LT((R - R6).abs().max().item<float>(), 1e-4);
}

TEST(Discriminator, LayoutCountsAndRange) {
  Discriminator d;
  EXPECT_EQ(d->joint_fc1->weight.sizes(), (std::vector<int64_t>{32, 9}));
  EXPECT_EQ(d->joint_fc2->weight.sizes(), (std::vector<int64_t>{32, 32}));
  EXPECT_EQ(d->joint_heads->weight.sizes(), (std::vector<int64_t>{23, 32}));
  EXPECT_EQ(d->pose_fc1->weight.sizes(), (std::vector<int64_t>{1024, 736}));
  EXPECT_EQ(d->pose_fc2->weight.sizes(), (std::vector<int64_t>{1024, 1024}));
  EXPECT_EQ(d->pose_out->weight.sizes(), (std::vector<int64_t>{1, 1024}));
  EXPECT_EQ(d->shape_fc1->weight.sizes(), (std::vector<int64_t>{10, 10}));
  EXPECT_EQ(d->shape_fc2->weight.sizes(), (std::vector<int64_t>{5, 10}));
  EXPECT_EQ(d->shape_out->weight.sizes(), (std::vector<int64_t>{1, 5}));
  EXPECT_EQ(count_params(*d), 2135 + 1805313 + 171);
  EXPECT_EQ(d->num_outputs(), 25);
  auto theta = torch::randn({5, 85});
  auto s = d->forward_theta(theta);
  EXPECT_EQ(s.sizes(), (std::vector<int64_t>{5, 25}));
  EXPECT_GE(s.min().item<float>(), 0.f);
  EXPECT_LE(s.max().item<float>(), 1.f);
  // Axis-angle and rotation-matrix inputs agree.
  auto R = geometry::batch_rodrigues(theta_body_pose(theta).reshape({5, 23, 3}));
  EXPECT_TRUE(torch::allclose(d->forward(R, theta_betas(theta)), s, 1e-5, 1e-6));
  // Per-joint heads see only their joint: changing joint 4 changes output 4 and the all-joints head only.
  auto R2 = R.clone();
  R2.select(1, 4).copy_(torch::eye(3));
  auto s2 = d->forward(R2, theta_betas(theta));
  auto changed = ((s2 - s).abs() > 1e-7).any(0);
  for (int i = 0; i < 25; ++i) EXPECT_EQ(changed[i].item<bool>(), i == 4 || i == 23) << i;
  Discriminator lin(DiscriminatorOptions().sigmoid(false));
  EXPECT_EQ(lin->forward_theta(theta).sizes(), (std::vector<int64_t>{5, 25}));
}

TEST(Gradients, FlowToEveryParameter) {
  torch::manual_seed(0);
  Hmr hmr(HmrOptions().depth(18).input_size(64));
  Discriminator d;
  hmr->train();
  auto theta = hmr->forward(torch::randn({2, 3, 64, 64}));
  auto loss = theta.pow(2).sum() + d->forward_theta(theta).sum();
  loss.backward();
  for (const auto& p : hmr->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
  }
  for (const auto& p : d->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
  }
}

TEST(Hmr, EncodeDecodeSplit) {
  torch::manual_seed(0);
  Hmr hmr(HmrOptions().depth(18).input_size(64));
  hmr->eval();
  auto x = torch::randn({3, 3, 64, 64});
  torch::NoGradGuard g;
  auto z = hmr->encode(x);
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{3, 512}));
  auto out = hmr->decode(z);
  EXPECT_EQ(out.thetas.size(), 3u);
  EXPECT_TRUE(torch::allclose(hmr->forward(x), out.theta, 1e-5, 1e-5));
  // The fused cache follows weight updates.
  hmr->encoder->layer4->ptr(1)->named_parameters()["conv2.weight"].mul_(2.0);
  auto z2 = hmr->encode(x);
  auto ref = hmr->encoder->forward(x);
  EXPECT_LT(rel_err(z2, ref), 1e-4);
  EXPECT_GT(rel_err(z2, z), 1e-3);
}

TEST(Hmr, PredictCropsAndMapsBack) {
  torch::manual_seed(0);
  Hmr hmr(HmrOptions().depth(18));
  auto image = torch::randint(0, 255, {300, 400, 3}, torch::kUInt8);
  auto kps = torch::tensor({{100.0, 50.0, 1.0}, {200.0, 250.0, 1.0}, {0.0, 0.0, 0.0}});
  auto hint = PersonHint::from_keypoints(kps);
  auto crop = hmr->crop_image(image, hint);
  EXPECT_EQ(crop.image.sizes(), (std::vector<int64_t>{3, 224, 224}));
  EXPECT_NEAR(crop.scale, 150.0 / std::hypot(100.0, 200.0), 1e-9);
  EXPECT_NEAR(crop.center[0].item<double>(), 150.0, 1e-9);
  EXPECT_NEAR(crop.center[1].item<double>(), 150.0, 1e-9);
  // The box centre is the crop's centre, (S − 1)/2 in crop pixels (camera/crop.h).
  auto c = crop.transform.image_to_crop(torch::tensor({{150.0, 150.0}}, torch::kDouble));
  EXPECT_NEAR(c[0][0].item<double>(), 111.5, 1e-9);
  EXPECT_NEAR(c[0][1].item<double>(), 111.5, 1e-9);
  auto p = hmr->predict({image}, {PersonHint::from_box(100, 50, 200, 250)});
  EXPECT_EQ(p.theta.sizes(), (std::vector<int64_t>{1, 85}));
  EXPECT_EQ(p.betas.sizes(), (std::vector<int64_t>{1, 10}));
  EXPECT_TRUE(hmr->is_training());  // state restored
  EXPECT_THROW(hmr->predict({image}, {}), ConfigError);
}
