// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/train/trainer.h"

#include <torch/torch.h>

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "smplcap/body/joint_sets.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/camera/projection.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/data/loader.h"
#include "smplcap/data/readers.h"
#include "smplcap/eval/metrics.h"
#include "smplcap/losses/losses.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/discriminator.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/io/image.h"
#include "smplcap/render/plot.h"
#include "io/json_number.h"
#include "train/distributed.h"
#include "train/run_folder.h"

namespace smplcap::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kLspJoints = body::kNumLsp;
using body::keypoint::kHeadTop;
using body::keypoint::kNeck;
// The run folder's bookkeeping (train/run_folder.h).
using detail::hex_decode;
using detail::hex_encode;
using detail::prune_step_checkpoints;
using detail::read_trainer_state;
using detail::trim_log;

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto t = static_cast<int64_t>(s + 0.5);
  if (t >= 3600) return str(t / 3600, "h", (t % 3600) / 60 < 10 ? "0" : "", (t % 3600) / 60, "m");
  if (t >= 60) return str(t / 60, "m", t % 60 < 10 ? "0" : "", t % 60, "s");
  return str(t, "s");
}

data::Annotations read_set(const DatasetEntry& e, const std::string& key, bool skip_bad) {
  data::ReaderOptions ro;
  ro.image_root(e.image_root);
  ro.skip_bad(skip_bad);
  data::Annotations a;
  try {
    a = data::read_annotations(e.path, e.format, ro);
  } catch (const Error& err) {
    throw ConfigError(str("config key '", key, ".path': ", err.what()));
  }
  SMPLCAP_CHECK(a.size() > 0, ConfigError, "config key '", key, ".path': ", e.path, ": the dataset is empty");
  return a;
}

body::SMPL make_body(const std::string& which, c10::Device device) {
  try {
    return body::load_body_model(which, 10, torch::kFloat, device);
  } catch (const Error& e) {
    throw ConfigError(str("config key 'model.body_model': ", e.what()));
  }
}

nets::HmrOptions hmr_options(const TrainConfig& c) {
  return nets::HmrOptions()
      .depth(c.depth)
      .input_size(c.input_size)
      .iterations(c.iterations)
      .mean_params(c.mean_params)
      .encoder_weights(c.encoder_weights);
}

// The one crop of camera/crop.h (the same that predict() and capture use), plus augmentation.
data::SampleOptions sample_options(const TrainConfig& c, bool augment) {
  data::SampleOptions o;
  o.crop().crop_size(c.input_size).imagenet_normalize(c.imagenet_normalize);
  o.augment(augment);
  return o;
}

// Per-sample validation errors of predicted keypoints [B, 19, 3] / camera [B, 3] against one
// batch's labels. Appends to the accumulators.
struct ValAccum {
  std::vector<double> mpjpe, pa_mpjpe, pck;
};

void accumulate(ValAccum& acc, const at::Tensor& kp3d_pred, const at::Tensor& cam, const at::Tensor& kp2d_gt,
                const at::Tensor& kp3d_gt, const at::Tensor& has_3d, const at::Tensor& has_2d,
                camera::WeakPerspective projection) {
  const auto pred = kp3d_pred.narrow(1, 0, kLspJoints).to(torch::kCPU, torch::kDouble);
  const auto gt3 = kp3d_gt.narrow(1, 0, kLspJoints).to(torch::kCPU, torch::kDouble);
  const auto h3 = has_3d.to(torch::kCPU).to(torch::kBool);
  const auto push = [](std::vector<double>& v, const at::Tensor& t) {
    for (int64_t i = 0; i < t.size(0); ++i) v.push_back(t[i].item<double>());
  };
  // 3D samples with at least 4 labelled joints: MPJPE after aligning both at the mid-hip of LSP-14
  // (SPEC.md §5 decision) and PA-MPJPE, labelled joints only (smplcap::eval).
  const auto vis3 = gt3.select(2, 3) > 0;  // [B, 14]
  const auto use3 = h3.logical_and(vis3.sum(1) >= 4).nonzero().squeeze(1);
  if (use3.numel() > 0) {
    const auto p = pred.index_select(0, use3), g = gt3.index_select(0, use3).narrow(2, 0, 3);
    const auto m = vis3.index_select(0, use3).to(torch::kDouble);
    push(acc.mpjpe, eval::mpjpe(p, g, eval::MetricOptions().root_joints(eval::kLspMidHip).mask(m)) * 1000.0);
    push(acc.pa_mpjpe, eval::pa_mpjpe(p, g, eval::MetricOptions().mask(m)) * 1000.0);
  }
  // PCKh@0.5 on 2D-only samples whose neck and head top are labelled.
  const auto proj = camera::weak_perspective_project(kp3d_pred.narrow(1, 0, kLspJoints), cam, projection)
                        .to(torch::kCPU, torch::kDouble);
  const auto gt2 = kp2d_gt.narrow(1, 0, kLspJoints).to(torch::kCPU, torch::kDouble);
  const auto h2 = has_2d.to(torch::kCPU).to(torch::kBool);
  const auto vis2 = gt2.select(2, 2) > 0;  // [B, 14]
  const auto xy = gt2.narrow(2, 0, 2);
  const auto head = eval::lsp_head_size(xy);
  const auto use2 = h2.logical_and(h3.logical_not())
                        .logical_and(vis2.select(1, kNeck))
                        .logical_and(vis2.select(1, kHeadTop))
                        .logical_and(head > 0)
                        .nonzero()
                        .squeeze(1);
  if (use2.numel() > 0)
    push(acc.pck, eval::pck(proj.index_select(0, use2), xy.index_select(0, use2),
                            vis2.index_select(0, use2).to(torch::kDouble), 0.5, head.index_select(0, use2)));
}

