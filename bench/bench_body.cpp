// SPDX-License-Identifier: BSD-3-Clause
// SMPL forward throughput (bodies/s) on the SMPL-size synthetic model: full mesh vs joints-only,
// forward vs forward+backward, batch 1 / 64 / 1024, float32. Threads: --threads=N (default all).
//   build/bin/bench_body --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstring>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/allocator.h"
#include "smplcap/core/fs.h"

namespace {

const smplcap::body::SMPL& model() {
  static const smplcap::body::SMPL m(smplcap::body::make_synthetic_model(), 10, torch::kFloat);
  return m;
}

struct Inputs {
  at::Tensor betas, pose, transl;
};

Inputs make_inputs(int64_t B, bool grad) {
  torch::manual_seed(0);
  Inputs in{torch::randn({B, 10}), torch::randn({B, 72}) * 0.5, torch::randn({B, 3})};
  if (grad) {
    in.betas.set_requires_grad(true);
    in.pose.set_requires_grad(true);
    in.transl.set_requires_grad(true);
  }
  return in;
}

void run(benchmark::State& state, bool joints_only, bool backward, bool caching = false) {
  smplcap::set_caching_allocator(caching);
  const int64_t B = state.range(0);
  const auto& smpl = model();
  auto in = make_inputs(B, backward);
  smplcap::body::SMPLInput si;
  si.betas = in.betas;
  si.pose = in.pose;
  si.transl = in.transl;
  for (auto _ : state) {
    if (backward) {
      auto out = joints_only ? smpl.forward_joints(si) : smpl.forward(si);
      auto loss = joints_only ? out.joints.sum() + out.keypoints.sum() : out.vertices.sum();
      loss.backward();
      benchmark::DoNotOptimize(in.pose.grad().data_ptr());
    } else {
      torch::NoGradGuard ng;
      auto out = joints_only ? smpl.forward_joints(si) : smpl.forward(si);
      benchmark::DoNotOptimize((joints_only ? out.keypoints : out.vertices).data_ptr());
    }
  }
  state.counters["bodies/s"] = benchmark::Counter(static_cast<double>(B * state.iterations()), benchmark::Counter::kIsRate);
  state.counters["threads"] = smplcap::num_threads();
  smplcap::set_caching_allocator(false);
}

void BM_FullForward(benchmark::State& s) { run(s, false, false); }
void BM_FullForwardBackward(benchmark::State& s) { run(s, false, true); }
void BM_JointsForward(benchmark::State& s) { run(s, true, false); }
void BM_JointsForwardBackward(benchmark::State& s) { run(s, true, true); }
// The same with smplcap's caching CPU allocator (core/allocator.h): large buffers are reused
// instead of being faulted in again each call.
void BM_FullForward_Caching(benchmark::State& s) { run(s, false, false, true); }
void BM_FullForwardBackward_Caching(benchmark::State& s) { run(s, false, true, true); }
void BM_JointsForward_Caching(benchmark::State& s) { run(s, true, false, true); }

BENCHMARK(BM_FullForward)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FullForwardBackward)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_JointsForward)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_JointsForwardBackward)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FullForward_Caching)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FullForwardBackward_Caching)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_JointsForward_Caching)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  int threads = 0;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--threads=", 10) == 0)
      threads = std::atoi(argv[i] + 10);
    else
      rest.push_back(argv[i]);
  }
  smplcap::set_num_threads(threads);
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
