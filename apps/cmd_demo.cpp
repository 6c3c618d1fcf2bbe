// SPDX-License-Identifier: BSD-3-Clause
// Demo subcommand: the paper's arm-raise task end to end on a rendered clip (demo/demo.h).
#include <iostream>

#include "commands.h"
#include "smplcap/core/log.h"
#include "smplcap/demo/demo.h"

namespace smplcap::cli {

void register_demo_commands(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "demo",
      "The paper's method end to end: a rendered two-camera arm-raise clip → MoveNet 2D keypoints → single-frame "
      "prediction → video refinement with the height → fusion → motion.bvh, overlays, plots and errors against the "
      "ground truth");
  auto o = std::make_shared<demo::DemoOptions>();
  cmd->add_option("--out", o->out(), "output folder")->capture_default_str();
  cmd->add_flag("--quick", o->quick(), "a reduced run (90 frames, a 60-step generator) for tests");
  cmd->add_option("--frames", o->frames(), "frames per camera (default 264; --quick 90; at least 60)");
  cmd->add_option("--checkpoint", o->checkpoint(),
                  "generator checkpoint (default: the cached demo generator, trained on the first run)");
  cmd->add_option("--cache", o->cache_dir(), "cache of the demo generator (default $SMPLCAP_CACHE/demo or ~/.cache/smplcap/demo)");
  cmd->add_option("--train-steps", o->train_steps(), "training steps of the demo generator (default 300; --quick 60)");
  cmd->add_option("--detector", o->detector(), "MoveNet variant: lightning or thunder")->capture_default_str();
  cmd->add_option("--models", o->models_dir(), "folder of movenet-*.json/.bin (default $SMPLCAP_MODELS or ~/.cache/smplcap/models)");
  cmd->add_option("--iterations", o->iterations(), "refinement iterations per window (default 100, the paper's)");
  cmd->add_option("--lr", o->lr(), "refinement learning rate (the paper's is 0.001; docs/demo.md)")->capture_default_str();
  cmd->add_flag_function("--no-overlay", [o](int64_t) { o->overlay(false); }, "skip the overlay videos");
  cmd->callback([o, &global]() {
    o->progress(!global.quiet);
    const auto report = demo::run_demo(*o);
    std::cout << report.to_text() << std::flush;
    log_info("demo: outputs in ", report.out, " (motion.bvh, cam0/ cam1/ fused/, wrist_height.png, errors.txt)");
  });
}

}  // namespace smplcap::cli