Metrics finish(const ValAccum& acc) {
  Metrics m;
  const auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  if (!acc.mpjpe.empty()) {
    m["val/mpjpe"] = mean(acc.mpjpe);
    m["val/pa_mpjpe"] = mean(acc.pa_mpjpe);
    m["val/samples_3d"] = static_cast<double>(acc.mpjpe.size());
  }
  if (!acc.pck.empty()) {
    m["val/pck"] = mean(acc.pck);
    m["val/samples_2d"] = static_cast<double>(acc.pck.size());
  }
  return m;
}

// Runs `predict(images) -> theta` over the validation sets, in batches, without augmentation.
template <typename Predict>
Metrics run_validation(const std::vector<data::Annotations>& sets, const TrainConfig& c, const body::SMPL& smpl,
                       c10::Device device, Predict&& predict) {
  ValAccum acc;
  const data::SampleOptions crop = sample_options(c, false);
  std::mt19937_64 rng(0);
  const int64_t B = std::max<int64_t>(1, c.batch_size / c.world_size);
  int64_t budget = c.val_max_samples > 0 ? c.val_max_samples : INT64_MAX;
  for (const auto& set : sets) {
    const int64_t n = std::min<int64_t>(set.size(), budget);
    budget -= n;
    for (int64_t i0 = 0; i0 < n; i0 += B) {
      const int64_t nb = std::min(B, n - i0);
      std::vector<at::Tensor> imgs, kp2, kp3, h2, h3;
      for (int64_t i = i0; i < i0 + nb; ++i) {
        data::Sample s = data::load_sample(set, i, crop, rng);
        imgs.push_back(s.image);
        kp2.push_back(s.keypoints2d);
        kp3.push_back(s.keypoints3d);
        h2.push_back(torch::tensor(s.has_2d));
        h3.push_back(torch::tensor(s.has_3d));
      }
      at::Tensor theta = predict(torch::stack(imgs).to(device));
      body::SMPLInput in;
      in.pose = camera::theta_pose(theta);
      in.betas = camera::theta_betas(theta);
      const auto kp = smpl.forward_joints(in).keypoints;
      accumulate(acc, kp, camera::theta_cam(theta), torch::stack(kp2), torch::stack(kp3), torch::stack(h2),
                 torch::stack(h3), camera::WeakPerspective::Paper);
    }
    if (budget <= 0) break;
  }
  return finish(acc);
}

}  // namespace

struct Trainer::State {
  TrainConfig config;
  std::string resume_dir;
  bool is_setup = false;
  bool writer = true;  // rank 0
  c10::Device device{c10::kCPU};
  std::unique_ptr<body::SMPL> smpl;
  nets::Hmr hmr{nullptr};
  nets::Discriminator disc{nullptr};
  std::unique_ptr<losses::HmrLoss> loss;
  std::unique_ptr<detail::Distributed> dist;  // world_size > 1
  TrainConfig written;                         // the config as written to config.yaml (no environment values)
  std::unique_ptr<torch::optim::Optimizer> opt_g, opt_d;
  std::string phase = "adam";
  std::unique_ptr<data::MixedLoader> loader;
  std::vector<data::Annotations> val_sets;
  bool has_mocap = false, warned_no_mocap = false;
  int64_t step = 0, spe = 1, total_steps = 1;
  double best = std::numeric_limits<double>::quiet_NaN();
  std::string best_key;
  Metrics baseline;
  // History for the curves.
  std::map<std::string, render::Series> history;  // the log's numbers, for the curves
  double run_images = 0, run_seconds = 0;
};

Trainer::Trainer(TrainConfig config) : Trainer(std::move(config), std::string()) {}

Trainer::Trainer(TrainConfig config, std::string resume_dir) : s_(std::make_unique<State>()) {
  s_->config = std::move(config);
  s_->resume_dir = std::move(resume_dir);
}

Trainer::~Trainer() = default;

