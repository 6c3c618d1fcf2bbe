// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "smplcap/core/error.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/weights.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::nets;

TEST(Checkpoint, RoundTripWithOptimisers) {
  torch::manual_seed(0);
  const auto dir = smplcap::testing::temp_dir("checkpoint");
  Hmr hmr(HmrOptions().depth(18).input_size(64));
  Discriminator disc;
  torch::optim::Adam opt_g(hmr->parameters(), torch::optim::AdamOptions(1e-4));
  torch::optim::Adam opt_d(disc->parameters(), torch::optim::AdamOptions(1e-5));
  auto theta = hmr->forward(torch::randn({2, 3, 64, 64}));
  (theta.pow(2).sum() + disc->forward_theta(theta).sum()).backward();
  opt_g.step();
  opt_d.step();
  const auto path = dir + "/ckpt.pt";
  CheckpointMeta meta;
  meta.epoch = 7;
  meta.step = 1234;
  save_checkpoint(path, *hmr, disc.get(), &opt_g, &opt_d, meta);
  EXPECT_TRUE(std::filesystem::exists(path));

  auto info = read_checkpoint_info(path);
  EXPECT_EQ(info.version, kCheckpointVersion);
  EXPECT_EQ(info.hmr.depth(), 18);
  EXPECT_EQ(info.hmr.input_size(), 64);
  EXPECT_TRUE(info.has_discriminator && info.has_optimizer_g && info.has_optimizer_d);
  EXPECT_EQ(info.meta.epoch, 7);
  EXPECT_EQ(info.meta.step, 1234);

  auto back = HmrImpl::load(path);
  auto a = module_state_dict(*hmr), b = module_state_dict(*back);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, v] : a) EXPECT_TRUE(v.equal(b.at(k))) << k;

  Discriminator disc2;
  Hmr hmr2(HmrOptions().depth(18).input_size(64));
  torch::optim::Adam og2(hmr2->parameters(), torch::optim::AdamOptions(1e-4));
  torch::optim::Adam od2(disc2->parameters(), torch::optim::AdamOptions(1e-5));
  load_checkpoint(path, *hmr2, disc2.get(), &og2, &od2);
  for (const auto& [k, v] : module_state_dict(*disc)) EXPECT_TRUE(v.equal(module_state_dict(*disc2).at(k))) << k;
  // The optimisers' state, parameter by parameter and tensor by tensor (Adam: step, exp_avg,
  // exp_avg_sq), and their hyper-parameters: a load that drops or rebuilds the state fails here.
  int compared = 0;
  auto same_adam = [&](torch::optim::Adam& a, torch::optim::Adam& b, const std::vector<at::Tensor>& pa,
                       const std::vector<at::Tensor>& pb, const char* what) {
    ASSERT_EQ(pa.size(), pb.size()) << what;
    ASSERT_GT(a.state().size(), pa.size() / 2) << what << ": most parameters had a step";
    ASSERT_EQ(b.state().size(), a.state().size()) << what << ": the loaded optimiser's state";
    double mass = 0;
    for (size_t i = 0; i < pa.size(); ++i) {
      const auto ka = c10::guts::to_string(pa[i].unsafeGetTensorImpl());
      const auto kb = c10::guts::to_string(pb[i].unsafeGetTensorImpl());
      if (!a.state().count(ka)) continue;
      ASSERT_EQ(b.state().count(kb), 1u) << what << " parameter " << i << ": no state after loading";
      const auto& sa = static_cast<const torch::optim::AdamParamState&>(*a.state().at(ka));
      const auto& sb = static_cast<const torch::optim::AdamParamState&>(*b.state().at(kb));
      EXPECT_EQ(sa.step(), sb.step()) << what << " parameter " << i;
      EXPECT_TRUE(torch::equal(sa.exp_avg(), sb.exp_avg())) << what << " parameter " << i << " exp_avg";
      EXPECT_TRUE(torch::equal(sa.exp_avg_sq(), sb.exp_avg_sq())) << what << " parameter " << i << " exp_avg_sq";
      mass += sa.exp_avg().abs().sum().item<double>();
      ++compared;
    }
    EXPECT_GT(mass, 0) << what << ": a zero state proves nothing";
    ASSERT_EQ(a.param_groups().size(), b.param_groups().size()) << what;
    const auto& oa = static_cast<const torch::optim::AdamOptions&>(a.param_groups()[0].options());
    const auto& ob = static_cast<const torch::optim::AdamOptions&>(b.param_groups()[0].options());
    EXPECT_EQ(oa.lr(), ob.lr()) << what;
  };
  same_adam(opt_g, og2, hmr->parameters(), hmr2->parameters(), "generator");
  same_adam(opt_d, od2, disc->parameters(), disc2->parameters(), "discriminator");
  EXPECT_GT(compared, 50);
}

