// SPDX-License-Identifier: BSD-3-Clause
// Independent checks of the pieces the trainer trusts:
// each compares against a hand computation, a closed form or a symmetry, never against the
// module's own output.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "smplcap/body/smpl.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/loader.h"
#include "smplcap/data/readers.h"
#include "smplcap/losses/losses.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/nets/theta.h"
#include "test_util.h"
#include "train/train_fixture.h"

using namespace smplcap;

TEST(Foundations, ReprojectionLossMatchesHandComputation) {
  body::SMPL smpl(body::make_synthetic_model());
  // Θ with zero pose and shape: the body is the rest template, so the 19 keypoints are the
  // keypoint regressor applied to v_template (no skinning involved).
  auto theta = torch::zeros({2, camera::kThetaDim});
  theta[0][0] = 0.8, theta[0][1] = 0.1, theta[0][2] = -0.05;
  theta[1][0] = 1.2, theta[1][1] = -0.2, theta[1][2] = 0.3;
  const auto X = torch::matmul(smpl.keypoint_regressor().to(torch::kDouble), smpl.v_template().to(torch::kDouble));
  torch::manual_seed(3);
  auto gt = torch::rand({2, 19, 2}, torch::kDouble) * 2 - 1;
  auto vis = (torch::rand({2, 19}) > 0.4).to(torch::kDouble);
  vis[1].zero_();  // sample 1 has no visible keypoint: it must not count
  vis[0][0] = 1;
  double expected = 0;
  {
    auto g = gt.accessor<double, 3>();
    auto v = vis.accessor<double, 2>();
    auto x = X.accessor<double, 2>();
    const double s = 0.8, tx = 0.1, ty = -0.05;  // Eq. (3): x̂ = s·Π(X) + t
    for (int i = 0; i < 19; ++i)
      expected += v[0][i] * (std::abs(s * x[i][0] + tx - g[0][i][0]) + std::abs(s * x[i][1] + ty - g[0][i][1]));
  }
  losses::LossTargets t;
  t.keypoints2d = torch::cat({gt, vis.unsqueeze(-1)}, -1).to(torch::kFloat);
  losses::HmrLoss loss(smpl);
  const auto L = loss(theta, t);
  EXPECT_NEAR(L.reproject.item<double>(), expected, 1e-4 * std::max(1.0, expected));
  EXPECT_NEAR(L.total.item<double>(), 60.0 * expected, 6e-3 * std::max(1.0, expected));
  EXPECT_GT(expected, 0.5);  // the check is not vacuous
}

TEST(Foundations, Rot6dKnownValues) {
  // Columns a1 = (1, 1, 0), a2 = (0, 1, 1) (the input read as [3, 2]). Gram–Schmidt by hand:
  // b1 = (1, 1, 0)/√2, b2 = (−1/2, 1/2, 1)/√(3/2), b3 = b1 × b2 = (1, −1, 1)/√3.
  const auto x = torch::tensor({1.0, 0.0, 1.0, 1.0, 0.0, 1.0}, torch::kDouble).reshape({1, 6});
  const auto R = geometry::rot6d_to_rotmat(x).reshape({3, 3});
  const double r2 = std::sqrt(2.0), r15 = std::sqrt(1.5), r3 = std::sqrt(3.0);
  const auto expected = torch::tensor({1 / r2, -0.5 / r15, 1 / r3,  //
                                       1 / r2, 0.5 / r15, -1 / r3,  //
                                       0.0, 1 / r15, 1 / r3},
                                      torch::kDouble)
                            .reshape({3, 3});
  EXPECT_TRUE(torch::allclose(R.to(torch::kDouble), expected, 1e-6, 1e-6)) << R;
  // The identity's first two columns give the identity; a scaled input gives the same rotation.
  const auto I = geometry::rot6d_to_rotmat(torch::tensor({3.0, 0.0, 0.0, 2.0, 0.0, 0.0}).reshape({1, 6}));
  EXPECT_TRUE(torch::allclose(I.reshape({3, 3}), torch::eye(3), 1e-6, 1e-6)) << I;
}

TEST(Foundations, FlippedPoseGivesMirroredBodyOnSymmetricModel) {
  body::SMPL smpl(body::make_synthetic_model(), 10, torch::kDouble);
  torch::manual_seed(5);
  const auto pose = (torch::rand({3, 72}, torch::kDouble) - 0.5) * 0.8;
  body::SMPLInput a, b;
  a.pose = pose;
  b.pose = body::flip_smpl_pose(pose);
  const auto oa = smpl.forward(a), ob = smpl.forward(b);
  const auto mirror = torch::tensor({-1.0, 1.0, 1.0}, torch::kDouble);
  // Joints: joint i of the flipped pose is the mirror image of joint perm[i] of the original.
  const auto& perm = body::smpl_flip_permutation();
  std::vector<int64_t> pj(perm.begin(), perm.end());
  const auto ja = (oa.joints * mirror).index_select(1, torch::tensor(pj));
  EXPECT_TRUE(torch::allclose(ob.joints, ja, 1e-9, 1e-9)) << (ob.joints - ja).abs().max();
  // Mesh: vertex i of the flipped body is the mirror of the vertex whose rest position mirrors
  // vertex i's (the synthetic model is left-right symmetric; found by nearest neighbour).
  const auto v0 = smpl.v_template();
  const auto d = torch::cdist(v0 * mirror, v0);
  const auto [mind, pv] = d.min(1);
  ASSERT_LT(mind.max().item<double>(), 1e-6) << "the synthetic template is not mirror-symmetric";
  const auto va = (oa.vertices * mirror).index_select(1, pv);
  // (0.2 mm: the synthetic pose blend shapes are symmetric to ~0.07 mm, the body moves by cm.)
  EXPECT_LT((ob.vertices - va).abs().max().item<double>(), 2e-4);
  // Not vacuous: the pose really changes under the flip.
  EXPECT_GT((ob.vertices - oa.vertices).abs().max().item<double>(), 1e-2);
}