std::unique_ptr<Trainer> Trainer::resume(const std::string& run_dir, const std::vector<std::string>& overrides) {
  const std::string cfg_path = (fs::path(run_dir) / "config.yaml").string();
  SMPLCAP_CHECK(fs::is_regular_file(cfg_path), ConfigError, "resume ", run_dir, ": no config.yaml (not a run folder)");
  SMPLCAP_CHECK(fs::is_regular_file(fs::path(run_dir) / "checkpoints" / "latest.pt"), ConfigError, "resume ",
                run_dir, ": no checkpoints/latest.pt (the run never reached its first checkpoint)");
  TrainConfig c = load_config(cfg_path, overrides);
  c.run_dir = run_dir;
  return std::unique_ptr<Trainer>(new Trainer(std::move(c), run_dir));
}

const TrainConfig& Trainer::config() const { return s_->config; }
nets::HmrImpl& Trainer::generator() { return *s_->hmr; }
nets::DiscriminatorImpl& Trainer::discriminator() { return *s_->disc; }
int64_t Trainer::step() const { return s_->step; }
int64_t Trainer::epoch() const { return s_->step / s_->spe; }
std::string Trainer::phase() const { return s_->phase; }
int64_t Trainer::steps_per_epoch() const { return s_->spe; }

namespace {
std::unique_ptr<torch::optim::Optimizer> make_optimizer(const std::string& phase, std::vector<at::Tensor> params,
                                                        double lr, const TrainConfig& c) {
  if (phase == "adam")
    return std::make_unique<torch::optim::Adam>(std::move(params),
                                                torch::optim::AdamOptions(lr).weight_decay(c.weight_decay));
  return std::make_unique<torch::optim::SGD>(
      std::move(params), torch::optim::SGDOptions(lr).momentum(c.sgd_momentum).weight_decay(c.weight_decay));
}

// torchrun's variables win over the config (dist.*).
void apply_environment(TrainConfig& c) {
  const auto get_int = [](const char* name, int64_t& out) {
    const char* v = std::getenv(name);
    if (!v || !*v) return;
    try {
      size_t pos = 0;
      const int64_t x = std::stoll(v, &pos);
      SMPLCAP_CHECK(pos == std::string(v).size(), ConfigError, "");
      out = x;
    } catch (const std::exception&) {
      throw ConfigError(str("environment variable ", name, "='", v, "': expected an integer"));
    }
  };
  get_int("WORLD_SIZE", c.world_size);
  get_int("RANK", c.rank);
  get_int("MASTER_PORT", c.master_port);
  if (const char* a = std::getenv("MASTER_ADDR"); a && *a) c.master_addr = a;
  SMPLCAP_CHECK(c.world_size >= 1 && c.rank >= 0 && c.rank < c.world_size, ConfigError, "distributed: rank ", c.rank,
                " is not in [0, world_size = ", c.world_size, ") (dist.rank / RANK, dist.world_size / WORLD_SIZE)");
  SMPLCAP_CHECK(c.batch_size % c.world_size == 0, ConfigError, "config key 'data.batch_size': ", c.batch_size,
                " is not divisible by the world size ", c.world_size);
}

void all_reduce_grads(detail::Distributed& dist, torch::nn::Module& m) {
  std::vector<at::Tensor> grads;
  for (auto& p : m.parameters()) {
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.mutable_grad());
  }
  torch::NoGradGuard ng;
  dist.all_reduce_mean(grads);
}

double current_lr(const torch::optim::Optimizer& opt) {
  const auto& g = opt.param_groups().front();
  if (auto* a = dynamic_cast<const torch::optim::AdamOptions*>(&g.options())) return a->lr();
  if (auto* s = dynamic_cast<const torch::optim::SGDOptions*>(&g.options())) return s->lr();
  return 0;
}

// Trainer::setup's steps.

/// Absolute paths, so that config.yaml (and --resume) work from any working directory.
void make_paths_absolute(TrainConfig& c) {
  const auto absolute = [](std::string& p) {
    if (!p.empty()) p = fs::absolute(p).lexically_normal().string();
  };
  for (auto* sets : {&c.train_sets, &c.mocap_sets, &c.val_sets})
    for (auto& e : *sets) {
      absolute(e.path);
      absolute(e.image_root);
    }
  if (!body::is_synthetic_model_name(c.body_model)) absolute(c.body_model);
  absolute(c.encoder_weights);
  absolute(c.mean_params);
  absolute(c.init_checkpoint);
}

/// The training, mocap and validation sets of the config, read and checked.
struct Datasets {
  std::vector<data::Annotations> train;
  std::vector<double> weights;  ///< empty: proportional to size
  std::vector<data::MocapSet> mocap;
  std::vector<data::Annotations> val;
  int64_t n_train = 0;
};

