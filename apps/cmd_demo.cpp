// SPDX-License-Identifier: BSD-3-Clause
// Demo subcommand: the paper's arm-raise task end to end on a rendered clip (demo/demo.h).
#include <iostream>

#include "commands.h"
#include "smplcap/core/log.h"
#include "smplcap/demo/demo.h"
#include "smplcap/demo/reproduce.h"

namespace smplcap::cli {

namespace {
void add_pipeline_options(CLI::App* cmd, demo::PipelineOptions& p) {
  cmd->add_option("--checkpoint", p.checkpoint(),
                  "generator checkpoint (default: the cached demo generator, trained on the first run)");
  cmd->add_option("--cache", p.cache_dir(), "cache of the demo generator (default $SMPLCAP_CACHE/demo or ~/.cache/smplcap/demo)");
  cmd->add_option("--train-steps", p.train_steps(), "training steps of the demo generator (default 300; --quick 60)");
  cmd->add_option("--detector", p.detector(), "MoveNet variant: lightning or thunder")->capture_default_str();
  cmd->add_option("--models", p.models_dir(), "folder of movenet-*.json/.bin (default $SMPLCAP_MODELS or ~/.cache/smplcap/models)");
  cmd->add_option("--iterations", p.iterations(), "refinement iterations per window (0 = the refiner's default, the paper's)")->capture_default_str();
  cmd->add_option("--lr", p.lr(), "refinement learning rate (the demo's 0.01; the paper's 0.001; docs/demo.md)")->capture_default_str();
  cmd->add_flag_callback("--no-detection-check", [&p]() { p.check_detections(false); },
                         "keep the 2D detections as given (no check against their neighbours in time; docs/video.md)");
}
}  // namespace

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
  add_pipeline_options(cmd, o->pipeline());
  cmd->add_flag_function("--no-overlay", [o](int64_t) { o->overlay(false); }, "skip the overlay videos");
  cmd->callback([o, &global]() {
    o->progress(!global.quiet);
    const auto report = demo::run_demo(*o);
    std::cout << report.to_text() << std::flush;
    log_info("demo: outputs in ", report.out, " (motion.bvh, cam0/ cam1/ fused/, wrist_height.png, errors.txt)");
  });

  auto* rep = app.add_subcommand(
      "reproduce",
      "The paper's experiments on rendered clips with ground truth: Section 3's speed, position and orientation "
      "tasks, the Section 2.3.1 ablation and the video-versus-single-frame comparison (docs/reproduction.md)");
  auto r = std::make_shared<demo::ReproduceOptions>();
  rep->add_option("--out", r->out(), "output folder (tables.md, results.json, one figure per task)")->capture_default_str();
  rep->add_flag("--quick", r->quick(), "a reduced run (60 frames per clip, the demo's 60-step generator) for tests and CI");
  rep->add_option("--frames", r->frames(), "frames per camera and task (default 264; --quick 60; at least 60)");
  rep->add_option("--task", r->tasks(), "run only these tasks (repeatable): " + [] {
    std::string all;
    for (const auto& t : demo::reproduce_tasks()) all += (all.empty() ? "" : ", ") + t;
    return all;
  }());
  rep->add_flag_function("--no-ablation", [r](int64_t) { r->ablation(false); }, "skip the ablation on the slow task");
  add_pipeline_options(rep, r->pipeline());
  rep->add_flag("--keep-clips", r->keep_clips(), "keep the rendered clips under OUT/clips");
  rep->callback([r, &global]() {
    r->progress(!global.quiet);
    const auto report = demo::run_reproduce(*r);
    std::cout << report.to_markdown() << std::flush;
  });
}

}  // namespace smplcap::cli
