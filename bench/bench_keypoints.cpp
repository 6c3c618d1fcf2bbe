// SPDX-License-Identifier: BSD-3-Clause
// MoveNet frames/s: keypoints::MoveNet (libtorch) against TF.js's WebAssembly backend (XNNPACK, SIMD)
// on the same files and input, and the machine's float32 matmul rate beside the model's GFLOP/s.
//
//   build/bin/bench_keypoints --benchmark_counters_tabular=true \
//       --benchmark_repetitions=3 --benchmark_enable_random_interleaving=true
//
// Random interleaving alternates the C++ and TF.js runs, so both see the same machine state. The
// TF.js rows start node once per iteration (tests/keypoints/tfjs_reference.mjs --backend wasm
// --repeat R) and report the time it measured per image after loading and one warm-up run
// (manual time). Needs tools/fetch_models.sh (thunder rows: --thunder); rows whose files are
// missing are skipped with that message. Threads: libtorch's intra-op count (SMPLCAP_THREADS,
// default 2, the target machine); TF.js-wasm's thread pool size: the same.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "smplcap/core/fs.h"
#include "smplcap/io/tfjs_graph.h"
#include "smplcap/keypoints/graph.h"
#include "smplcap/keypoints/movenet.h"

namespace kp = smplcap::keypoints;
namespace fs = std::filesystem;