Datasets read_datasets(const TrainConfig& c) {
  Datasets d;
  bool any_weight = false;
  for (size_t i = 0; i < c.train_sets.size(); ++i) {
    d.train.push_back(read_set(c.train_sets[i], str("data.train[", i, "]"), c.skip_bad));
    d.weights.push_back(c.train_sets[i].weight);
    any_weight = any_weight || c.train_sets[i].weight > 0;
    d.n_train += d.train.back().size();
  }
  if (!any_weight) d.weights.clear();
  for (size_t i = 0; i < c.mocap_sets.size(); ++i) {
    try {
      d.mocap.push_back(data::read_mocap(c.mocap_sets[i].path));
    } catch (const Error& e) {
      throw ConfigError(str("config key 'data.mocap[", i, "].path': ", e.what()));
    }
    SMPLCAP_CHECK(d.mocap.back().size() > 0, ConfigError, "config key 'data.mocap[", i, "].path': ",
                  c.mocap_sets[i].path, ": the mocap set is empty");
  }
  for (size_t i = 0; i < c.val_sets.size(); ++i)
    d.val.push_back(read_set(c.val_sets[i], str("data.val[", i, "]"), c.skip_bad));
  return d;
}

/// Restores step, best and the random generators' state from read_trainer_state()'s result (of
/// checkpoint `ckpt`, named in the FormatError of a field of another type or range).
void restore_trainer_state(Trainer::State& s, const json& state, const std::string& ckpt) try {
  s.step = io::detail::json_integer(state["step"], "step", 0, std::numeric_limits<int64_t>::max());
  if (state.contains("best") && !state["best"].is_null()) s.best = state["best"].get<double>();
  if (state.contains("best_key")) s.best_key = state["best_key"].get<std::string>();
  if (state.contains("rng_cpu")) {
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(hex_decode(state["rng_cpu"].get<std::string>()));
  }
  // The accelerator's generator drives dropout there; restored on the same kind of device.
  if (state.contains("rng_device") && s.device.type() != c10::kCPU &&
      state.value("rng_device_type", std::string()) == s.device.str()) {
    auto gen = at::globalContext().defaultGenerator(s.device);
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(hex_decode(state["rng_device"].get<std::string>()));
  }
} catch (const json::exception& e) {
  throw FormatError(str(ckpt, ": trainer state: ", e.what()));
}

/// Data parallel: joins the group and starts every rank from rank 0's weights (and buffers).
void join_group(Trainer::State& s, const TrainConfig& c) {
  // SMPLCAP_DIST_STORE_FILE: set by `smplcap train --nproc` (one machine, file rendezvous).
  const char* store = std::getenv("SMPLCAP_DIST_STORE_FILE");
  s.dist = std::make_unique<detail::Distributed>(c.master_addr, static_cast<int>(c.master_port),
                                                 static_cast<int>(c.rank), static_cast<int>(c.world_size), 300,
                                                 store ? std::string(store) : std::string());
  std::vector<at::Tensor> all;
  for (auto* m : {static_cast<torch::nn::Module*>(s.hmr.get()), static_cast<torch::nn::Module*>(s.disc.get())}) {
    for (auto& p : m->parameters()) all.push_back(p.detach());
    for (auto& b : m->buffers())
      if (b.is_floating_point()) all.push_back(b);
  }
  torch::NoGradGuard ng;
  s.dist->broadcast(all, 0);
}


}  // namespace

