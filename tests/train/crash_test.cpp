// SPDX-License-Identifier: BSD-3-Clause
// A killed training run loses nothing: the real `smplcap train` is SIGKILLed in the middle of an
// SGD epoch (data.num_workers > 0), resumed with --resume, and its final checkpoint and log equal
// an uninterrupted run's bit for bit (one thread): generator, discriminators, both optimisers'
// state (SGD momentum buffers, which an optimiser rebuilt on resume would lack), step, RNG, log.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <torch/serialize/input-archive.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"
#include "test_util.h"
#include "train/train_fixture.h"

namespace fs = std::filesystem;
using namespace smplcap;

namespace {

std::string write_config(const std::string& path, const std::string& run_dir) {
  const auto& s = smplcap::testing::sets();
  std::ofstream(path) << "run: {dir: '" << run_dir << "', threads: 1, seed: 11, log_every: 1, checkpoint_every: 1}\n"
                      << "model: {depth: 18, input_size: 32}\n"
                      << "data:\n  train: [{path: '" << s.h36m << "', format: h36m}]\n"
                      << "  mocap: [{path: '" << s.mocap << "'}]\n"
                      << "  batch_size: 4\n  mocap_factor: 2\n  num_workers: 2\n"
                      << "optim: {epochs_adam: 1, epochs_sgd: 2, steps_per_epoch: 4, sgd_momentum: 0.9, "
                         "clip_grad_norm: 100}\n";
  return path;
}

std::vector<nlohmann::json> steps_of(const std::string& run_dir) {
  std::vector<nlohmann::json> out;
  std::ifstream in(fs::path(run_dir) / "log.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    auto j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_object() && j.contains("loss/total")) out.push_back(j);
  }
  return out;
}

/// Every entry of two checkpoint archives equal (tensors bit for bit), recursing into the
/// optimiser sub-archives; `extra` (JSON) equal but for the run folder's name.
void expect_same_archive(torch::serialize::InputArchive& a, torch::serialize::InputArchive& b, const std::string& where,
                         const std::string& dir_a, const std::string& dir_b, int& tensors) {
  auto ka = a.keys(), kb = b.keys();
  std::sort(ka.begin(), ka.end());
  std::sort(kb.begin(), kb.end());
  ASSERT_EQ(ka, kb) << where;
  for (const auto& k : ka) {
    // The optimisers' archives key their state by each parameter's address in the writing
    // process; they are compared through optimisers below instead.
    if (where.empty() && (k == "optimizer_g" || k == "optimizer_d")) continue;
    c10::IValue va, vb;
    if (a.try_read(k, va) && b.try_read(k, vb) && !va.isObject()) {
      if (va.isTensor()) {
        ++tensors;
        EXPECT_TRUE(torch::equal(va.toTensor(), vb.toTensor())) << where << k;
      } else if (va.isString() && k == "extra") {
        std::string sa = va.toStringRef(), sb = vb.toStringRef();
        for (size_t p; (p = sb.find(dir_b)) != std::string::npos;) sb.replace(p, dir_b.size(), dir_a);
        EXPECT_EQ(sa, sb) << where << k;
      } else if (va.isList() || va.isTuple()) {
        const auto la = va.isList() ? va.toListRef().vec() : va.toTupleRef().elements().vec();
        const auto lb = vb.isList() ? vb.toListRef().vec() : vb.toTupleRef().elements().vec();
        ASSERT_EQ(la.size(), lb.size()) << where << k;
        for (size_t i = 0; i < la.size(); ++i) {
          if (la[i].isTensor()) {
            ++tensors;
            EXPECT_TRUE(torch::equal(la[i].toTensor(), lb[i].toTensor())) << where << k << "[" << i << "]";
          } else {
            EXPECT_TRUE(la[i] == lb[i]) << where << k << "[" << i << "]";
          }
        }
      } else {
        EXPECT_TRUE(va == vb) << where << k << ": " << va.tagKind() << " values differ";
      }
      continue;
    }
    torch::serialize::InputArchive sa, sb;
    ASSERT_TRUE(a.try_read(k, sa) && b.try_read(k, sb)) << where << k << ": neither a value nor an archive";
    expect_same_archive(sa, sb, where + k + "/", dir_a, dir_b, tensors);
  }
}

}  // namespace

