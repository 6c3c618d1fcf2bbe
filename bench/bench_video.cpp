// SPDX-License-Identifier: BSD-3-Clause
// Video refinement speed (SPEC.md §6; docs/video.md): N frames × T iterations with the ResNet-50
// decoder (F = 2048) on the SMPL-size synthetic body model, float32. Compare with
// bench_video_baseline.py (plain PyTorch, same refinement, joints-only skinning) in the same session.
//
//   build/bin/bench_video [--frames 1000] [--iterations 100] [--threads N] [--plain] [--interleave]
//
// --plain: the concatenated [z ‖ Θ] first layer every regressor iteration (no shared W_z·z).
// --interleave: SMPL forward at batch 1 alone and alternating with a BLAS-sized matmul, and one
//               refinement iteration alone and alternating with that matmul.
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/fs.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/refiner.h"

using namespace smplcap;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

int main(int argc, char** argv) {
  int64_t frames = 1000, iterations = 100;
  int threads = 0;
  bool plain = false, interleave = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) frames = std::atoll(argv[++i]);
    else if (a == "--iterations" && i + 1 < argc) iterations = std::atoll(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--plain") plain = true;
    else if (a == "--interleave") interleave = true;
    else {
      std::fprintf(stderr, "usage: bench_video [--frames N] [--iterations T] [--threads N] [--plain] [--interleave]\n");
      return 2;
    }
  }
  set_num_threads(threads);
  torch::manual_seed(0);
  body::SMPL body(body::make_synthetic_model(), 10, torch::kFloat);
  nets::Hmr hmr(nets::HmrOptions().depth(50));
  hmr->eval();
  auto z = torch::randn({frames, 2048}).relu();
  auto x = torch::rand({frames, 19, 2}) * 1.2 - 0.6;
  auto c = torch::rand({frames, 19});
  std::printf("threads=%d frames=%lld iterations=%lld path=%s\n", num_threads(), (long long)frames,
              (long long)iterations, plain ? "plain [z||theta]" : "shared W_z z");

  if (interleave) {
    auto mm_a = torch::randn({1000, 2048}), mm_b = torch::randn({2048, 1024});
    auto b1 = torch::zeros({1, 10}), p1 = torch::randn({1, 72}) * 0.3;
    torch::NoGradGuard ng;
    body::SMPLOutputOptions what;
    const int reps = 400;
    for (int i = 0; i < 20; ++i) body.forward({b1, {}, {}, {}, p1}, what);
    auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i) body.forward({b1, {}, {}, {}, p1}, what);
    const double alone = since(t0) / reps;
    double inter = 0;
    for (int i = 0; i < reps; ++i) {
      torch::mm(mm_a.narrow(0, 0, 64), mm_b);
      auto t1 = Clock::now();
      body.forward({b1, {}, {}, {}, p1}, what);
      inter += since(t1);
    }
    inter /= reps;
    std::printf("SMPL forward batch 1 (full mesh): alone %.3f ms, after a matmul %.3f ms (%.2fx)\n", alone * 1e3,
                inter * 1e3, inter / alone);
  }

  video::VideoRefiner refiner(hmr, body, video::RefineOptions().iterations(1).shared_first_layer(!plain).progress(false));
  refiner.refine(z.narrow(0, 0, std::min<int64_t>(frames, 64)), x.narrow(0, 0, std::min<int64_t>(frames, 64)),
                 c.narrow(0, 0, std::min<int64_t>(frames, 64)));  // warm-up
  refiner.options().iterations(iterations);
  auto t0 = Clock::now();
  auto r = refiner.refine(z, x, c);
  const double s = since(t0);
  const double mflop = plain ? 39.8 : 23.0;  // per frame-iteration, decoder fwd+bwd without weight grads (docs/video.md)
  std::printf("refine: %.2f s total, %.1f ms per iteration, decoder ~%.0f GFLOP/s; loss %.4g -> %.4g\n", s,
              1e3 * s / double(std::max<int64_t>(1, iterations)), mflop * 1e6 * double(frames * iterations) / s / 1e9,
              r.losses.total[0][0].item<double>(), r.losses.total[0][iterations - 1].item<double>());
  return 0;
}