void Trainer::setup() {
  if (s_->is_setup) return;
  State& s = *s_;
  TrainConfig& c = s.config;
  const bool resuming = !s.resume_dir.empty();
  make_paths_absolute(c);
  s.written = c;
  apply_environment(c);
  s.writer = c.rank == 0;
  // 1. Every check that needs no writing, before the run folder exists.
  check_config(c);
  if (!resuming && s.writer && fs::exists(c.run_dir)) {
    SMPLCAP_CHECK(fs::is_directory(c.run_dir) && fs::is_empty(c.run_dir), ConfigError, "config key 'run.dir': ",
                  c.run_dir, " exists and is not empty: to continue that run resume it (CLI: smplcap train --resume ", c.run_dir,
                  "; Python: smplcap.train(resume=\"", c.run_dir, "\")), or choose another run.dir");
  }
  try {
    s.device = c10::Device(c.device);
  } catch (const std::exception&) {
    throw ConfigError(str("config key 'run.device': not a device: ", c.device));
  }
  set_num_threads(c.threads);
  torch::manual_seed(c.seed);

  Datasets sets = read_datasets(c);
  s.has_mocap = !sets.mocap.empty() && c.mocap_factor > 0;
  s.val_sets = std::move(sets.val);
  s.spe = c.steps_per_epoch > 0 ? c.steps_per_epoch
                                : std::max<int64_t>(1, (sets.n_train + c.batch_size - 1) / c.batch_size);
  s.total_steps = s.spe * c.epochs();

  // 2. Networks, loss, optimisers.
  s.smpl = std::make_unique<body::SMPL>(make_body(c.body_model, s.device));
  try {
    s.hmr = nets::Hmr(hmr_options(c));
  } catch (const Error& e) {
    throw ConfigError(str("config key 'model.encoder_weights' / 'model.mean_params': ", e.what()));
  }
  s.disc = nets::Discriminator(nets::DiscriminatorOptions().sigmoid(c.disc_sigmoid));
  if (!c.init_checkpoint.empty()) {
    try {
      nets::load_checkpoint(c.init_checkpoint, *s.hmr);
    } catch (const Error& e) {
      throw ConfigError(str("config key 'model.init_checkpoint': ", e.what()));
    }
  }
  s.hmr->regressor->drop1->options.p(c.dropout);
  s.hmr->regressor->drop2->options.p(c.dropout);
  s.hmr->to(s.device);
  s.disc->to(s.device);
  losses::HmrLossOptions lo;
  lo.weights(c.weights);
  s.loss = std::make_unique<losses::HmrLoss>(*s.smpl, lo);

  const std::string latest = (fs::path(c.run_dir) / "checkpoints" / "latest.pt").string();
  const json state = resuming ? read_trainer_state(latest, c) : json();
  s.phase = resuming ? state["phase"].get<std::string>() : c.epochs_adam > 0 ? "adam" : "sgd";
  s.opt_g = make_optimizer(s.phase, s.hmr->parameters(), c.lr_generator, c);
  s.opt_d = make_optimizer(s.phase, s.disc->parameters(), c.lr_discriminator, c);
  if (resuming) {
    nets::load_checkpoint(latest, *s.hmr, s.disc.get(), s.opt_g.get(), s.opt_d.get());
    restore_trainer_state(s, state, latest);
  }
  if (c.world_size > 1) join_group(s, c);

  // 3. The loader, positioned at the next batch (batch b is a pure function of (seed, b)).
  data::LoaderOptions lopt;
  lopt.batch_size(static_cast<int>(c.batch_size));
  lopt.mocap_factor(static_cast<int>(c.mocap_factor));
  lopt.num_workers(static_cast<int>(c.num_workers));
  lopt.seed(c.seed);
  lopt.sample(sample_options(c, c.augment));
  lopt.skip_bad(c.skip_bad);
  s.loader = std::make_unique<data::MixedLoader>(std::move(sets.train), sets.weights, std::move(sets.mocap), lopt);
  if (s.step > 0) s.loader->reset(s.step);

  // 4. Only now: the run folder.
  if (s.writer) {
    fs::create_directories(fs::path(c.run_dir) / "checkpoints");
    write_file_atomically((fs::path(c.run_dir) / "config.yaml").string(), config_to_yaml(s.written));
    const std::string log_path = (fs::path(c.run_dir) / "log.jsonl").string();
    if (resuming && fs::exists(log_path)) trim_log(log_path, s.step, s.history);
  }
  s.is_setup = true;
  log_info("train: ", c.run_dir, ": ResNet-", c.depth, " at ", c.input_size, " px on ", s.device.str(), ", ", sets.n_train,
           " training samples, ", s.spe, " steps/epoch, ", c.epochs(), " epochs (", c.epochs_adam, " Adam + ",
           c.epochs_sgd, " SGD)", resuming ? str(", resuming at step ", s.step) : std::string());
}

