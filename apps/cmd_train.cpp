// SPDX-License-Identifier: BSD-3-Clause
// Training subcommands: train, evaluate (smplcap::train).
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.h"
#include "smplcap/core/error.h"
#include "smplcap/train/config.h"
#include "smplcap/train/launch.h"
#include "smplcap/train/trainer.h"

namespace smplcap::cli {

void register_train_commands(CLI::App& app, GlobalOptions& global, int argc, char** argv) {
  {
    auto config = std::make_shared<std::string>();
    auto sets = std::make_shared<std::vector<std::string>>();
    auto resume = std::make_shared<std::string>();
    auto nproc = std::make_shared<int>(1);
    auto* cmd = app.add_subcommand("train", "Train the generator and discriminators (paper Section 2.1.3) from a YAML config");
    cmd->add_option("--config", *config, "YAML config (configs/hmr_paper.yaml, configs/synthetic_small.yaml)");
    cmd->add_option("--set", *sets, "override a config key: --set optim.epochs_adam=2 (repeatable; value parsed as YAML)");
    cmd->add_option("--resume", *resume, "continue the run in this folder from checkpoints/latest.pt");
    cmd->add_option("--nproc", *nproc, "local ranks (distributed data parallel); 1 = one process")->capture_default_str();
    cmd->callback([config, sets, resume, nproc, &global, argc, argv]() {
      SMPLCAP_CHECK(!config->empty() || !resume->empty(), ConfigError, "train: give --config FILE or --resume RUN_DIR");
      SMPLCAP_CHECK(*nproc >= 1, ConfigError, "train: --nproc must be >= 1, got ", *nproc);
      if (*nproc > 1 && !std::getenv("RANK")) {
        // Fail on config errors once, here, before starting any rank.
        if (resume->empty()) (void)train::load_config(*config, *sets);
        bool threads_given = global.threads != 0;
        for (const auto& s : *sets) threads_given = threads_given || s.rfind("run.threads=", 0) == 0;
        SMPLCAP_CHECK(train::launch_local_ranks(*nproc, std::vector<std::string>(argv, argv + argc), !threads_given) == 0,
                      Error, "train: a rank failed");
        return;
      }
      std::vector<std::string> overrides = *sets;
      if (global.threads != 0) overrides.push_back("run.threads=" + std::to_string(global.threads));
      train::TrainSummary s;
      if (!resume->empty()) {
        s = train::Trainer::resume(*resume, overrides)->fit();
      } else {
        s = train::Trainer(train::load_config(*config, overrides)).fit();
      }
      std::cout << s.run_dir << ": " << s.steps << " steps, " << s.epoch << " epochs"
                << (s.finished ? "" : " (stopped early)") << ", " << std::setprecision(4) << s.images_per_s
                << " img/s";
      for (const auto& [k, v] : s.last_val) std::cout << ", " << k << " " << v;
      for (const auto& [k, v] : s.baseline_val) std::cout << ", mean-pose " << k << " " << v;
      std::cout << std::endl;
    });
  }
  {
    auto checkpoint = std::make_shared<std::string>();
    auto config = std::make_shared<std::string>();
    auto sets = std::make_shared<std::vector<std::string>>();
    auto* cmd = app.add_subcommand("evaluate", "MPJPE / PA-MPJPE (mm) and PCK@0.5 of a checkpoint on a config's data.val sets");
    cmd->add_option("--checkpoint", *checkpoint, "checkpoint written by smplcap train")->required();
    cmd->add_option("--config", *config, "YAML config naming the datasets (data.val, else data.train)")->required();
    cmd->add_option("--set", *sets, "override a config key (repeatable)");
    cmd->callback([checkpoint, config, sets, &global]() {
      std::vector<std::string> overrides = *sets;
      if (global.threads != 0) overrides.push_back("run.threads=" + std::to_string(global.threads));
      const auto m = train::evaluate(*checkpoint, train::load_config(*config, overrides));
      SMPLCAP_CHECK(!m.empty(), ConfigError, "evaluate: no sample with 3D or 2D labels in the config's datasets");
      for (const auto& [k, v] : m) std::cout << k << " " << v << "\n";
      std::cout << std::flush;
    });
  }
}

}  // namespace smplcap::cli