TEST(Crash, KilledMidSgdEpochAndResumedEqualsUninterrupted) {
  const std::string base = smplcap::testing::temp_dir("crash");
  const std::string cli = SMPLCAP_CLI;
  if (cli.empty()) SMPLCAP_SKIP("built without the smplcap CLI (SMPLCAP_BUILD_APPS=OFF)");
  ASSERT_TRUE(fs::is_regular_file(cli)) << cli;
  const std::string run_a = base + "/a", run_b = base + "/b";
  const std::string cfg_a = write_config(base + "/a.yaml", run_a), cfg_b = write_config(base + "/b.yaml", run_b);
  ASSERT_EQ(std::system((cli + " -q train --config '" + cfg_a + "' > '" + base + "/a.txt' 2>&1").c_str()), 0);

  // Run b: SIGKILLed by the trainer itself after step 6's update (the second step of the first SGD
  // epoch, steps 5-8; data workers running), before step 6's log line and checkpoint: the kill point
  // is chosen by the test (SMPLCAP_TEST_KILL_AFTER_STEP), not by timing.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string out = base + "/b.txt";
    freopen(out.c_str(), "w", stdout);
    freopen(out.c_str(), "a", stderr);
    setenv("SMPLCAP_TEST_KILL_AFTER_STEP", "6", 1);
    execl(cli.c_str(), cli.c_str(), "-q", "train", "--config", cfg_b.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status << " (not killed)";
  const auto before = steps_of(run_b);
  ASSERT_FALSE(before.empty());
  EXPECT_EQ(before.back()["step"].get<int64_t>(), 5) << "the kill did not land after step 6's update";
  EXPECT_EQ(before.back()["phase"].get<std::string>(), "sgd");
  EXPECT_TRUE(fs::exists(run_b + "/checkpoints/step_5.pt"));
  EXPECT_FALSE(fs::exists(run_b + "/checkpoints/step_6.pt"));

  ASSERT_EQ(std::system((cli + " -q train --resume '" + run_b + "' >> '" + base + "/b.txt' 2>&1").c_str()), 0);

  // The log: the same steps with the same losses (timings aside).
  const auto la = steps_of(run_a), lb = steps_of(run_b);
  ASSERT_EQ(la.size(), 12u);
  ASSERT_EQ(lb.size(), la.size());
  for (size_t i = 0; i < la.size(); ++i) {
    auto a = la[i], b = lb[i];
    for (auto* j : {&a, &b}) j->erase("images_per_s"), j->erase("step_s");
    EXPECT_EQ(a.dump(), b.dump()) << "log line " << i;
  }
  // The checkpoint: every tensor, the optimisers' state included.
  torch::serialize::InputArchive ca, cb;
  ca.load_from(run_a + "/checkpoints/latest.pt");
  cb.load_from(run_b + "/checkpoints/latest.pt");
  int tensors = 0;
  expect_same_archive(ca, cb, "", run_a, run_b, tensors);
  EXPECT_GT(tensors, 100);  // weights and buffers were all compared
  // The optimisers: load both checkpoints into networks and SGD optimisers built in the same
  // order, then compare each parameter's momentum buffer (the state a resume must restore).
  auto load = [](const std::string& path) {
    auto h = std::make_shared<nets::HmrImpl>(nets::HmrOptions().depth(18).input_size(32));
    auto d = std::make_shared<nets::DiscriminatorImpl>();
    auto og = std::make_shared<torch::optim::SGD>(h->parameters(), torch::optim::SGDOptions(1e-4).momentum(0.9));
    auto od = std::make_shared<torch::optim::SGD>(d->parameters(), torch::optim::SGDOptions(1e-5).momentum(0.9));
    nets::load_checkpoint(path, *h, d.get(), og.get(), od.get());
    return std::make_tuple(h, d, og, od);
  };
  auto [ha, da, oga, oda] = load(run_a + "/checkpoints/latest.pt");
  auto [hb, db, ogb, odb] = load(run_b + "/checkpoints/latest.pt");
  int buffers = 0;
  auto same_momentum = [&](torch::optim::SGD& a, torch::optim::SGD& b, const std::vector<at::Tensor>& pa,
                           const std::vector<at::Tensor>& pb, const char* what) {
    ASSERT_EQ(pa.size(), pb.size());
    for (size_t i = 0; i < pa.size(); ++i) {
      const auto ka = c10::guts::to_string(pa[i].unsafeGetTensorImpl());
      const auto kb = c10::guts::to_string(pb[i].unsafeGetTensorImpl());
      ASSERT_EQ(a.state().count(ka), b.state().count(kb)) << what << " parameter " << i;
      if (!a.state().count(ka)) continue;
      const auto& sa = static_cast<torch::optim::SGDParamState&>(*a.state().at(ka));
      const auto& sb = static_cast<torch::optim::SGDParamState&>(*b.state().at(kb));
      EXPECT_TRUE(torch::equal(sa.momentum_buffer(), sb.momentum_buffer())) << what << " parameter " << i;
      ++buffers;
    }
  };
  same_momentum(*oga, *ogb, ha->parameters(), hb->parameters(), "generator");
  same_momentum(*oda, *odb, da->parameters(), db->parameters(), "discriminator");
  EXPECT_GT(buffers, 50) << "the SGD phase's momentum buffers were not in latest.pt";
}