Metrics Trainer::train_step(const data::Batch& batch_in) {
  State& s = *s_;
  const auto dev = s.device;
  s.hmr->train();
  s.disc->train();
  if (s.config.freeze_bn)
    for (auto& m : s.hmr->encoder->modules(/*include_self=*/false))
      if (dynamic_cast<torch::nn::BatchNorm2dImpl*>(m.get())) m->eval();
  // Data parallel: this rank's share of the global batch (every rank draws the same global batch).
  const int64_t W = s.config.world_size, r = s.config.rank;
  const auto shard = [&](const at::Tensor& x) {
    if (W == 1 || !x.defined() || x.dim() == 0 || x.size(0) == 0) return x;
    const int64_t n = x.size(0) / W;
    return x.narrow(0, r * n, n);
  };
  data::Batch batch = batch_in;
  for (at::Tensor* f : {&batch.images, &batch.keypoints2d, &batch.keypoints3d, &batch.pose, &batch.betas,
                        &batch.height, &batch.has_2d, &batch.has_3d, &batch.has_smpl, &batch.has_height,
                        &batch.mocap_pose, &batch.mocap_betas})
    *f = shard(*f);
  const auto images = batch.images.to(dev);
  losses::LossTargets t;
  t.keypoints2d = batch.keypoints2d.to(dev);
  t.joints3d = batch.keypoints3d.narrow(2, 0, 3).to(dev);
  t.joints3d_visibility = batch.keypoints3d.select(2, 3).to(dev);
  t.pose = batch.pose.to(dev);
  t.betas = batch.betas.to(dev);
  t.height = batch.height.to(dev);
  t.has_3d = batch.has_3d.to(dev);
  t.has_smpl = batch.has_smpl.to(dev);
  t.has_height = batch.has_height.to(dev);
  const bool adversarial = s.has_mocap && batch.mocap_pose.defined() && batch.mocap_pose.size(0) > 0;
  if (!adversarial && !s.warned_no_mocap) {
    log_warning("train: no mocap samples (data.mocap empty or data.mocap_factor 0): no adversarial term and no "
                "discriminator update");
    s.warned_no_mocap = true;
  }

  // Generator update on L (Eq. 1).
  const at::Tensor theta = s.hmr->forward(images);
  const at::Tensor d_fake = adversarial ? s.disc->forward_theta(theta) : at::Tensor();
  const losses::LossTerms L = (*s.loss)(theta, t, d_fake);
  const double total = L.total.item<double>();
  SMPLCAP_CHECK(std::isfinite(total), Error, "train: step ", s.step, ": the generator loss is ", total,
                " (reproject ", L.reproject.item<double>(), ", 3d ", L.joints3d.item<double>(), ", smpl ",
                L.smpl.item<double>(), ", height ", L.height.item<double>(), ", adversarial ",
                L.adversarial.item<double>(), ")");
  s.opt_g->zero_grad();
  L.total.backward();
  if (s.dist) all_reduce_grads(*s.dist, *s.hmr);
  if (s.config.clip_grad_norm > 0) torch::nn::utils::clip_grad_norm_(s.hmr->parameters(), s.config.clip_grad_norm);
  s.opt_g->step();

  Metrics m = {{"loss/total", total},
               {"loss/reproject", L.reproject.item<double>()},
               {"loss/joints3d", L.joints3d.item<double>()},
               {"loss/smpl", L.smpl.item<double>()},
               {"loss/height", L.height.item<double>()},
               {"loss/adversarial", L.adversarial.item<double>()}};
  // Discriminator update on L_D (Eq. 10), on the generator's detached Θ and the mocap samples.
  if (adversarial) {
    const auto mp = batch.mocap_pose.to(dev);
    const auto d_real = s.disc->forward(mp.narrow(1, 3, 69), batch.mocap_betas.to(dev));
    const auto d_fake_d = s.disc->forward_theta(theta.detach());
    const auto loss_d = losses::discriminator_adversarial(d_real, d_fake_d);
    const double ld = loss_d.item<double>();
    SMPLCAP_CHECK(std::isfinite(ld), Error, "train: step ", s.step, ": the discriminator loss is ", ld);
    s.opt_d->zero_grad();  // also clears what the generator's backward left in D
    loss_d.backward();
    if (s.dist) all_reduce_grads(*s.dist, *s.disc);
    if (s.config.clip_grad_norm > 0) torch::nn::utils::clip_grad_norm_(s.disc->parameters(), s.config.clip_grad_norm);
    s.opt_d->step();
    m["loss/discriminator"] = ld;
  }
  if (s.dist) {  // log the mean over the ranks
    std::vector<at::Tensor> v;
    for (const auto& [k, x] : m) v.push_back(torch::tensor(x, torch::kDouble));
    s.dist->all_reduce_mean(v);
    size_t i = 0;
    for (auto& [k, x] : m) x = v[i++].item<double>();
  }
  m["lr/generator"] = current_lr(*s.opt_g);
  m["lr/discriminator"] = current_lr(*s.opt_d);
  return m;
}

Metrics Trainer::validate_theta(const at::Tensor& theta) {
  setup();
  State& s = *s_;
  const auto th = theta.reshape({1, camera::kThetaDim}).to(s.device, torch::kFloat);
  torch::NoGradGuard ng;
  return run_validation(s.val_sets, s.config, *s.smpl, s.device,
                        [&](const at::Tensor& images) { return th.expand({images.size(0), camera::kThetaDim}); });
}

Metrics Trainer::validate() {
  setup();
  State& s = *s_;
  if (s.val_sets.empty()) return {};
  const bool was_training = s.hmr->is_training();
  s.hmr->eval();
  Metrics m;
  {
    torch::NoGradGuard ng;
    m = run_validation(s.val_sets, s.config, *s.smpl, s.device,
                       [&](const at::Tensor& images) { return s.hmr->forward(images); });
  }
  if (was_training) s.hmr->train();
  return m;
}

void Trainer::summaries(const Metrics& metrics) {
  State& s = *s_;
  if (!s.writer) return;
  json j;
  j["step"] = s.step;
  j["epoch"] = s.step / s.spe;
  j["phase"] = s.phase;
  for (const auto& [k, v] : metrics) {
    j[k] = v;
    auto& ser = s.history[k];
    ser.label = k;
    ser.x.push_back(static_cast<double>(s.step));
    ser.y.push_back(v);
  }
  // One write per line: a kill leaves at most one torn last line, which resume drops.
  std::ofstream out((fs::path(s.config.run_dir) / "log.jsonl").string(), std::ios::app);
  out << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  out.flush();
  SMPLCAP_CHECK(out.good(), IoError, (fs::path(s.config.run_dir) / "log.jsonl").string(), ": cannot append to the log");
}