namespace {

const char* kVariants[] = {"lightning", "thunder"};

int threads() {
  const char* env = std::getenv("SMPLCAP_THREADS");
  return env && *env ? std::atoi(env) : 2;
}

std::string missing(const std::string& variant) {
  const auto p = kp::movenet_model_path(variant);
  if (fs::exists(p)) return "";
  return "no " + p + ": run tools/fetch_models.sh" + (variant == "thunder" ? " --thunder" : "");
}

kp::MoveNet& net(const std::string& variant) {
  static std::map<std::string, kp::MoveNet> nets;
  auto it = nets.find(variant);
  if (it == nets.end()) it = nets.emplace(variant, kp::MoveNet(kp::MoveNetOptions().variant(variant))).first;
  return it->second;
}

// Multiply-adds ×2 of every convolution, from the filters' shapes and the convolutions' output
// shapes in one run of the graph (the rest of the graph is negligible).
double model_flops(const std::string& variant) {
  auto g = smplcap::io::read_tfjs_graph(kp::movenet_model_path(variant));
  kp::Graph graph(g);
  std::vector<std::string> convs;
  std::vector<at::Tensor> filters;
  std::vector<bool> depthwise;
  for (const auto& n : g.nodes)
    if (n.op.find("Conv2D") != std::string::npos || n.op.find("Depthwise") != std::string::npos) {
      convs.push_back(n.name);
      filters.push_back(g.weights.at(n.inputs.at(1)));
      depthwise.push_back(n.op.find("Depthwise") != std::string::npos);
    }
  const int64_t s = graph.input_shapes()[0][1];
  auto out = graph.run({{graph.input_names()[0], torch::zeros({1, s, s, 3}, torch::kInt)}}, convs);
  double flops = 0;
  for (size_t k = 0; k < convs.size(); ++k) {
    const auto& f = filters[k];  // [kh, kw, in, out] or depthwise [kh, kw, C, M]
    const double macs_per_output = f.size(0) * f.size(1) * (depthwise[k] ? 1 : f.size(2));
    flops += 2.0 * macs_per_output * static_cast<double>(out[k].numel());
  }
  return flops;
}

void BM_MoveNet(benchmark::State& state) {
  const std::string variant = kVariants[state.range(0)];
  const int64_t batch = state.range(1);
  if (auto why = missing(variant); !why.empty()) return state.SkipWithError(why.c_str());
  at::set_num_threads(threads());
  auto& m = net(variant);
  const int64_t s = m->input_size();
  torch::manual_seed(0);
  auto x = torch::randint(0, 256, {batch, s, s, 3}, torch::kInt).to(torch::kByte);
  m->forward(x);  // warm-up (first-call allocations, oneDNN primitive creation)
  for (auto _ : state) benchmark::DoNotOptimize(m->forward(x));
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations() * batch), benchmark::Counter::kIsRate);
  static std::map<std::string, double> flops;
  if (!flops.count(variant)) flops[variant] = model_flops(variant);
  state.counters["GFLOP/s"] = benchmark::Counter(flops[variant] * state.iterations() * batch / 1e9, benchmark::Counter::kIsRate);
  state.counters["GFLOP/frame"] = flops[variant] / 1e9;
}
BENCHMARK(BM_MoveNet)->ArgsProduct({{0, 1}, {1, 8}})->ArgNames({"thunder", "batch"})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TfjsWasm(benchmark::State& state) {
  const std::string variant = kVariants[state.range(0)];
  const int64_t batch = state.range(1);
  if (auto why = missing(variant); !why.empty()) return state.SkipWithError(why.c_str());
  const char* tfjs_env = std::getenv("SMPLCAP_TFJS");
  const char* home = std::getenv("HOME");
  const std::string tfjs = tfjs_env && *tfjs_env ? tfjs_env : std::string(home ? home : ".") + "/.cache/smplcap/tfjs";
  if (!fs::exists(tfjs + "/node_modules/@tensorflow/tfjs-backend-wasm"))
    return state.SkipWithError(("no @tensorflow/tfjs-backend-wasm in " + tfjs + ": run tools/fetch_models.sh").c_str());
  const fs::path script = fs::path(__FILE__).parent_path().parent_path() / "tests/keypoints/tfjs_reference.mjs";
  const std::string dir = (fs::temp_directory_path() / "smplcap_bench_keypoints").string();
  fs::create_directories(dir);
  const int64_t s = variant == "thunder" ? 256 : 192;
  torch::manual_seed(0);
  auto x = torch::randint(0, 256, {batch, s, s, 3}, torch::kInt);
  {
    std::ofstream f(dir + "/in.bin", std::ios::binary);
    f.write(static_cast<const char*>(x.data_ptr()), x.numel() * 4);
  }
  const int repeat = 10;
  const std::string cmd = "node '" + script.string() + "' --tfjs '" + tfjs + "' --model '" +
                          kp::movenet_model_path(variant) + "' --input '" + dir + "/in.bin' --shape " +
                          std::to_string(batch) + "," + std::to_string(s) + "," + std::to_string(s) + ",3 --out '" + dir +
                          "/out.bin' --backend wasm --threads " + std::to_string(threads()) + " --repeat " +
                          std::to_string(repeat) + " 2>/dev/null > '" + dir + "/log.json'";
  double total = 0;
  for (auto _ : state) {
    if (std::system(cmd.c_str()) != 0) return state.SkipWithError(("node failed: " + cmd).c_str());
    std::ifstream f(dir + "/log.json");
    std::string line, last;
    while (std::getline(f, line))
      if (!line.empty() && line[0] == '{') last = line;
    const double per_image = nlohmann::json::parse(last).at("seconds_per_image").get<double>();
    state.SetIterationTime(per_image * batch);  // one batch of `batch` images, one after another
    total += per_image * batch;
  }
  state.counters["frames/s"] = static_cast<double>(state.iterations() * batch) / total;
}
BENCHMARK(BM_TfjsWasm)->ArgsProduct({{0, 1}, {1, 8}})->ArgNames({"thunder", "batch"})->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(3);

// The machine's float32 matmul rate (the ceiling a convolution network can approach).
void BM_Matmul(benchmark::State& state) {
  at::set_num_threads(threads());
  const int64_t n = state.range(0);
  auto a = torch::randn({n, n}), b = torch::randn({n, n});
  for (auto _ : state) benchmark::DoNotOptimize(at::mm(a, b));
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * n * n * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Matmul)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
