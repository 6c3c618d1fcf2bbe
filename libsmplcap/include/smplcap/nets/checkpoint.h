// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Training checkpoints: generator, discriminators, optimiser states, mean parameters (the
/// regressor's `mean_theta` buffer), the model options and a format version, in one file (a
/// torch::serialize archive), written atomically. Loading checks the format version and every
/// tensor's shape and names the offending key.
///
/// Example:
/// \code
///   save_checkpoint("ckpt.pt", *hmr, disc.get(), &opt_g, &opt_d, {.epoch = 3});
///   auto hmr2 = smplcap::nets::HmrImpl::load("ckpt.pt");          // generator only
///   load_checkpoint("ckpt.pt", *hmr, disc.get(), &opt_g, &opt_d);  // resume training
/// \endcode
#pragma once

#include <torch/optim/optimizer.h>

#include <cstdint>
#include <string>

#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"

namespace smplcap::nets {

/// The checkpoint format version this build writes and reads.
constexpr int64_t kCheckpointVersion = 1;

/// Bookkeeping stored beside the weights.
struct CheckpointMeta {
  int64_t epoch = 0;
  int64_t step = 0;
  std::string extra_json = "{}";  ///< free-form (e.g. the resolved training config)
};

/// What a checkpoint says about the networks it holds.
struct CheckpointInfo {
  int64_t version = 0;
  HmrOptions hmr;
  DiscriminatorOptions discriminator;
  bool has_discriminator = false, has_optimizer_g = false, has_optimizer_d = false;
  CheckpointMeta meta;
};

/// Writes a checkpoint atomically. `disc`, `opt_g`, `opt_d` may be null.
void save_checkpoint(const std::string& path, const HmrImpl& hmr, const DiscriminatorImpl* disc = nullptr,
                     const torch::optim::Optimizer* opt_g = nullptr, const torch::optim::Optimizer* opt_d = nullptr,
                     const CheckpointMeta& meta = {});

/// Reads the options and metadata only. IoError when missing, FormatError when not a smplcap
/// checkpoint or of another version.
CheckpointInfo read_checkpoint_info(const std::string& path);

/// Loads into existing networks (whose options must match: shapes are checked tensor by tensor).
/// Null pointers skip that part; asking for a part the file lacks is a FormatError.
CheckpointInfo load_checkpoint(const std::string& path, HmrImpl& hmr, DiscriminatorImpl* disc = nullptr,
                               torch::optim::Optimizer* opt_g = nullptr, torch::optim::Optimizer* opt_d = nullptr);

/// The training record in `info.meta.extra_json` ("trained_on": {"body_model", "body_model_hash",
/// "synthetic_renders_only"}, as train::Trainer writes it); known = false when absent.
TrainingRecord training_record(const CheckpointInfo& info);

/// HmrOptions / DiscriminatorOptions as JSON text and back (unknown keys are a FormatError).
std::string hmr_options_to_json(const HmrOptions& o);
HmrOptions hmr_options_from_json(const std::string& json);

}  // namespace smplcap::nets
