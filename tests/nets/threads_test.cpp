// SPDX-License-Identifier: BSD-3-Clause
// Thread safety: SMPL's forward and a loaded generator's forward called from 4 threads at once give
// the single-thread results, bit for bit (one intra-op thread, so the arithmetic is the same).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <thread>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/hmr.h"
#include "test_util.h"

using namespace smplcap;

namespace {
constexpr int kThreads = 4, kRounds = 3;

/// Runs f(i) for i in [0, kThreads) on kThreads threads started together.
template <typename F>
void on_threads(F f) {
  std::vector<std::thread> ts;
  for (int i = 0; i < kThreads; ++i) ts.emplace_back([&, i] { f(i); });
  for (auto& t : ts) t.join();
}
}  // namespace

TEST(Threads, SmplForwardFromFourThreadsEqualsOneThread) {
  const int saved = at::get_num_threads();
  at::set_num_threads(1);
  const body::SMPL smpl(body::make_synthetic_model());
  std::vector<body::SMPLInput> in(kThreads);
  std::vector<at::Tensor> ref(kThreads);
  for (int i = 0; i < kThreads; ++i) {
    torch::manual_seed(10 + i);
    in[i].pose = torch::randn({3, 72}) * 0.4;
    in[i].betas = torch::randn({3, 10});
    ref[i] = smpl.forward(in[i]).vertices;
  }
  std::vector<std::vector<at::Tensor>> got(kThreads);
  on_threads([&](int i) {
    for (int r = 0; r < kRounds; ++r) got[i].push_back(smpl.forward(in[(i + r) % kThreads]).vertices);
  });
  for (int i = 0; i < kThreads; ++i)
    for (int r = 0; r < kRounds; ++r) EXPECT_TRUE(torch::equal(got[i][r], ref[(i + r) % kThreads])) << i << " " << r;
  at::set_num_threads(saved);
}

TEST(Threads, LoadedGeneratorFromFourThreadsEqualsOneThread) {
  const int saved = at::get_num_threads();
  at::set_num_threads(1);
  const std::string dir = smplcap::testing::temp_dir("threads");
  {
    torch::manual_seed(5);
    nets::Hmr h(nets::HmrOptions().depth(18).input_size(64));
    nets::save_checkpoint(dir + "/g.pt", *h);
  }
  auto hmr = nets::HmrImpl::load(dir + "/g.pt");
  hmr->eval();
  std::vector<at::Tensor> x(kThreads), ref(kThreads);
  for (int i = 0; i < kThreads; ++i) {
    torch::manual_seed(20 + i);
    x[i] = torch::randn({2, 3, 64, 64});
  }
  {
    // The reference on a second copy of the same file, so the shared cache starts empty below.
    auto solo = nets::HmrImpl::load(dir + "/g.pt");
    solo->eval();
    torch::NoGradGuard g;
    for (int i = 0; i < kThreads; ++i) ref[i] = solo->forward(x[i]);
  }
  std::vector<std::vector<at::Tensor>> got(kThreads);
  on_threads([&](int i) {
    torch::NoGradGuard g;  // per thread: the fused (batch-norm-folded) encoder, built once, shared
    for (int r = 0; r < kRounds; ++r) got[i].push_back(hmr->forward(x[(i + r) % kThreads]));
  });
  for (int i = 0; i < kThreads; ++i)
    for (int r = 0; r < kRounds; ++r) EXPECT_TRUE(torch::equal(got[i][r], ref[(i + r) % kThreads])) << i << " " << r;
  at::set_num_threads(saved);
}
