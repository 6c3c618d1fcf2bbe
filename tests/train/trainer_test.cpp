// SPDX-License-Identifier: BSD-3-Clause
// The trainer: config errors, one tiny training run (both updates, Adam → SGD, run folder), and
// interrupted-and-resumed == uninterrupted to the bit with a fixed seed and one thread.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/data/readers.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/npy.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/nets/weights.h"
#include "smplcap/train/config.h"
#include "smplcap/train/trainer.h"
#include "test_util.h"
#include "train/train_fixture.h"

namespace fs = std::filesystem;
using namespace smplcap;
using namespace smplcap::train;

using smplcap::testing::sets;

namespace {

TrainConfig tiny_config(const std::string& run_dir) {
  TrainConfig c;
  c.run_dir = run_dir;
  c.threads = 1;
  c.seed = 7;
  c.log_every = 1;
  c.checkpoint_every = 2;
  c.depth = 18;
  c.input_size = 32;
  c.train_sets = {{sets().h36m, "h36m", 2, ""}, {sets().lsp, "lsp", 1, ""}};
  c.mocap_sets = {{sets().mocap, "auto", 0, ""}};
  c.val_sets = {{sets().val, "h36m", 0, ""}};
  c.batch_size = 4;
  c.mocap_factor = 2;
  c.num_workers = 0;
  c.epochs_adam = 1;
  c.epochs_sgd = 1;
  c.steps_per_epoch = 2;
  c.clip_grad_norm = 100;  // SGD at the Adam learning rates diverges on these tiny sets without it
  return c;
}

std::vector<nlohmann::json> read_log(const std::string& run_dir) {
  std::vector<nlohmann::json> out;
  std::ifstream in(fs::path(run_dir) / "log.jsonl");
  std::string line;
  while (std::getline(in, line)) out.push_back(nlohmann::json::parse(line));
  return out;
}

void expect_same_weights(torch::nn::Module& a, torch::nn::Module& b) {
  const auto da = nets::module_state_dict(a), db = nets::module_state_dict(b);
  ASSERT_EQ(da.size(), db.size());
  for (const auto& [k, v] : da) {
    ASSERT_TRUE(db.count(k)) << k;
    EXPECT_TRUE(torch::equal(v, db.at(k))) << k << " max diff " << (v - db.at(k)).abs().max().item<double>();
  }
}

template <typename F>
std::string config_error(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

}  // namespace

TEST(TrainConfig, DefaultsArePapersAndYamlRoundTrips) {
  const TrainConfig d;
  EXPECT_EQ(d.batch_size, 64);
  EXPECT_EQ(d.mocap_factor, 3);
  EXPECT_EQ(d.epochs_adam, 50);
  EXPECT_EQ(d.epochs_sgd, 10);
  EXPECT_DOUBLE_EQ(d.lr_generator, 1e-4);
  EXPECT_DOUBLE_EQ(d.lr_discriminator, 1e-5);
  EXPECT_DOUBLE_EQ(d.weight_decay, 1e-4);
  EXPECT_DOUBLE_EQ(d.weights.reproject, 60);
  EXPECT_DOUBLE_EQ(d.weights.three_d, 60);
  EXPECT_DOUBLE_EQ(d.weights.height, 1);  // on (Δh in cm)² (losses.h)
  EXPECT_DOUBLE_EQ(d.weights.adversarial, 1);
  const TrainConfig c = parse_config("model: {depth: 18}\ndata:\n  train: [{path: a.h5, weight: 2.5}]\n",
                                     {"optim.lr_generator=3e-4", "data.train.0.format=h36m", "run.seed=12"});
  EXPECT_EQ(c.depth, 18);
  EXPECT_DOUBLE_EQ(c.lr_generator, 3e-4);
  EXPECT_EQ(c.seed, 12u);
  ASSERT_EQ(c.train_sets.size(), 1u);
  EXPECT_EQ(c.train_sets[0].format, "h36m");
  EXPECT_DOUBLE_EQ(c.train_sets[0].weight, 2.5);
  const TrainConfig r = parse_config(config_to_yaml(c));
  EXPECT_EQ(config_to_yaml(r), config_to_yaml(c));
  EXPECT_DOUBLE_EQ(r.lr_generator, 3e-4);
  EXPECT_EQ(r.train_sets[0].path, "a.h5");
}

/// fuzz/regressions/<rel> of this checkout; a missing file fails the test.
std::string fuzz_reproducer(const std::string& rel) {
  const std::string p =
      (std::filesystem::path(SMPLCAP_SAMPLES) / ".." / ".." / "fuzz" / "regressions" / rel).lexically_normal().string();
  EXPECT_TRUE(std::filesystem::is_regular_file(p)) << p;
  return p;
}

TEST(FuzzRegressions, ConfigNodeOfAnUnforeseenShapeIsAConfigError) {
  // fuzz_config: yaml-cpp's BadConversion escaped parse_config (a crash for a caller that catches
  // smplcap::Error) on a config with repeated sections and a damaged dataset entry.
  const std::string p = fuzz_reproducer("config/yaml_key_of_unforeseen_shape.yaml");
  try {
    load_config(p);
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(p + ": "), std::string::npos) << e.what();
  }
}

