// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The pretraining loop of the paper (Section 2.1.3, SPEC.md §5) as a hook-based trainer, after
/// SPIN's `BaseTrainer`: setup() builds everything and checks every input before anything is
/// written, train_step() runs one generator update on L (Eq. 1) followed by one discriminator update
/// on L_D (Eq. 10), validate() computes MPJPE / PA-MPJPE (mm) and PCK@0.5 on the validation sets,
/// summaries() writes the JSONL log, the PNG curves and the progress line. Override any hook in a
/// subclass to change one part.
///
/// Schedule: Adam for `epochs_adam` epochs, then SGD (momentum 0.9) for `epochs_sgd`, with the same
/// learning rates and weight decay; the switch keeps the global step and epoch counters running
/// (no restart). A batch without mocap samples (or a config without a mocap set) has no
/// adversarial term and skips the discriminator update, with one warning.
///
/// Run folder (`run.dir`), everything but the log written atomically (temporary file + rename):
///   config.yaml         the resolved config
///   log.jsonl           one JSON object per step ({"step", "epoch", "phase", "loss/<term>",
///                       "lr/generator", "lr/discriminator", "images_per_s"}) and per validation
///                       ({"step", "val/mpjpe", ...}); appended one line per write: a kill leaves at
///                       most one torn last line, which resume drops with the lines after its checkpoint
///   curves_loss.png, curves_val.png
///   checkpoints/latest.pt, best.pt (lowest val/mpjpe, else highest val/pck), step_<N>.pt
/// Resume (Trainer::resume) restores weights, both optimiser states, the phase, epoch, step, the
/// loader position and the random state: with a fixed seed and one thread the resumed run ends
/// with the same weights as an uninterrupted one.
///
/// Example:
/// \code
///   auto cfg = smplcap::train::load_config("configs/synthetic_small.yaml");
///   smplcap::train::Trainer trainer(cfg);
///   smplcap::train::TrainSummary s = trainer.fit();
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "smplcap/train/config.h"

namespace smplcap::nets {
class HmrImpl;
class DiscriminatorImpl;
}  // namespace smplcap::nets
namespace smplcap::data {
struct Batch;
}

namespace smplcap::train {

/// Scalars keyed by name ("loss/total", "val/mpjpe", ...).
using Metrics = std::map<std::string, double>;

/// What fit() returns.
struct TrainSummary {
  std::string run_dir;
  int64_t steps = 0;        ///< global steps done (all runs of this folder)
  int64_t epoch = 0;        ///< epochs completed
  bool finished = false;    ///< the schedule ran to its end (false after run.stop_after)
  double images_per_s = 0;  ///< mean training throughput of this run (all ranks)
  Metrics last_train;       ///< the last step's metrics
  Metrics last_val;         ///< the last validation's metrics (empty without validation sets)
  Metrics baseline_val;     ///< validation metrics of the mean Θ (the regressor's start), for reference
};

class Trainer {
 public:
  /// A new run in `config.run_dir` (which must be absent or empty).
  explicit Trainer(TrainConfig config);
  /// Continues the run in `run_dir` from checkpoints/latest.pt with its config.yaml; `overrides`
  /// ("key=value") may change e.g. run.stop_after or run.threads; the architecture and data keys
  /// must stay as they were.
  static std::unique_ptr<Trainer> resume(const std::string& run_dir, const std::vector<std::string>& overrides = {});
  virtual ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// setup() (once), then steps until the schedule ends or run.stop_after; validates at each epoch
  /// end (or every run.validate_every steps) and checkpoints every run.checkpoint_every steps and
  /// at each epoch end.
  TrainSummary fit();

  // --- hooks ---
  /// Reads and checks the config, datasets, body model, networks and (when resuming) the
  /// checkpoint; creates the run folder only after every check passed. Idempotent.
  virtual void setup();
  /// One generator update on L (Eq. 1) then one discriminator update on L_D (Eq. 10).
  /// Returns the step's metrics ("loss/total", "loss/reproject", "loss/joints3d", "loss/smpl",
  /// "loss/height", "loss/adversarial", "loss/discriminator"). Throws Error on a non-finite loss.
  virtual Metrics train_step(const data::Batch& batch);
  /// Metrics on the validation sets ("val/mpjpe", "val/pa_mpjpe" in mm on samples with 3D labels,
  /// "val/pck" on samples with 2D labels only); empty when there are none.
  virtual Metrics validate();
  /// Appends `metrics` to the log and refreshes the curves (rank 0 only).
  virtual void summaries(const Metrics& metrics);

  /// Validation metrics of a fixed Θ for every sample (e.g. the mean parameters): [85].
  Metrics validate_theta(const at::Tensor& theta);
  /// Writes checkpoints/latest.pt (everything a resume needs: networks, both optimisers' state,
  /// RNG, counters) and, when `extra_name` is not empty, that file with the weights only (no
  /// optimiser state: `best.pt`, `step_<N>.pt`), each atomically. After a `step_<N>.pt` the oldest
  /// step copies beyond `run.keep_checkpoints` are removed.
  void save_checkpoint(const std::string& extra_name = "");

  const TrainConfig& config() const;
  nets::HmrImpl& generator();
  nets::DiscriminatorImpl& discriminator();
  int64_t step() const;
  int64_t epoch() const;
  /// "adam" or "sgd".
  std::string phase() const;
  int64_t steps_per_epoch() const;

  struct State;

 protected:
  Trainer(TrainConfig config, std::string resume_dir);

 private:
  std::unique_ptr<State> s_;
};

/// Trains with `config` (fit() of a new Trainer).
TrainSummary train(const TrainConfig& config);

/// Evaluates a generator checkpoint on the config's validation sets (data.val, or data.train when
/// there is none): the metrics of Trainer::validate().
Metrics evaluate(const std::string& checkpoint, const TrainConfig& config);

}  // namespace smplcap::train
