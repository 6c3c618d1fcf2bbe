// SPDX-License-Identifier: BSD-3-Clause
// Generator inference and one training step (SPEC.md §3–5). Compare with bench_nets_baseline.py
// (plain PyTorch eager, same network and step) and bench_nets_python.py (through the bindings), at
// the same thread count: SMPLCAP_BENCH_THREADS (default: all cores).
//
// Inference variants, each adding one libtorch feature to the one before:
//   Eager        module forward under NoGradGuard (what plain PyTorch eval + no_grad does)
//   Inference    + c10::InferenceMode (no version counters / view tracking)
//   ChannelsLast + NHWC input and weights (oneDNN's preferred layout)
//   Fused        + batch norm folded into the convolutions (ResNet::fuse), channels-last
//   FusedNCHW    folded, but NCHW (isolates the layout effect)
//   Fused_Caching / TrainStep_Caching: the same with smplcap's caching CPU allocator
//                (core/allocator.h), so activations reuse memory instead of page-faulting it in
// Counters: images/s (items_per_second) and GFLOP/s (ResNet-50 at 224 ≈ 4.1 GFLOP per image).
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdlib>

#include "smplcap/core/allocator.h"
#include "smplcap/core/fs.h"
#include "smplcap/losses/losses.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"

using namespace smplcap;