TEST(FuzzRegressions, DamagedTorchScriptRecordIsAFormatError) {
  // fuzz_checkpoint: a checkpoint whose code/ record is damaged made libtorch's TorchScript parser
  // throw its own exception type (not c10::Error) out of read_checkpoint_info. The reproducer's
  // first byte is the target's reader selector (2 = checkpoint).
  std::ifstream in(fuzz_reproducer("checkpoint/damaged_torchscript_record.bin"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 1u);
  ASSERT_EQ(bytes[0], '\x02');
  const std::string path = smplcap::testing::temp_dir("fuzz_checkpoint") + "/damaged.pt";
  std::ofstream(path, std::ios::binary) << bytes.substr(1);
  try {
    nets::read_checkpoint_info(path);
    ADD_FAILURE() << "expected a FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checkpoint"), std::string::npos) << e.what();
  }
}

TEST(TrainConfig, ErrorsNameTheKey) {
  auto msg = config_error([] { parse_config("optim:\n  lr_generater: 1e-3\n"); });
  EXPECT_NE(msg.find("optim.lr_generater"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean 'optim.lr_generator'"), std::string::npos) << msg;
  msg = config_error([] { parse_config("", {"model.dpeth=18"}); });
  EXPECT_NE(msg.find("did you mean 'model.depth'"), std::string::npos) << msg;
  // A truncated key: every key of its section it begins (it was answered with 'model.depth' alone).
  msg = config_error([] { parse_config("", {"optim.epoc=2"}); });
  EXPECT_NE(msg.find("did you mean 'optim.epochs_adam' or 'optim.epochs_sgd'?"), std::string::npos) << msg;
  msg = config_error([] { parse_config("model: {depth: fifty}\n"); });
  EXPECT_NE(msg.find("model.depth"), std::string::npos) << msg;
  EXPECT_NE(msg.find("integer"), std::string::npos) << msg;
  msg = config_error([] { parse_config("model: {depth: 20}\n"); });
  EXPECT_NE(msg.find("18, 34 or 50"), std::string::npos) << msg;
  msg = config_error([] { parse_config("data: {train: [{path: a, wieght: 1}]}\n"); });
  EXPECT_NE(msg.find("data.train[0].wieght"), std::string::npos) << msg;
  msg = config_error([] { parse_config("", {"run.seed"}); });
  EXPECT_NE(msg.find("key=value"), std::string::npos) << msg;
  TrainConfig c;
  c.train_sets = {{"/no/such/dataset.h5", "h36m", 0, ""}};
  msg = config_error([&] { check_config(c); });
  EXPECT_NE(msg.find("data.train[0].path"), std::string::npos) << msg;
  EXPECT_NE(msg.find("/no/such/dataset.h5"), std::string::npos) << msg;
}

TEST(TrainConfig, EveryRangeCheckHasACase) {
  // Each bad value is refused naming its key; the boundary values next to it are accepted.
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{"optim.lr_generator=0"}, "optim.lr_generator"},
      {{"optim.lr_generator=-1e-4"}, "optim.lr_generator"},
      {{"optim.lr_generator=.nan"}, "optim.lr_generator"},
      {{"optim.lr_discriminator=0"}, "optim.lr_discriminator"},
      {{"optim.lr_discriminator=.inf"}, "optim.lr_discriminator"},
      {{"model.dropout=1"}, "model.dropout"},
      {{"model.dropout=-0.1"}, "model.dropout"},
      {{"dist.world_size=3", "data.batch_size=64"}, "data.batch_size"},
      {{"dist.world_size=0"}, "dist.world_size"},
      {{"dist.world_size=2", "dist.rank=2"}, "dist.rank"},
      {{"dist.rank=-1"}, "dist.rank"},
      {{"optim.epochs_adam=0", "optim.epochs_sgd=0"}, "optim.epochs_adam"},
      {{"optim.epochs_adam=-1"}, "optim.epochs_adam"},
      {{"optim.epochs_sgd=-1"}, "optim.epochs_sgd"},
      {{"optim.steps_per_epoch=-1"}, "optim.steps_per_epoch"},
      {{"loss.reproject=-1"}, "loss.reproject"},
      {{"loss.three_d=-1"}, "loss.three_d"},
      {{"loss.adversarial=-1"}, "loss.adversarial"},
      {{"loss.height=-1"}, "loss.height"},
      {{"loss.height=.inf"}, "loss.height"},
      {{"optim.weight_decay=-1e-4"}, "optim.weight_decay"},
      {{"optim.clip_grad_norm=-1"}, "optim.clip_grad_norm"},
      {{"model.input_size=31"}, "model.input_size"},
      {{"model.depth=101"}, "model.depth"},
      {{"model.iterations=0"}, "model.iterations"},
      {{"optim.sgd_momentum=1"}, "optim.sgd_momentum"},
      {{"optim.sgd_momentum=-0.5"}, "optim.sgd_momentum"},
      {{"dist.master_port=0"}, "dist.master_port"},
      {{"dist.master_port=65536"}, "dist.master_port"},
      {{"data.batch_size=0"}, "data.batch_size"},
      {{"data.batch_size=65537"}, "data.batch_size"},
      {{"data.batch_size=2000000000"}, "data.batch_size"},
      {{"data.mocap_factor=-1"}, "data.mocap_factor"},
      {{"data.num_workers=-1"}, "data.num_workers"},
      {{"data.val_max_samples=-1"}, "data.val_max_samples"},
      {{"run.log_every=0"}, "run.log_every"},
      {{"run.checkpoint_every=-1"}, "run.checkpoint_every"},
      {{"run.keep_checkpoints=-1"}, "run.keep_checkpoints"},
      {{"run.validate_every=-1"}, "run.validate_every"},
      {{"run.stop_after=-1"}, "run.stop_after"},
      {{"run.dir="}, "run.dir"},
      {{"run.device=toaster"}, "run.device"},
  };
  for (const auto& [overrides, key] : bad) {
    const std::string msg = config_error([&] { parse_config("", overrides); });
    EXPECT_NE(msg.find("'" + key + "'"), std::string::npos) << overrides[0] << ": " << msg;
  }
  for (const std::vector<std::string> ok :
       {std::vector<std::string>{"model.dropout=0"}, {"model.dropout=0.99"}, {"optim.sgd_momentum=0"},
        {"optim.sgd_momentum=0.99"}, {"model.input_size=32"}, {"dist.world_size=2", "data.batch_size=64"},
        {"dist.master_port=65535"}, {"optim.epochs_adam=0", "optim.epochs_sgd=1"}, {"loss.height=0"},
        {"run.keep_checkpoints=0"}, {"data.batch_size=65536"}})
    EXPECT_NO_THROW(parse_config("", ok)) << ok[0];
}

