// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The trainer's configuration (SPEC.md §5, paper Section 2.1.3): one options struct, read from a
/// YAML file (yaml-cpp), overridable key by key (`--set model.depth=18`), written back resolved
/// into every run folder.
///
/// Keys are dotted paths into nested YAML maps (`optim.lr_generator`). `data.train`,
/// `data.mocap` and `data.val` are lists of dataset entries `{path, format, weight, image_root}`.
/// Every problem is found before training starts and thrown as ConfigError naming the key or file:
/// an unknown key (with the nearest valid key suggested), a value of the wrong type or range, a
/// missing dataset root, an empty dataset, an initial checkpoint of another architecture.
///
/// Example:
/// \code
///   auto cfg = smplcap::train::load_config("configs/synthetic_small.yaml", {"optim.epochs_adam=2"});
///   cfg.device = "cpu";
///   smplcap::train::Trainer(cfg).fit();
/// \endcode
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "smplcap/losses/losses.h"

namespace smplcap::train {

/// One dataset of the config (`data.train[i]`, `data.mocap[i]`, `data.val[i]`).
struct DatasetEntry {
  std::string path;            ///< annotation file or dataset root (what data::read_annotations takes)
  std::string format = "auto"; ///< lsp, mpii, mpii_mat, coco, spin, h36m, 3dhp, ipi, auto (ignored for mocap)
  double weight = 0;           ///< sampling weight; 0 for every entry = proportional to size
  std::string image_root;      ///< overrides the reader's default image folder ("" = default)
};

/// The whole training setup. Defaults are the paper's (configs/hmr_paper.yaml spells them out).
struct TrainConfig {
  // --- run ---
  std::string run_dir = "runs/hmr";  ///< `run.dir`: output folder (created; must be empty or absent unless resuming)
  std::string device = "cpu";        ///< `run.device`: "cpu", "cuda", "cuda:1", ...
  int threads = 0;                   ///< `run.threads`: libtorch intra-op threads, 0 = OMP_NUM_THREADS if set, else all cores
  uint64_t seed = 0;                 ///< `run.seed`
  int64_t log_every = 10;            ///< `run.log_every`: steps between progress lines
  int64_t checkpoint_every = 1000;   ///< `run.checkpoint_every`: steps between checkpoints (latest + step_<N>); 0 = epoch ends only
  int64_t keep_checkpoints = 2;      ///< `run.keep_checkpoints`: weights-only step_<N>.pt copies kept (the newest); 0 = all
  int64_t validate_every = 0;        ///< `run.validate_every`: steps between validations; 0 = each epoch end
  int64_t stop_after = 0;            ///< `run.stop_after`: stop after this global step as if interrupted (tests, budgets); 0 = never
  // --- model ---
  int64_t depth = 50;                ///< `model.depth`: ResNet 18 / 34 / 50
  int64_t input_size = 224;          ///< `model.input_size`: crop side (px)
  int64_t iterations = 3;            ///< `model.iterations`: regressor iterations
  std::string encoder_weights;       ///< `model.encoder_weights`: torchvision ResNet weights (.pth/.npz/.pt), "" = random
  std::string mean_params;           ///< `model.mean_params`: "" = documented default
  std::string body_model = "synthetic";  ///< `model.body_model`: SMPL file, or "synthetic"
  std::string init_checkpoint;       ///< `model.init_checkpoint`: start from these weights (architecture must match)
  bool disc_sigmoid = true;          ///< `model.disc_sigmoid`: sigmoid discriminator outputs (SPEC.md §4 decision)
  double dropout = 0.5;              ///< `model.dropout`: the regressor's dropout (SPEC.md §3)
  bool freeze_bn = false;            ///< `model.freeze_bn`: encoder batch norms use their running statistics (eval mode) while training
  // --- data ---
  std::vector<DatasetEntry> train_sets;  ///< `data.train`
  std::vector<DatasetEntry> mocap_sets;  ///< `data.mocap` (SMPL parameters for the discriminators)
  std::vector<DatasetEntry> val_sets;    ///< `data.val` (samples with 3D labels give MPJPE, 2D ones PCK)
  int64_t batch_size = 64;           ///< `data.batch_size`: global image batch (split over ranks)
  int64_t mocap_factor = 3;          ///< `data.mocap_factor`: mocap samples per batch = factor × batch
  int64_t num_workers = 2;           ///< `data.num_workers`: loader threads
  bool augment = true;               ///< `data.augment`: scale / translation / flip (SPEC.md §5)
  bool imagenet_normalize = true;    ///< `data.imagenet_normalize`: the encoder expects ImageNet-normalised input
  int64_t val_max_samples = 0;       ///< `data.val_max_samples`: 0 = all
  bool skip_bad = false;             ///< `data.skip_bad`: skip unreadable samples instead of failing
  // --- optimisation ---
  int64_t epochs_adam = 50;          ///< `optim.epochs_adam`
  int64_t epochs_sgd = 10;           ///< `optim.epochs_sgd`
  int64_t steps_per_epoch = 0;       ///< `optim.steps_per_epoch`: 0 = ceil(train samples / batch)
  double lr_generator = 1e-4;        ///< `optim.lr_generator`
  double lr_discriminator = 1e-5;    ///< `optim.lr_discriminator`
  double weight_decay = 1e-4;        ///< `optim.weight_decay` (both networks)
  double sgd_momentum = 0.9;         ///< `optim.sgd_momentum` (SPEC.md §5 decision)
  double clip_grad_norm = 0;         ///< `optim.clip_grad_norm`: clip each network's gradient norm to this (0 = off, the paper's setting)
  losses::LossWeights weights;       ///< `loss.reproject` / `loss.three_d` / `loss.adversarial` / `loss.height`
  // --- distributed data parallel (torchrun-style; RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT win when set) ---
  int64_t world_size = 1;            ///< `dist.world_size` (WORLD_SIZE)
  int64_t rank = 0;                  ///< `dist.rank` (RANK)
  std::string master_addr = "127.0.0.1";  ///< `dist.master_addr` (MASTER_ADDR)
  int64_t master_port = 29500;       ///< `dist.master_port` (MASTER_PORT)

  /// Total epochs (Adam then SGD).
  int64_t epochs() const { return epochs_adam + epochs_sgd; }
};

/// Parses YAML text (JSON is YAML too) into a config; `overrides` are "dotted.key=value" strings
/// whose value is parsed as YAML (so lists work: `data.mocap=[{path: a.npz}]`); list items are
/// addressed by index (`data.train.0.weight=2`). `source` names the text in error messages.
/// ConfigError naming the key on any problem (unknown keys suggest the nearest valid one).
TrainConfig parse_config(const std::string& yaml_text, const std::vector<std::string>& overrides = {},
                         const std::string& source = "<config>");

/// Reads a YAML file (IoError when missing) and applies parse_config; relative paths are kept as
/// written (relative to the working directory, as a command line would take them).
TrainConfig load_config(const std::string& path, const std::vector<std::string>& overrides = {});

/// The config as YAML text (every key, resolved values); parse_config(config_to_yaml(c)) == c.
std::string config_to_yaml(const TrainConfig& config);

/// Every valid dotted key (scalars and the three dataset lists), for docs and suggestions.
std::vector<std::string> config_keys();

/// Checks the parts of a config that touch the file system, before anything is written: there is
/// a training set, each dataset path, the body model and the encoder weights exist, an initial
/// checkpoint holds the same architecture. ConfigError naming the key and path. (Empty datasets
/// are found by Trainer::setup(), which reads them, also before anything is written.)
void check_config(const TrainConfig& config);

}  // namespace smplcap::train
