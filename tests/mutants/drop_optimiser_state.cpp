// SPDX-License-Identifier: BSD-3-Clause
// Mutant (issue 33), LD_PRELOADed into a test: an optimiser round trip that drops state.
// nets::load_checkpoint loads the weights as the library does, then throws the optimisers' state
// away (as a loader that rebuilt them would). tests/nets/checkpoint_test.cpp
// Checkpoint.RoundTripWithOptimisers must fail on it (tests/mutants/run_mutants.py).
#include <dlfcn.h>
#include <torch/optim/optimizer.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "smplcap/nets/checkpoint.h"

namespace smplcap::nets {

CheckpointInfo load_checkpoint(const std::string& path, HmrImpl& hmr, DiscriminatorImpl* disc,
                               torch::optim::Optimizer* opt_g, torch::optim::Optimizer* opt_d) {
  using Fn = CheckpointInfo (*)(const std::string&, HmrImpl&, DiscriminatorImpl*, torch::optim::Optimizer*,
                      torch::optim::Optimizer*);
  static Fn real = reinterpret_cast<Fn>(dlsym(
      RTLD_NEXT,
      "_ZN7smplcap4nets15load_checkpointERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERNS0_7HmrImplEPNS0_"
      "17DiscriminatorImplEPN5torch5optim9OptimizerESG_"));
  if (!real) {
    std::fprintf(stderr, "mutant drop_optimiser_state: the library's load_checkpoint not found\n");
    std::abort();
  }
  std::fprintf(stderr, "mutant drop_optimiser_state: active\n");
  CheckpointInfo info = real(path, hmr, disc, opt_g, opt_d);
  if (opt_g) opt_g->state().clear();
  if (opt_d) opt_d->state().clear();
  return info;
}

}  // namespace smplcap::nets