namespace {
void write_curves(const Trainer::State& s, const std::string& run_dir) {
  std::vector<render::Series> loss, val;
  for (const auto& [k, ser] : s.history) {
    if (k.rfind("loss/", 0) == 0) loss.push_back(ser);
    else if (k.rfind("val/", 0) == 0 && k.find("samples") == std::string::npos) val.push_back(ser);
  }
  const auto o = render::PlotOptions().width(900).height(540).xlabel("step");
  io::write_image((fs::path(run_dir) / "curves_loss.png").string(),
                  render::plot_series(loss, render::PlotOptions(o).title("training losses (log scale)").log_y(true)));
  if (!val.empty())
    io::write_image((fs::path(run_dir) / "curves_val.png").string(),
                    render::plot_series(val, render::PlotOptions(o).title("validation (mpjpe, pa_mpjpe in mm; pck in [0, 1])")));
}
}  // namespace


void Trainer::save_checkpoint(const std::string& extra_name) {
  State& s = *s_;
  if (!s.writer) return;
  json state;
  state["phase"] = s.phase;
  state["step"] = s.step;
  state["best"] = std::isfinite(s.best) ? json(s.best) : json(nullptr);
  state["best_key"] = s.best_key;
  {
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    state["rng_cpu"] = hex_encode(gen.get_state());
  }
  if (s.device.type() != c10::kCPU) {  // e.g. CUDA: dropout draws from the device's generator
    auto gen = at::globalContext().defaultGenerator(s.device);
    std::lock_guard<std::mutex> lock(gen.mutex());
    state["rng_device"] = hex_encode(gen.get_state());
    state["rng_device_type"] = s.device.str();
  }
  state["config"] = config_to_yaml(s.config);
  // What the network learnt from (nets::TrainingRecord): capture warns with it on a real video.
  bool synthetic_only = !s.config.train_sets.empty();
  for (const auto& e : s.config.train_sets) synthetic_only = synthetic_only && body::is_synthetic_data(e.path);
  state["trained_on"] = {{"body_model", s.config.body_model},
                         {"body_model_hash", s.smpl ? s.smpl->hash() : std::string()},
                         {"synthetic_renders_only", synthetic_only}};
  nets::CheckpointMeta meta;
  meta.epoch = s.step / s.spe;
  meta.step = s.step;
  meta.extra_json = state.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  const fs::path dir = fs::path(s.config.run_dir) / "checkpoints";
  const std::string latest = (dir / "latest.pt").string();
  nets::save_checkpoint(latest, *s.hmr, s.disc.get(), s.opt_g.get(), s.opt_d.get(), meta);
  if (extra_name.empty()) return;
  // Weights only: a ResNet-18 run's full checkpoint is ~4x its weights (Adam's two moments per
  // parameter and the discriminators'), and only latest.pt is ever resumed from.
  nets::save_checkpoint((dir / extra_name).string(), *s.hmr, s.disc.get(), nullptr, nullptr, meta);
  if (extra_name.rfind("step_", 0) == 0 && s.config.keep_checkpoints > 0) prune_step_checkpoints(dir, s.config.keep_checkpoints);
}