TEST(Foundations, MixedLoaderSharesAndMocapRows) {
  const auto& s = smplcap::testing::sets();
  data::LoaderOptions o;
  o.batch_size(16);
  o.mocap_factor(2);
  o.num_workers(0);
  o.seed(11);
  o.sample().crop().crop_size(16);
  data::MixedLoader loader({data::read_annotations(s.h36m, "h36m"), data::read_annotations(s.lsp, "lsp")}, {1, 3},
                           {data::read_mocap(s.mocap)}, o);
  const auto file = data::read_mocap(s.mocap);
  int64_t n0 = 0, n = 0;
  for (int b = 0; b < 50; ++b) {
    const data::Batch batch = loader.next();
    n0 += (batch.dataset == 0).sum().item<int64_t>();
    n += batch.dataset.size(0);
    ASSERT_EQ(batch.mocap_pose.size(0), 32);
    // Every mocap sample is a row of the file, pose and shape together.
    const auto rows = torch::cat({batch.mocap_pose, batch.mocap_betas}, 1).to(torch::kDouble);
    const auto ref = torch::cat({file.pose, file.betas}, 1).to(torch::kFloat).to(torch::kDouble);
    EXPECT_LT(std::get<0>(torch::cdist(rows, ref).min(1)).max().item<double>(), 1e-5);
  }
  // Weight share 1/4 over 800 samples: binomial σ ≈ 0.015.
  EXPECT_NEAR(static_cast<double>(n0) / static_cast<double>(n), 0.25, 0.06);
}

TEST(Foundations, AdamStateRoundTripsThroughCheckpoint) {
  const std::string dir = smplcap::testing::temp_dir("foundations_ckpt");
  torch::manual_seed(1);
  nets::Hmr g(nets::HmrOptions().depth(18).input_size(32));
  nets::Discriminator d;
  torch::optim::Adam og(g->parameters(), torch::optim::AdamOptions(1e-3).weight_decay(1e-4));
  torch::optim::Adam od(d->parameters(), torch::optim::AdamOptions(1e-3));
  g->eval();  // no dropout: the steps below are deterministic
  const auto x = torch::randn({2, 3, 32, 32});
  const auto step = [&](nets::HmrImpl& gen, nets::DiscriminatorImpl& disc, torch::optim::Adam& a, torch::optim::Adam& b) {
    a.zero_grad();
    b.zero_grad();
    const auto th = gen.forward(x);
    (th.square().mean() + disc.forward_theta(th).mean()).backward();
    a.step();
    b.step();
  };
  step(*g, *d, og, od);
  step(*g, *d, og, od);
  nets::save_checkpoint(dir + "/c.pt", *g, d.get(), &og, &od);
  nets::Hmr g2(nets::HmrOptions().depth(18).input_size(32));
  nets::Discriminator d2;
  torch::optim::Adam og2(g2->parameters(), torch::optim::AdamOptions(1e-3).weight_decay(1e-4));
  torch::optim::Adam od2(d2->parameters(), torch::optim::AdamOptions(1e-3));
  nets::load_checkpoint(dir + "/c.pt", *g2, d2.get(), &og2, &od2);
  g2->eval();
  // Adam moments and step counts, parameter by parameter.
  const auto p1 = g->parameters(), p2 = g2->parameters();
  ASSERT_EQ(p1.size(), p2.size());
  int checked = 0;
  for (size_t i = 0; i < p1.size(); ++i) {
    const auto k1 = c10::guts::to_string(p1[i].unsafeGetTensorImpl());
    const auto k2 = c10::guts::to_string(p2[i].unsafeGetTensorImpl());
    if (!og.state().count(k1)) continue;
    ASSERT_TRUE(og2.state().count(k2)) << "parameter " << i << " lost its Adam state";
    const auto& s1 = static_cast<const torch::optim::AdamParamState&>(*og.state().at(k1));
    const auto& s2 = static_cast<const torch::optim::AdamParamState&>(*og2.state().at(k2));
    EXPECT_EQ(s1.step(), 2);
    EXPECT_EQ(s2.step(), 2);
    EXPECT_TRUE(torch::equal(s1.exp_avg(), s2.exp_avg()));
    EXPECT_TRUE(torch::equal(s1.exp_avg_sq(), s2.exp_avg_sq()));
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(p1.size()));
  // One more step on each: the resumed one equals the uninterrupted one.
  step(*g, *d, og, od);
  step(*g2, *d2, og2, od2);
  for (size_t i = 0; i < p1.size(); ++i) EXPECT_TRUE(torch::equal(p1[i], p2[i])) << i;
  const auto q1 = d->parameters(), q2 = d2->parameters();
  for (size_t i = 0; i < q1.size(); ++i) EXPECT_TRUE(torch::equal(q1[i], q2[i])) << i;
}
