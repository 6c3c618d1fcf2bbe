// SPDX-License-Identifier: BSD-3-Clause
// Body-model subcommands: convert-model, make-synthetic-model, body-demo.
#include <torch/types.h>

#include "commands.h"
#include "smplcap/body/model_data.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/log.h"
#include "smplcap/demo/body_demo.h"

namespace smplcap::cli {

void register_body_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto* cmd = app.add_subcommand("convert-model", "Convert an SMPL model file (.pkl/.npz/.h5) to another format");
    auto src = std::make_shared<std::string>();
    auto dst = std::make_shared<std::string>();
    cmd->add_option("IN", *src, "input model (.pkl, .npz, .h5)")->required();
    cmd->add_option("OUT", *dst, "output model (.h5, .npz, .pkl)")->required();
    cmd->callback([src, dst]() {
      body::convert_model(*src, *dst);
      log_info("converted ", *src, " -> ", *dst);
    });
  }
  {
    auto* cmd = app.add_subcommand("make-synthetic-model",
                                   "Write the deterministic synthetic SMPL-format model (not SMPL) for tests and demos");
    auto out = std::make_shared<std::string>();
    auto o = std::make_shared<body::SyntheticModelOptions>();
    cmd->add_option("OUT", *out, "a .h5/.npz/.pkl file, or a folder to get all three")->required();
    cmd->add_option("--num-betas", o->num_betas(), "shape directions (up to 300)");
    cmd->add_option("--seed", o->seed(), "seed for the shape directions beyond the first 10");
    cmd->callback([out, o]() { body::write_synthetic_model(*out, *o); });
  }
  {
    auto* cmd = app.add_subcommand("body-demo", "Build the synthetic model (or load --model) and pose a body: OBJ + joints");
    auto o = std::make_shared<demo::BodyDemoOptions>();
    cmd->add_option("--model", o->model(), "SMPL model file; default: the synthetic model, written to OUT");
    cmd->add_option("--out", o->out(), "output folder")->capture_default_str();
    cmd->callback([o]() { demo::run_body_demo(*o); });
  }
  (void)global;
}

}  // namespace smplcap::cli
