// SPDX-License-Identifier: BSD-3-Clause
// Loader throughput: samples/s of the mixed loader with augmentation at 224 px, 1 and 2 worker
// threads, on 320 × 320 JPEGs rendered by the synthetic-data generator.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <filesystem>

#include "smplcap/body/synthetic.h"
#include "smplcap/data/loader.h"
#include "smplcap/data/readers.h"
#include "smplcap/data/synthetic.h"

namespace fs = std::filesystem;
using namespace smplcap::data;

namespace {
// 64 rendered bodies in the LSP format (the generator's own output, read back by the reader).
const Annotations& toy_set() {
  static Annotations a = [] {
    std::string dir = (fs::temp_directory_path() / "smplcap_bench_data").string();
    SyntheticDataOptions o;
    o.format("lsp");
    o.count(64);
    o.width(320).height(320);
    smplcap::body::SMPL model(smplcap::body::make_synthetic_model());
    return read_lsp(make_synthetic_data(model, dir, o));
  }();
  return a;
}

void BM_MixedLoader(benchmark::State& state) {
  LoaderOptions o;
  o.batch_size(64);
  o.num_workers(static_cast<int>(state.range(0)));
  o.seed(1);
  MocapSet mocap;
  mocap.pose = torch::randn({1000, 72});
  mocap.betas = torch::randn({1000, 10});
  MixedLoader loader({toy_set()}, {}, {mocap}, o);
  for (auto _ : state) {
    Batch b = loader.next();
    benchmark::DoNotOptimize(b.images.data_ptr());
  }
  state.SetItemsProcessed(state.iterations() * o.batch_size());
}
}  // namespace

BENCHMARK(BM_MixedLoader)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK_MAIN();