TEST(Trainer, BadInputFailsBeforeWritingAnything) {
  const std::string base = smplcap::testing::temp_dir("train_bad");
  // An initial checkpoint of another architecture.
  const std::string ckpt = base + "/r50.pt";
  nets::Hmr r34(nets::HmrOptions().depth(34).input_size(32));
  nets::save_checkpoint(ckpt, *r34);
  TrainConfig c = tiny_config(base + "/run1");
  c.init_checkpoint = ckpt;
  auto msg = config_error([&] { Trainer(c).fit(); });
  EXPECT_NE(msg.find("model.init_checkpoint"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ResNet-34"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(base + "/run1"));
  // An empty dataset (a file that reads to zero samples).
  const std::string empty = base + "/empty_mocap.npz";
  // A mocap file in the right layout with no samples (written with io directly: the mocap writer
  // may refuse an empty set, the reader must not crash on one).
  io::write_npz(empty, std::map<std::string, at::Tensor>{{"pose", torch::zeros({0, 72}, torch::kDouble)},
                                                        {"shape", torch::zeros({0, 10}, torch::kDouble)}});
  ASSERT_TRUE(fs::is_regular_file(empty));
  c = tiny_config(base + "/run2");
  c.mocap_sets = {{empty, "auto", 0, ""}};
  msg = config_error([&] { Trainer(c).fit(); });
  EXPECT_NE(msg.find("data.mocap[0]"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(base + "/run2"));
  // A run folder that is not empty.
  fs::create_directories(base + "/run3");
  std::ofstream(base + "/run3/something") << "x";
  msg = config_error([&] { Trainer(tiny_config(base + "/run3")).fit(); });
  EXPECT_NE(msg.find("run.dir"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(base + "/run3/config.yaml"));
}

TEST(Trainer, TinyRunWritesRunFolderAndSwitchesToSgd) {
  const std::string run = smplcap::testing::temp_dir("train_tiny") + "/run";
  Trainer trainer(tiny_config(run));
  const TrainSummary s = trainer.fit();
  EXPECT_EQ(s.steps, 4);
  EXPECT_TRUE(s.finished);
  EXPECT_EQ(trainer.phase(), "sgd");
  for (const char* f : {"config.yaml", "log.jsonl", "curves_loss.png", "curves_val.png", "checkpoints/latest.pt",
                        "checkpoints/best.pt", "checkpoints/step_2.pt", "checkpoints/step_4.pt"})
    EXPECT_TRUE(fs::is_regular_file(fs::path(run) / f)) << f;
  // The resolved config reads back to the same config.
  const TrainConfig back = load_config(run + "/config.yaml");
  EXPECT_EQ(config_to_yaml(back), config_to_yaml(trainer.config()));
  const auto log = read_log(run);
  int steps = 0, vals = 0;
  for (const auto& j : log) {
    if (j.contains("loss/total")) {
      ++steps;
      for (const char* k : {"loss/total", "loss/reproject", "loss/joints3d", "loss/smpl", "loss/adversarial",
                            "loss/discriminator", "lr/generator", "images_per_s"}) {
        ASSERT_TRUE(j.contains(k)) << k << " at step " << j["step"];
        EXPECT_TRUE(std::isfinite(j[k].get<double>())) << k;
      }
      EXPECT_GT(j["loss/total"].get<double>(), 0);
      EXPECT_GT(j["loss/discriminator"].get<double>(), 0);
      EXPECT_DOUBLE_EQ(j["lr/generator"].get<double>(), 1e-4);
      EXPECT_DOUBLE_EQ(j["lr/discriminator"].get<double>(), 1e-5);
      EXPECT_EQ(j["phase"].get<std::string>(), j["step"].get<int64_t>() <= 2 ? "adam" : "sgd");
    }
    if (j.contains("val/mpjpe")) {
      ++vals;
      EXPECT_GT(j["val/mpjpe"].get<double>(), 0);
      EXPECT_GT(j["val/pa_mpjpe"].get<double>(), 0);
    }
  }
  EXPECT_EQ(steps, 4);
  EXPECT_EQ(vals, 2);  // at each epoch end
  EXPECT_TRUE(s.baseline_val.count("val/mpjpe"));
  // The checkpoint holds both optimisers, of the final phase (SGD has momentum buffers).
  const auto info = nets::read_checkpoint_info(run + "/checkpoints/latest.pt");
  EXPECT_TRUE(info.has_discriminator && info.has_optimizer_g && info.has_optimizer_d);
  EXPECT_EQ(info.meta.step, 4);
  // The copies hold the weights only (resuming reads latest.pt alone).
  for (const char* f : {"checkpoints/best.pt", "checkpoints/step_2.pt", "checkpoints/step_4.pt"}) {
    const auto copy = nets::read_checkpoint_info(run + "/" + f);
    EXPECT_TRUE(copy.has_discriminator) << f;
    EXPECT_FALSE(copy.has_optimizer_g || copy.has_optimizer_d) << f;
    EXPECT_LT(fs::file_size(fs::path(run) / f), fs::file_size(fs::path(run) / "checkpoints/latest.pt")) << f;
  }
  // A trained checkpoint predicts at its own input size (32 px here), not at the 224 px default.
  {
    auto hmr = nets::HmrImpl::load(run + "/checkpoints/best.pt");
    ASSERT_EQ(hmr->options.input_size(), 32);
    const auto image = torch::rand({3, 120, 90});
    const auto p = hmr->predict({image}, {nets::PersonHint::from_box(20, 10, 70, 110)});
    EXPECT_EQ(p.crops.sizes(), (torch::IntArrayRef{1, 3, 32, 32}));
    EXPECT_EQ(hmr->crop_image(image, nets::PersonHint::from_box(20, 10, 70, 110)).image.size(1), 32);
  }
  // evaluate() on the written checkpoint agrees with the trainer's own last validation.
  const Metrics m = evaluate(run + "/checkpoints/latest.pt", trainer.config());
  ASSERT_TRUE(m.count("val/mpjpe"));
  EXPECT_NEAR(m.at("val/mpjpe"), s.last_val.at("val/mpjpe"), 1e-3);
}

TEST(Trainer, KeepsOnlyTheNewestStepCheckpoints) {
  const std::string run = smplcap::testing::temp_dir("train_keep") + "/run";
  TrainConfig c = tiny_config(run);
  c.checkpoint_every = 1;
  c.keep_checkpoints = 2;
  c.val_sets.clear();
  Trainer(c).fit();
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(run) / "checkpoints")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"latest.pt", "step_3.pt", "step_4.pt"}));
}

