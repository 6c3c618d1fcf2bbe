// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/nets/checkpoint.h"

#include <torch/torch.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/nets/weights.h"
#include "io/json_number.h"

namespace smplcap::nets {

namespace {
const char* kMagic = "smplcap-hmr-checkpoint";

void write_dict(torch::serialize::OutputArchive& ar, const std::string& key, const StateDict& d) {
  torch::serialize::OutputArchive sub;
  for (const auto& [k, v] : d) sub.write(k, v.detach());
  ar.write(key, sub);
}

StateDict read_dict(torch::serialize::InputArchive& ar, const std::string& key, const std::string& path) {
  torch::serialize::InputArchive sub;
  SMPLCAP_CHECK(ar.try_read(key, sub), FormatError, path, ": checkpoint has no '", key, "' section");
  StateDict d;
  for (const auto& k : sub.keys()) {
    at::Tensor t;
    if (!sub.try_read(k, t)) continue;
    // NaN or infinite weights (a diverged run, a damaged file) would load and predict NaN.
    if (t.is_floating_point() && t.numel() > 0) {
      const at::Tensor bad = torch::isfinite(t).logical_not().reshape({-1});
      const int64_t nbad = bad.sum().item<int64_t>();
      if (nbad > 0) {
        const int64_t i = bad.nonzero()[0][0].item<int64_t>();
        throw FormatError(::smplcap::str(path, ": checkpoint '", key, "' parameter '", k, "' ", t.sizes(), " holds ", nbad,
                              " non-finite value", nbad == 1 ? "" : "s", " (first: ", t.reshape({-1})[i].item<double>(),
                              " at flat index ", i, "); expected finite weights (a diverged training run?)"));
      }
    }
    d[k] = t;
  }
  return d;
}

nlohmann::json disc_to_json(const DiscriminatorOptions& o) {
  return {{"num_joints", o.num_joints()}, {"num_betas", o.num_betas()}, {"joint_hidden", o.joint_hidden()},
          {"pose_hidden", o.pose_hidden()}, {"sigmoid", o.sigmoid()}};
}
}  // namespace

std::string hmr_options_to_json(const HmrOptions& o) {
  nlohmann::json j = {{"depth", o.depth()},
                      {"input_size", o.input_size()},
                      {"iterations", o.iterations()},
                      {"mean_params", o.mean_params()},
                      {"fused_inference", o.fused_inference()},
                      {"projection", camera::projection_name(o.projection())}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);  // paths may hold non-UTF-8 bytes
}

HmrOptions hmr_options_from_json(const std::string& text) {
  HmrOptions o;
  try {
    auto j = nlohmann::json::parse(text);
    for (const auto& [k, v] : j.items()) {
      if (k == "depth") o.depth(io::detail::json_integer(v, "depth"));
      else if (k == "input_size") o.input_size(io::detail::json_integer(v, "input_size"));
      else if (k == "iterations") o.iterations(io::detail::json_integer(v, "iterations"));
      else if (k == "mean_params") o.mean_params(v.get<std::string>());
      else if (k == "fused_inference") o.fused_inference(v.get<bool>());
      else if (k == "projection") {
        try {
          o.projection(camera::projection_from_name(v.get<std::string>(), "HMR options: projection"));
        } catch (const ConfigError& e) {
          throw FormatError(e.what());
        }
      } else {
        throw FormatError(str("HMR options: unknown key '", k, "'"));
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(str("HMR options: ", e.what()));
  }
  return o;
}

void save_checkpoint(const std::string& path, const HmrImpl& hmr, const DiscriminatorImpl* disc,
                     const torch::optim::Optimizer* opt_g, const torch::optim::Optimizer* opt_d,
                     const CheckpointMeta& meta) {
  torch::serialize::OutputArchive ar;
  ar.write("format", c10::IValue(std::string(kMagic)));
  ar.write("format_version", c10::IValue(kCheckpointVersion));
  ar.write("hmr_options", c10::IValue(hmr_options_to_json(hmr.options)));
  ar.write("epoch", c10::IValue(meta.epoch));
  ar.write("step", c10::IValue(meta.step));
  ar.write("extra", c10::IValue(meta.extra_json));
  write_dict(ar, "generator", module_state_dict(hmr));
  ar.write("mean_theta", hmr.regressor->mean_theta.detach());
  if (disc) {
    ar.write("discriminator_options", c10::IValue(disc_to_json(disc->options).dump()));
    write_dict(ar, "discriminator", module_state_dict(*disc));
  }
  if (opt_g) {
    torch::serialize::OutputArchive sub;
    opt_g->save(sub);
    ar.write("optimizer_g", sub);
  }
  if (opt_d) {
    torch::serialize::OutputArchive sub;
    opt_d->save(sub);
    ar.write("optimizer_d", sub);
  }
  write_atomically(path, [&](const std::string& tmp) { ar.save_to(tmp); });
}

namespace {
std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

struct Opened {
  torch::serialize::InputArchive ar;
  CheckpointInfo info;
};

void open_checkpoint(const std::string& path, Opened& o) {
  SMPLCAP_CHECK(std::filesystem::exists(path), IoError, "cannot open checkpoint ", path, ": no such file");
  SMPLCAP_CHECK(!std::filesystem::is_directory(path), IoError, path, ": is a folder, expected a checkpoint file (.pt)");
  try {
    o.ar.load_from(path);
  } catch (const c10::Error& e) {
    throw FormatError(str(path, ": not a smplcap checkpoint (", e.what_without_backtrace(), ")"));
  } catch (const std::exception& e) {  // TorchScript's own parser errors (a damaged code/ record)
    throw FormatError(str(path, ": not a smplcap checkpoint (", first_line(e.what()), ")"));
  }
  // The archive reads its records lazily: a damaged record surfaces as a c10::Error here.
  try {
    c10::IValue v;
    SMPLCAP_CHECK(o.ar.try_read("format", v) && v.isString() && v.toStringRef() == kMagic, FormatError, path,
                  ": not a smplcap checkpoint (no '", kMagic, "' marker)");
    SMPLCAP_CHECK(o.ar.try_read("format_version", v) && v.isInt(), FormatError, path, ": checkpoint has no format_version");
    o.info.version = v.toInt();
    SMPLCAP_CHECK(o.info.version == kCheckpointVersion, FormatError, path, ": checkpoint format version ",
                  o.info.version, ", this build reads version ", kCheckpointVersion);
    SMPLCAP_CHECK(o.ar.try_read("hmr_options", v) && v.isString(), FormatError, path, ": checkpoint has no hmr_options");
    o.info.hmr = hmr_options_from_json(v.toStringRef());
    if (o.ar.try_read("epoch", v) && v.isInt()) o.info.meta.epoch = v.toInt();
    if (o.ar.try_read("step", v) && v.isInt()) o.info.meta.step = v.toInt();
    if (o.ar.try_read("extra", v) && v.isString()) o.info.meta.extra_json = v.toStringRef();
    if (o.ar.try_read("discriminator_options", v) && v.isString()) {
      o.info.has_discriminator = true;
      try {
        auto j = nlohmann::json::parse(v.toStringRef());
        o.info.discriminator.num_joints(io::detail::json_integer(j.at("num_joints"), "num_joints"))
            .num_betas(io::detail::json_integer(j.at("num_betas"), "num_betas"))
            .joint_hidden(io::detail::json_integer(j.at("joint_hidden"), "joint_hidden"))
            .pose_hidden(io::detail::json_integer(j.at("pose_hidden"), "pose_hidden"))
            .sigmoid(j.at("sigmoid").get<bool>());
      } catch (const nlohmann::json::exception& e) {
        throw FormatError(str(path, ": checkpoint's discriminator_options: ", e.what(),
                              " (expected JSON with num_joints, num_betas, joint_hidden, pose_hidden, sigmoid)"));
      }
    }
    torch::serialize::InputArchive probe;
    o.info.has_optimizer_g = o.ar.try_read("optimizer_g", probe);
    o.info.has_optimizer_d = o.ar.try_read("optimizer_d", probe);
  } catch (const Error&) {
    throw;
  } catch (const c10::Error& e) {
    throw FormatError(str(path, ": damaged smplcap checkpoint (", e.what_without_backtrace(), ")"));
  } catch (const std::exception& e) {  // TorchScript's parser, on a damaged code/ record read lazily
    throw FormatError(str(path, ": damaged smplcap checkpoint (", first_line(e.what()), ")"));
  }
}
}  // namespace

CheckpointInfo read_checkpoint_info(const std::string& path) {
  Opened o;
  open_checkpoint(path, o);
  return o.info;
}

CheckpointInfo load_checkpoint(const std::string& path, HmrImpl& hmr, DiscriminatorImpl* disc,
                               torch::optim::Optimizer* opt_g, torch::optim::Optimizer* opt_d) {
  Opened o;
  open_checkpoint(path, o);
  load_state_dict(hmr, read_dict(o.ar, "generator", path), /*strict=*/true, {}, path + " [generator]");
  if (disc) {
    SMPLCAP_CHECK(o.info.has_discriminator, FormatError, path, ": checkpoint holds no discriminator");
    load_state_dict(*disc, read_dict(o.ar, "discriminator", path), true, {}, path + " [discriminator]");
  }
  auto load_opt = [&](torch::optim::Optimizer* opt, const char* key) {
    if (!opt) return;
    torch::serialize::InputArchive sub;
    SMPLCAP_CHECK(o.ar.try_read(key, sub), FormatError, path, ": checkpoint has no '", key, "' state");
    try {
      opt->load(sub);
    } catch (const c10::Error& e) {
      throw FormatError(str(path, ": optimiser state '", key, "' does not fit: ", e.what_without_backtrace()));
    }
  };
  load_opt(opt_g, "optimizer_g");
  load_opt(opt_d, "optimizer_d");
  return o.info;
}

TrainingRecord training_record(const CheckpointInfo& info) {
  TrainingRecord r;
  const auto j = nlohmann::json::parse(info.meta.extra_json, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("trained_on") || !j["trained_on"].is_object()) return r;
  const auto& t = j["trained_on"];
  r.known = true;
  if (t.contains("body_model") && t["body_model"].is_string()) r.body_model = t["body_model"].get<std::string>();
  if (t.contains("body_model_hash") && t["body_model_hash"].is_string())
    r.body_model_hash = t["body_model_hash"].get<std::string>();
  if (t.contains("synthetic_renders_only") && t["synthetic_renders_only"].is_boolean())
    r.synthetic_renders_only = t["synthetic_renders_only"].get<bool>();
  return r;
}

std::shared_ptr<HmrImpl> HmrImpl::load(const std::string& checkpoint_path) {
  auto info = read_checkpoint_info(checkpoint_path);
  auto opts = info.hmr;
  opts.encoder_weights("");
  opts.mean_params("");  // the mean comes from the checkpoint's buffer
  auto hmr = std::make_shared<HmrImpl>(opts);
  load_checkpoint(checkpoint_path, *hmr);
  hmr->options.mean_params(info.hmr.mean_params());
  hmr->trained_on = training_record(info);
  hmr->trained_on.checkpoint = checkpoint_path;
  return hmr;
}

}  // namespace smplcap::nets