namespace {

int threads() {
  const char* s = std::getenv("SMPLCAP_BENCH_THREADS");
  return s ? std::atoi(s) : 0;
}

nets::Hmr& model() {
  static nets::Hmr hmr = [] {
    set_num_threads(threads());
    torch::manual_seed(0);
    nets::Hmr h;
    h->eval();
    return h;
  }();
  return hmr;
}

void report(benchmark::State& state, int64_t batch) {
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["GFLOP/s"] = benchmark::Counter(model()->encoder->flops_per_image() * double(batch) / 1e9,
                                                 benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = num_threads();
}

void BM_MatmulRate(benchmark::State& state) {
  set_num_threads(threads());
  const int64_t n = state.range(0);
  auto a = torch::randn({n, n}), b = torch::randn({n, n}), c = torch::empty({n, n});
  for (auto _ : state) {
    torch::mm_out(c, a, b);
    benchmark::DoNotOptimize(c.data_ptr());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * n * n / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = num_threads();
}
BENCHMARK(BM_MatmulRate)->Arg(2048)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Encode_Eager(benchmark::State& state) {
  auto& hmr = model();
  auto x = torch::randn({state.range(0), 3, 224, 224});
  torch::NoGradGuard g;
  for (auto _ : state) benchmark::DoNotOptimize(hmr->encoder->forward(x).data_ptr());
  report(state, state.range(0));
}
void BM_Encode_Inference(benchmark::State& state) {
  auto& hmr = model();
  auto x = torch::randn({state.range(0), 3, 224, 224});
  c10::InferenceMode g;
  for (auto _ : state) benchmark::DoNotOptimize(hmr->encoder->forward(x).data_ptr());
  report(state, state.range(0));
}
void BM_Encode_ChannelsLast(benchmark::State& state) {
  auto& hmr = model();
  auto enc = std::dynamic_pointer_cast<nets::ResNetImpl>(hmr->encoder->clone());
  for (auto& p : enc->parameters())
    if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
  enc->eval();
  auto x = torch::randn({state.range(0), 3, 224, 224}).contiguous(at::MemoryFormat::ChannelsLast);
  c10::InferenceMode g;
  for (auto _ : state) benchmark::DoNotOptimize(enc->forward(x).data_ptr());
  report(state, state.range(0));
}
void BM_Encode_Fused(benchmark::State& state) {
  auto fused = model()->encoder->fuse(true);
  auto x = torch::randn({state.range(0), 3, 224, 224});
  for (auto _ : state) benchmark::DoNotOptimize(fused.forward(x).data_ptr());
  report(state, state.range(0));
}
void BM_Encode_FusedNCHW(benchmark::State& state) {
  auto fused = model()->encoder->fuse(false);
  auto x = torch::randn({state.range(0), 3, 224, 224});
  for (auto _ : state) benchmark::DoNotOptimize(fused.forward(x).data_ptr());
  report(state, state.range(0));
}
void BM_Encode_Fused_Caching(benchmark::State& state) {
  set_caching_allocator(true);
  BM_Encode_Fused(state);
  set_caching_allocator(false);
}
/// The full generator (encode + 3-iteration decode) as Hmr::forward runs it in eval + inference mode.
void BM_Hmr_Forward(benchmark::State& state) {
  auto& hmr = model();
  auto x = torch::randn({state.range(0), 3, 224, 224});
  c10::InferenceMode g;
  for (auto _ : state) benchmark::DoNotOptimize(hmr->forward(x).data_ptr());
  report(state, state.range(0));
}
#define SMPLCAP_ENCODE_BENCH(fn) BENCHMARK(fn)->Arg(1)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0)
SMPLCAP_ENCODE_BENCH(BM_Encode_Eager);
SMPLCAP_ENCODE_BENCH(BM_Encode_Inference);
SMPLCAP_ENCODE_BENCH(BM_Encode_ChannelsLast);
SMPLCAP_ENCODE_BENCH(BM_Encode_FusedNCHW);
SMPLCAP_ENCODE_BENCH(BM_Encode_Fused);
SMPLCAP_ENCODE_BENCH(BM_Encode_Fused_Caching);
SMPLCAP_ENCODE_BENCH(BM_Hmr_Forward);
void BM_Hmr_Forward_Caching(benchmark::State& state) {
  set_caching_allocator(true);
  BM_Hmr_Forward(state);
  set_caching_allocator(false);
}
SMPLCAP_ENCODE_BENCH(BM_Hmr_Forward_Caching);

/// One adversarial training step at batch 8 (+ 3 × 8 mocap samples): generator forward (train mode),
/// L = ‖Θ − Θ*‖² stand-in for the supervised terms + L_G (Eq. 9), backward, Adam; then the
/// discriminator on real and detached fake Θ with L_D (Eq. 10), backward, Adam. Same step as
/// bench_nets_baseline.py.
void BM_TrainStep(benchmark::State& state) {
  set_num_threads(threads());
  torch::manual_seed(0);
  const int64_t B = state.range(0);
  nets::Hmr hmr;
  nets::Discriminator disc;
  hmr->train();
  torch::optim::Adam opt_g(hmr->parameters(), torch::optim::AdamOptions(1e-4).weight_decay(1e-4));
  torch::optim::Adam opt_d(disc->parameters(), torch::optim::AdamOptions(1e-5).weight_decay(1e-4));
  auto x = torch::randn({B, 3, 224, 224});
  auto target = torch::randn({B, 85}) * 0.1;
  auto real = torch::randn({3 * B, 85}) * 0.3;
  for (auto _ : state) {
    opt_g.zero_grad();
    auto theta = hmr->forward(x);
    auto loss_g = (theta - target).pow(2).sum(1).mean() + losses::generator_adversarial(disc->forward_theta(theta)).mean();
    loss_g.backward();
    opt_g.step();
    opt_d.zero_grad();
    auto loss_d = losses::discriminator_adversarial(disc->forward_theta(real), disc->forward_theta(theta.detach()));
    loss_d.backward();
    opt_d.step();
  }
  state.SetItemsProcessed(state.iterations() * B);
  state.counters["threads"] = num_threads();
}
BENCHMARK(BM_TrainStep)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(5.0);
void BM_TrainStep_Caching(benchmark::State& state) {
  set_caching_allocator(true);
  BM_TrainStep(state);
  set_caching_allocator(false);
}
BENCHMARK(BM_TrainStep_Caching)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(5.0);

}  // namespace

// Benchmarks without "_Caching" in their name run with libtorch's plain allocator, whatever ran
// before them: decided here, so that building the first model does not turn the caching allocator
// on (the library's default) for the benchmarks that happen to run before a "_Caching" one.
int main(int argc, char** argv) {
  set_caching_allocator(false);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