TEST(Trainer, WithoutMocapSkipsTheDiscriminatorWithOneWarning) {
  const std::string run = smplcap::testing::temp_dir("train_nomocap") + "/run";
  TrainConfig c = tiny_config(run);
  c.mocap_sets.clear();
  c.val_sets.clear();
  c.epochs_sgd = 0;
  int warnings = 0;
  set_log_sink([&](LogLevel l, const std::string& m) {
    if (l == LogLevel::Warning && m.find("mocap") != std::string::npos) ++warnings;
  });
  Trainer t(c);
  t.setup();
  const auto before = nets::module_state_dict(t.discriminator());
  std::map<std::string, at::Tensor> copy;
  for (const auto& [k, v] : before) copy[k] = v.clone();
  t.fit();
  set_log_sink(nullptr);
  EXPECT_EQ(warnings, 1);
  for (const auto& [k, v] : nets::module_state_dict(t.discriminator())) EXPECT_TRUE(torch::equal(v, copy.at(k))) << k;
  for (const auto& j : read_log(run))
    if (j.contains("loss/total")) {
      EXPECT_FALSE(j.contains("loss/discriminator"));
      EXPECT_EQ(j["loss/adversarial"].get<double>(), 0.0);
    }
}

TEST(Trainer, InterruptedAndResumedEqualsUninterrupted) {
  const std::string base = smplcap::testing::temp_dir("train_resume");
  TrainConfig c = tiny_config(base + "/full");
  c.val_sets.clear();
  c.epochs_adam = 2;   // 4 Adam steps, then 2 SGD steps
  Trainer full(c);
  full.fit();
  // Stopped after step 5: the checkpoint at step 4 survives, step 5 is lost (as after a kill).
  c.run_dir = base + "/cut";
  c.stop_after = 5;
  {
    Trainer cut(c);
    const auto s = cut.fit();
    EXPECT_EQ(s.steps, 5);
    EXPECT_FALSE(s.finished);
  }
  auto resumed = Trainer::resume(base + "/cut", {"run.stop_after=0"});
  const auto s = resumed->fit();
  EXPECT_EQ(s.steps, 6);
  EXPECT_TRUE(s.finished);
  EXPECT_EQ(resumed->phase(), "sgd");
  expect_same_weights(full.generator(), resumed->generator());
  expect_same_weights(full.discriminator(), resumed->discriminator());
  // The log holds each step once (step 5's lost line was dropped on resume, then redone).
  std::vector<int64_t> steps;
  for (const auto& j : read_log(base + "/cut"))
    if (j.contains("loss/total")) steps.push_back(j["step"].get<int64_t>());
  EXPECT_EQ(steps, (std::vector<int64_t>{1, 2, 3, 4, 5, 6}));
}