TEST(Checkpoint, ClearErrors) {
  const auto dir = smplcap::testing::temp_dir("checkpoint_err");
  Hmr hmr(HmrOptions().depth(18).input_size(64));
  const auto path = dir + "/ckpt.pt";
  save_checkpoint(path, *hmr);
  // Wrong shapes: a ResNet-34 generator has more blocks; a ResNet-50 one has other shapes.
  Hmr r34(HmrOptions().depth(34).input_size(64));
  EXPECT_THROW(load_checkpoint(path, *r34), FormatError);
  Hmr r50(HmrOptions().depth(50).input_size(64));
  try {
    load_checkpoint(path, *r50);
    ADD_FAILURE() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  Discriminator d;
  EXPECT_THROW(load_checkpoint(path, *hmr, d.get()), FormatError);  // no discriminator in the file
  EXPECT_THROW(read_checkpoint_info(dir + "/missing.pt"), IoError);
  // Another torch archive without the marker, and a wrong version.
  torch::serialize::OutputArchive ar;
  ar.write("format", c10::IValue(std::string("smplcap-hmr-checkpoint")));
  ar.write("format_version", c10::IValue(int64_t(99)));
  ar.save_to(dir + "/v99.pt");
  try {
    read_checkpoint_info(dir + "/v99.pt");
    ADD_FAILURE() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("version 99"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/junk.pt") << "not a checkpoint";
  EXPECT_THROW(read_checkpoint_info(dir + "/junk.pt"), FormatError);
}

// NaN or infinite weights (a diverged run, a damaged file) are refused on load, naming the file,
// the section and the parameter, instead of a network that predicts NaN (docs/bad_input.md).
TEST(Checkpoint, NonFiniteWeightsAreRefused) {
  const auto dir = smplcap::testing::temp_dir("checkpoint_nan");
  Hmr hmr(HmrOptions().depth(18).input_size(64));
  Discriminator disc;
  std::string pname, bname;
  {
    torch::NoGradGuard no_grad;
    auto params = hmr->named_parameters();
    pname = params.begin()->key();
    params.begin()->value().view(-1)[5] = NAN;
    params.begin()->value().view(-1)[7] = NAN;
    auto dp = disc->named_parameters();
    bname = dp.begin()->key();
  }
  const auto path = dir + "/nan.pt";
  save_checkpoint(path, *hmr);
  const std::string want = path + ": checkpoint 'generator' parameter '" + pname + "' ";
  try {
    load_checkpoint(path, *Hmr(HmrOptions().depth(18).input_size(64)));
    ADD_FAILURE() << "no error";
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(want), std::string::npos) << m;
    EXPECT_NE(m.find(" holds 2 non-finite values (first: nan at flat index 5); expected finite weights"),
              std::string::npos)
        << m;
  }
  try {
    HmrImpl::load(path);
    ADD_FAILURE() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
  }
  // The discriminator's weights too (an infinity in a finite generator's checkpoint).
  Hmr good(HmrOptions().depth(18).input_size(64));
  {
    torch::NoGradGuard no_grad;
    disc->named_parameters().begin()->value().view(-1)[0] = -INFINITY;
  }
  const auto dpath = dir + "/disc_inf.pt";
  save_checkpoint(dpath, *good, disc.get());
  EXPECT_NO_THROW(load_checkpoint(dpath, *Hmr(HmrOptions().depth(18).input_size(64))));  // generator only
  try {
    Discriminator d2;
    load_checkpoint(dpath, *Hmr(HmrOptions().depth(18).input_size(64)), d2.get());
    ADD_FAILURE() << "no error";
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(dpath + ": checkpoint 'discriminator' parameter '" + bname + "' "), std::string::npos) << m;
    EXPECT_NE(m.find("holds 1 non-finite value (first: -inf at flat index 0)"), std::string::npos) << m;
  }
}

TEST(Checkpoint, HmrOptionsJsonNumbersAreRangeChecked) {
  // hmr_options as a checkpoint stores them; a number that does not fit an int64 (1e300 would be
  // cast by nlohmann's get<int64_t>(): undefined behaviour) or is not integral is a FormatError.
  const auto o = nets::hmr_options_from_json(R"({"depth": 50, "input_size": 224.0, "iterations": 3})");
  EXPECT_EQ(o.depth(), 50);
  EXPECT_EQ(o.input_size(), 224);
  for (const char* text : {R"({"depth": 1e300})", R"({"input_size": 22.5})", R"({"iterations": 18446744073709551615})",
                           R"({"depth": "50"})"}) {
    try {
      nets::hmr_options_from_json(text);
      ADD_FAILURE() << text;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("HMR options: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be an integer"), std::string::npos) << text << ": " << e.what();
    }
  }
}