TrainSummary Trainer::fit() {
  setup();
  State& s = *s_;
  const TrainConfig& c = s.config;
  TrainSummary sum;
  sum.run_dir = c.run_dir;
  if (!s.val_sets.empty() && s.writer) {
    // What always predicting the regressor's starting point Θ̄ scores: the baseline to beat.
    s.baseline = validate_theta(s.hmr->regressor->mean_theta.detach());
    sum.baseline_val = s.baseline;
    if (s.step == 0) {
      Metrics b;
      for (const auto& [k, v] : s.baseline) b["baseline/" + k.substr(4)] = v;
      summaries(b);
    }
  }
  const auto t_run = std::chrono::steady_clock::now();
  int64_t kill_after_step = 0;
  if (const char* k = std::getenv("SMPLCAP_TEST_KILL_AFTER_STEP")) kill_after_step = std::strtoll(k, nullptr, 10);
  int64_t images = 0, last_logged_step = s.step;
  double window_s = 0;
  const auto validate_and_keep_best = [&]() {
    if (!s.writer) return;  // rank 0 validates; the others go on to the next all-reduce and wait there
    Metrics v = validate();
    if (v.empty()) return;
    sum.last_val = v;
    summaries(v);
    const std::string key = v.count("val/mpjpe") ? "val/mpjpe" : "val/pck";
    const double val = v.at(key), sign = key == "val/mpjpe" ? 1.0 : -1.0;
    log_info("validation at step ", s.step, ":", v.count("val/mpjpe") ? str(" MPJPE ", v["val/mpjpe"], " mm, PA-MPJPE ", v["val/pa_mpjpe"], " mm") : "",
             v.count("val/pck") ? str(" PCK@0.5 ", v["val/pck"]) : "");
    if (!std::isfinite(s.best) || s.best_key != key || sign * val < sign * s.best) {
      s.best = val;
      s.best_key = key;
      save_checkpoint("best.pt");
    }
  };
  while (s.step < s.total_steps) {
    const int64_t epoch = s.step / s.spe;
    // Adam → SGD at the configured epoch; the step/epoch counters and learning rates carry on.
    if (s.phase == "adam" && epoch >= c.epochs_adam) {
      s.phase = "sgd";
      s.opt_g = make_optimizer("sgd", s.hmr->parameters(), c.lr_generator, c);
      s.opt_d = make_optimizer("sgd", s.disc->parameters(), c.lr_discriminator, c);
      log_info("train: epoch ", epoch, ": switching from Adam to SGD (momentum ", c.sgd_momentum, ")");
    }
    const auto t0 = std::chrono::steady_clock::now();
    data::Batch batch = s.loader->next();
    Metrics m = train_step(batch);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++s.step;
    // Crash tests (tests/train/crash_test.cpp): SMPLCAP_TEST_KILL_AFTER_STEP=N makes the process
    // SIGKILL itself after step N's update, before its log line and checkpoint: a kill at a point the
    // test chooses, not one that depends on timing.
    if (kill_after_step > 0 && s.step == kill_after_step) ::raise(SIGKILL);
    images += c.batch_size;
    window_s += dt;
    m["images_per_s"] = static_cast<double>(c.batch_size) / std::max(dt, 1e-9);
    m["step_s"] = dt;
    sum.last_train = m;
    summaries(m);
    const bool epoch_end = s.step % s.spe == 0;
    if (s.step % c.log_every == 0 || epoch_end || s.step == s.total_steps) {
      const auto now = std::chrono::steady_clock::now();
      const double elapsed = std::chrono::duration<double>(now - t_run).count();
      const double rate = static_cast<double>(images) / std::max(elapsed, 1e-9);
      const double eta = static_cast<double>(s.total_steps - s.step) * static_cast<double>(c.batch_size) / std::max(rate, 1e-9);
      const double win_rate = static_cast<double>((s.step - last_logged_step) * c.batch_size) / std::max(window_s, 1e-9);
      if (s.writer)
        log_info("epoch ", s.step / s.spe + (epoch_end ? 0 : 1), "/", c.epochs(), " step ", s.step, "/", s.total_steps,
               " [", s.phase, "] loss ", m["loss/total"], " | ", static_cast<int64_t>(win_rate * 10) / 10.0,
               " img/s | ETA ", format_duration(eta));
      last_logged_step = s.step;
      window_s = 0;
      if (s.writer) write_curves(s, c.run_dir);
    }
    bool saved = false;
    if ((c.validate_every > 0 && s.step % c.validate_every == 0) || (c.validate_every == 0 && epoch_end))
      validate_and_keep_best();
    if (c.checkpoint_every > 0 && s.step % c.checkpoint_every == 0) {
      save_checkpoint(str("step_", s.step, ".pt"));
      saved = true;
    }
    if ((epoch_end || s.step == s.total_steps) && !saved) save_checkpoint();
    if (c.stop_after > 0 && s.step >= c.stop_after && s.step < s.total_steps) {
      log_info("train: stopping at step ", s.step, " (run.stop_after)");
      break;
    }
  }
  const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_run).count();
  if (s.writer) write_curves(s, c.run_dir);
  sum.steps = s.step;
  sum.epoch = s.step / s.spe;
  sum.finished = s.step >= s.total_steps;
  sum.images_per_s = static_cast<double>(images) / std::max(run_s, 1e-9);
  return sum;
}

TrainSummary train(const TrainConfig& config) { return Trainer(config).fit(); }

Metrics evaluate(const std::string& checkpoint, const TrainConfig& config) {
  SMPLCAP_CHECK(fs::is_regular_file(checkpoint), ConfigError, "--checkpoint ", checkpoint, ": no such file");
  const nets::CheckpointInfo info = nets::read_checkpoint_info(checkpoint);
  nets::Hmr hmr(info.hmr);
  nets::load_checkpoint(checkpoint, *hmr);
  const c10::Device device(config.device);
  hmr->to(device);
  hmr->eval();
  set_num_threads(config.threads);
  const auto& entries = config.val_sets.empty() ? config.train_sets : config.val_sets;
  const char* key = config.val_sets.empty() ? "data.train" : "data.val";
  SMPLCAP_CHECK(!entries.empty(), ConfigError, "evaluate: the config has neither data.val nor data.train");
  std::vector<data::Annotations> sets;
  for (size_t i = 0; i < entries.size(); ++i) sets.push_back(read_set(entries[i], str(key, "[", i, "]"), config.skip_bad));
  TrainConfig c = config;
  c.input_size = info.hmr.input_size();
  const body::SMPL smpl = make_body(config.body_model, device);
  torch::NoGradGuard ng;
  return run_validation(sets, c, smpl, device, [&](const at::Tensor& images) { return hmr->forward(images); });
}

}  // namespace smplcap::train
