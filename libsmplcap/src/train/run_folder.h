// SPDX-License-Identifier: BSD-3-Clause
// A training run's folder bookkeeping (private to train): the trainer state in the checkpoints'
// metadata, the random generators' state as hex text, the log trimmed on resume, the step
// checkpoints pruned. The training step itself is trainer.cpp.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "smplcap/render/plot.h"
#include "smplcap/train/config.h"

namespace smplcap::train::detail {

/// Bytes (a uint8 tensor, e.g. a generator's state) as lower-case hex text, and back.
std::string hex_encode(const at::Tensor& bytes);
at::Tensor hex_decode(const std::string& s);

/// The trainer state in a run's checkpoints/latest.pt metadata (phase, step, best, random state),
/// after checking that the checkpoint holds the network the config asks for.
nlohmann::json read_trainer_state(const std::string& ckpt, const TrainConfig& c);

/// On resume: keeps the log lines the checkpoint covers (steps ≤ `step`), drops the lost steps
/// and a line torn by a kill, rewrites the log atomically, and refills the curves' history.
void trim_log(const std::string& log_path, int64_t step, std::map<std::string, render::Series>& history);

/// Removes all but the `keep` newest checkpoints/step_<N>.pt (by N).
void prune_step_checkpoints(const std::filesystem::path& dir, int64_t keep);

}  // namespace smplcap::train::detail
