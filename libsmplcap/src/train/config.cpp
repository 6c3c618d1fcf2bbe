// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/train/config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <set>

#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/nets/checkpoint.h"

namespace smplcap::train {

namespace {

namespace fs = std::filesystem;

enum class Kind { Int, UInt, Double, Bool, String, Sets };

// One config key: how to read it from a YAML scalar and write it back.
struct Field {
  std::string key;
  Kind kind;
  std::function<void(TrainConfig&, const YAML::Node&, const std::string&)> set;
  std::function<YAML::Node(const TrainConfig&)> get;
};

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::Int: return "an integer";
    case Kind::UInt: return "a non-negative integer";
    case Kind::Double: return "a number";
    case Kind::Bool: return "true or false";
    case Kind::String: return "a string";
    case Kind::Sets: return "a list of datasets";
  }
  return "?";
}

template <typename T>
T scalar_as(const YAML::Node& n, const std::string& key, Kind kind) {
  SMPLCAP_CHECK(n.IsScalar(), ConfigError, "config key '", key, "': expected ", kind_name(kind), ", got a ",
                n.IsSequence() ? "list" : n.IsMap() ? "map" : "null value");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(str("config key '", key, "': expected ", kind_name(kind), ", got '", n.Scalar(), "'"));
  }
}

template <typename T>
Field make_field(const std::string& key, Kind kind, T& (*acc)(TrainConfig&)) {
  Field f;
  f.key = key;
  f.kind = kind;
  f.set = [acc, kind](TrainConfig& c, const YAML::Node& n, const std::string& k) { acc(c) = scalar_as<T>(n, k, kind); };
  f.get = [acc](const TrainConfig& c) { return YAML::Node(acc(const_cast<TrainConfig&>(c))); };
  return f;
}

std::vector<DatasetEntry> parse_sets(const YAML::Node& n, const std::string& key);
YAML::Node sets_to_yaml(const std::vector<DatasetEntry>& sets);

Field make_sets(const std::string& key, std::vector<DatasetEntry>& (*acc)(TrainConfig&)) {
  Field f;
  f.key = key;
  f.kind = Kind::Sets;
  f.set = [acc](TrainConfig& c, const YAML::Node& n, const std::string& k) { acc(c) = parse_sets(n, k); };
  f.get = [acc](const TrainConfig& c) { return sets_to_yaml(acc(const_cast<TrainConfig&>(c))); };
  return f;
}

#define SMPLCAP_FIELD(KEY, KIND, TYPE, MEMBER) \
  make_field<TYPE>(KEY, Kind::KIND, +[](TrainConfig& c) -> TYPE& { return c.MEMBER; })

const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      SMPLCAP_FIELD("run.dir", String, std::string, run_dir),
      SMPLCAP_FIELD("run.device", String, std::string, device),
      SMPLCAP_FIELD("run.threads", Int, int, threads),
      SMPLCAP_FIELD("run.seed", UInt, uint64_t, seed),
      SMPLCAP_FIELD("run.log_every", Int, int64_t, log_every),
      SMPLCAP_FIELD("run.checkpoint_every", Int, int64_t, checkpoint_every),
      SMPLCAP_FIELD("run.keep_checkpoints", Int, int64_t, keep_checkpoints),
      SMPLCAP_FIELD("run.validate_every", Int, int64_t, validate_every),
      SMPLCAP_FIELD("run.stop_after", Int, int64_t, stop_after),
      SMPLCAP_FIELD("model.depth", Int, int64_t, depth),
      SMPLCAP_FIELD("model.input_size", Int, int64_t, input_size),
      SMPLCAP_FIELD("model.iterations", Int, int64_t, iterations),
      SMPLCAP_FIELD("model.encoder_weights", String, std::string, encoder_weights),
      SMPLCAP_FIELD("model.mean_params", String, std::string, mean_params),
      SMPLCAP_FIELD("model.body_model", String, std::string, body_model),
      SMPLCAP_FIELD("model.init_checkpoint", String, std::string, init_checkpoint),
      SMPLCAP_FIELD("model.disc_sigmoid", Bool, bool, disc_sigmoid),
      SMPLCAP_FIELD("model.dropout", Double, double, dropout),
      SMPLCAP_FIELD("model.freeze_bn", Bool, bool, freeze_bn),
      make_sets("data.train", +[](TrainConfig& c) -> std::vector<DatasetEntry>& { return c.train_sets; }),
      make_sets("data.mocap", +[](TrainConfig& c) -> std::vector<DatasetEntry>& { return c.mocap_sets; }),
      make_sets("data.val", +[](TrainConfig& c) -> std::vector<DatasetEntry>& { return c.val_sets; }),
      SMPLCAP_FIELD("data.batch_size", Int, int64_t, batch_size),
      SMPLCAP_FIELD("data.mocap_factor", Int, int64_t, mocap_factor),
      SMPLCAP_FIELD("data.num_workers", Int, int64_t, num_workers),
      SMPLCAP_FIELD("data.augment", Bool, bool, augment),
      SMPLCAP_FIELD("data.imagenet_normalize", Bool, bool, imagenet_normalize),
      SMPLCAP_FIELD("data.val_max_samples", Int, int64_t, val_max_samples),
      SMPLCAP_FIELD("data.skip_bad", Bool, bool, skip_bad),
      SMPLCAP_FIELD("optim.epochs_adam", Int, int64_t, epochs_adam),
      SMPLCAP_FIELD("optim.epochs_sgd", Int, int64_t, epochs_sgd),
      SMPLCAP_FIELD("optim.steps_per_epoch", Int, int64_t, steps_per_epoch),
      SMPLCAP_FIELD("optim.lr_generator", Double, double, lr_generator),
      SMPLCAP_FIELD("optim.lr_discriminator", Double, double, lr_discriminator),
      SMPLCAP_FIELD("optim.weight_decay", Double, double, weight_decay),
      SMPLCAP_FIELD("optim.sgd_momentum", Double, double, sgd_momentum),
      SMPLCAP_FIELD("optim.clip_grad_norm", Double, double, clip_grad_norm),
      SMPLCAP_FIELD("loss.reproject", Double, double, weights.reproject),
      SMPLCAP_FIELD("loss.three_d", Double, double, weights.three_d),
      SMPLCAP_FIELD("loss.adversarial", Double, double, weights.adversarial),
      SMPLCAP_FIELD("loss.height", Double, double, weights.height),
      SMPLCAP_FIELD("dist.world_size", Int, int64_t, world_size),
      SMPLCAP_FIELD("dist.rank", Int, int64_t, rank),
      SMPLCAP_FIELD("dist.master_addr", String, std::string, master_addr),
      SMPLCAP_FIELD("dist.master_port", Int, int64_t, master_port),
  };
  return f;
}
#undef SMPLCAP_FIELD

const Field* find_field(const std::string& key) {
  for (const auto& f : fields())
    if (f.key == key) return &f;
  return nullptr;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

/// The candidates closest to `key`: in its own section, a key its last part begins (a truncated
/// key: `optim.epoc` → `optim.epochs_adam`, `optim.epochs_sgd`) or the closest last part; in
/// another section the closest last part (a key put in the wrong section) or full key.
std::vector<std::string> nearest(const std::string& key, const std::vector<std::string>& candidates) {
  const auto section = [](const std::string& s) { return s.rfind('.') == std::string::npos ? std::string() : s.substr(0, s.rfind('.')); };
  const auto last = [](const std::string& s) { return s.substr(s.rfind('.') == std::string::npos ? 0 : s.rfind('.') + 1); };
  const std::string ks = section(key), kl = last(key);
  std::vector<std::pair<size_t, std::string>> scored;
  for (const auto& c : candidates) {
    const std::string cl = last(c);
    size_t d;
    if (section(c) == ks && !kl.empty() && cl.compare(0, kl.size(), kl) == 0) {
      d = 0;  // a prefix of a key of the same section
    } else {
      d = std::min(edit_distance(key, c), edit_distance(kl, cl) + 1) * 2 + (section(c) == ks ? 0 : 1);
    }
    scored.emplace_back(d, c);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (const auto& [d, c] : scored)
    if (out.size() < 3 && (out.empty() || d == scored.front().first)) out.push_back(c);
  return out;
}

[[noreturn]] void unknown_key(const std::string& key, const std::vector<std::string>& candidates) {
  const auto near = nearest(key, candidates);
  std::string list;
  for (size_t i = 0; i < near.size(); ++i) list += str(i == 0 ? "" : i + 1 == near.size() ? "' or '" : "', '", near[i]);
  throw ConfigError(str("unknown config key '", key, "' (did you mean '", list, "'?)"));
}

std::vector<DatasetEntry> parse_sets(const YAML::Node& n, const std::string& key) {
  std::vector<DatasetEntry> out;
  if (!n || n.IsNull()) return out;
  SMPLCAP_CHECK(n.IsSequence(), ConfigError, "config key '", key,
                "': expected a list of datasets ({path: ..., format: ..., weight: ...}), got a ",
                n.IsMap() ? "map" : "scalar");
  static const std::vector<std::string> entry_keys = {"path", "format", "weight", "image_root"};
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string k = str(key, "[", i, "]");
    DatasetEntry e;
    const YAML::Node item = n[i];
    if (item.IsScalar()) {
      e.path = item.Scalar();
    } else {
      SMPLCAP_CHECK(item.IsMap(), ConfigError, "config key '", k, "': expected a path or {path: ...}");
      for (const auto& kv : item) {
        SMPLCAP_CHECK(kv.first.IsScalar(), ConfigError, "config key '", k, "': a key of the entry is not a plain name");
        const std::string name = kv.first.Scalar();
        const std::string sub = k + "." + name;
        if (name == "path") e.path = scalar_as<std::string>(kv.second, sub, Kind::String);
        else if (name == "format") e.format = scalar_as<std::string>(kv.second, sub, Kind::String);
        else if (name == "weight") e.weight = scalar_as<double>(kv.second, sub, Kind::Double);
        else if (name == "image_root") e.image_root = scalar_as<std::string>(kv.second, sub, Kind::String);
        else throw ConfigError(str("unknown config key '", sub, "' (did you mean '", k, ".", nearest(name, entry_keys).front(), "'?)"));
      }
    }
    SMPLCAP_CHECK(!e.path.empty(), ConfigError, "config key '", k, ".path': missing (the dataset's annotation file or root)");
    SMPLCAP_CHECK(e.weight >= 0, ConfigError, "config key '", k, ".weight': must be >= 0, got ", e.weight);
    out.push_back(e);
  }
  return out;
}

YAML::Node sets_to_yaml(const std::vector<DatasetEntry>& sets) {
  YAML::Node seq(YAML::NodeType::Sequence);
  for (const auto& e : sets) {
    YAML::Node m;
    m["path"] = e.path;
    m["format"] = e.format;
    m["weight"] = e.weight;
    m["image_root"] = e.image_root;
    seq.push_back(m);
  }
  return seq;
}

// Walks the YAML map, setting every leaf that names a field.
void apply_node(TrainConfig& c, const YAML::Node& node, const std::string& prefix, std::set<std::string>& seen) {
  std::vector<std::string> all = config_keys();
  for (const auto& kv : node) {
    SMPLCAP_CHECK(kv.first.IsScalar(), ConfigError, "config: a key under '", prefix, "' is not a plain name");
    const std::string key = prefix.empty() ? kv.first.Scalar() : prefix + "." + kv.first.Scalar();
    if (const Field* f = find_field(key)) {
      f->set(c, kv.second, key);
      seen.insert(key);
      continue;
    }
    bool is_section = false;
    for (const auto& k : all)
      if (k.rfind(key + ".", 0) == 0) is_section = true;
    if (!is_section) unknown_key(key, all);
    if (kv.second.IsNull()) continue;
    SMPLCAP_CHECK(kv.second.IsMap(), ConfigError, "config key '", key, "': expected a section (a map of keys)");
    apply_node(c, kv.second, key, seen);
  }
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    const size_t p = s.find(sep, start);
    parts.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return parts;
}

bool is_index(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
}

void set_path(YAML::Node node, const std::vector<std::string>& parts, size_t i, const YAML::Node& value,
              const std::string& full) {
  const std::string& p = parts[i];
  const bool last = i + 1 == parts.size();
  if (node.IsSequence()) {
    SMPLCAP_CHECK(is_index(p), ConfigError, "--set ", full, ": '", p, "' must be a list index");
    const size_t idx = std::stoul(p);
    SMPLCAP_CHECK(idx <= node.size(), ConfigError, "--set ", full, ": index ", idx, " past the list's end (",
                  node.size(), " items)");
    if (idx == node.size()) node.push_back(YAML::Node(YAML::NodeType::Map));
    if (last) node[idx] = value;
    else set_path(node[idx], parts, i + 1, value, full);
    return;
  }
  if (last) {
    node[p] = value;
    return;
  }
  YAML::Node child = node[p];
  if (!child || child.IsNull()) {
    node[p] = YAML::Node(YAML::NodeType::Map);
    child = node[p];
  }
  set_path(child, parts, i + 1, value, full);
}

void validate(const TrainConfig& c) {
  const auto positive = [](int64_t v, const char* key) {
    SMPLCAP_CHECK(v > 0, ConfigError, "config key '", key, "': must be > 0, got ", v);
  };
  const auto non_negative = [](double v, const char* key) {
    SMPLCAP_CHECK(v >= 0 && std::isfinite(v), ConfigError, "config key '", key, "': must be a finite number >= 0, got ", v);
  };
  SMPLCAP_CHECK(c.depth == 18 || c.depth == 34 || c.depth == 50, ConfigError,
                "config key 'model.depth': must be 18, 34 or 50, got ", c.depth);
  SMPLCAP_CHECK(c.input_size >= 32, ConfigError, "config key 'model.input_size': must be >= 32, got ", c.input_size);
  positive(c.iterations, "model.iterations");
  SMPLCAP_CHECK(c.dropout >= 0 && c.dropout < 1, ConfigError, "config key 'model.dropout': must be in [0, 1), got ", c.dropout);
  SMPLCAP_CHECK(c.master_port > 0 && c.master_port < 65536, ConfigError, "config key 'dist.master_port': must be in [1, 65535], got ", c.master_port);
  positive(c.batch_size, "data.batch_size");
  // An upper bound well above any real batch (the images of one step are allocated at once): a
  // typo like 2000000000 is named here instead of failing in the allocator after run.dir is made.
  constexpr int64_t kMaxBatchSize = 65536;
  SMPLCAP_CHECK(c.batch_size <= kMaxBatchSize, ConfigError, "config key 'data.batch_size': must be <= ", kMaxBatchSize,
                " (the images of one training step), got ", c.batch_size);
  non_negative(static_cast<double>(c.mocap_factor), "data.mocap_factor");
  non_negative(static_cast<double>(c.num_workers), "data.num_workers");
  non_negative(static_cast<double>(c.val_max_samples), "data.val_max_samples");
  non_negative(static_cast<double>(c.epochs_adam), "optim.epochs_adam");
  non_negative(static_cast<double>(c.epochs_sgd), "optim.epochs_sgd");
  SMPLCAP_CHECK(c.epochs() > 0, ConfigError, "config keys 'optim.epochs_adam' + 'optim.epochs_sgd': must be > 0");
  non_negative(static_cast<double>(c.steps_per_epoch), "optim.steps_per_epoch");
  SMPLCAP_CHECK(c.lr_generator > 0 && std::isfinite(c.lr_generator), ConfigError,
                "config key 'optim.lr_generator': must be a finite number > 0, got ", c.lr_generator);
  SMPLCAP_CHECK(c.lr_discriminator > 0 && std::isfinite(c.lr_discriminator), ConfigError,
                "config key 'optim.lr_discriminator': must be a finite number > 0, got ", c.lr_discriminator);
  non_negative(c.weight_decay, "optim.weight_decay");
  non_negative(c.clip_grad_norm, "optim.clip_grad_norm");
  SMPLCAP_CHECK(c.sgd_momentum >= 0 && c.sgd_momentum < 1, ConfigError,
                "config key 'optim.sgd_momentum': must be in [0, 1), got ", c.sgd_momentum);
  non_negative(c.weights.reproject, "loss.reproject");
  non_negative(c.weights.three_d, "loss.three_d");
  non_negative(c.weights.adversarial, "loss.adversarial");
  non_negative(c.weights.height, "loss.height");
  positive(c.log_every, "run.log_every");
  non_negative(static_cast<double>(c.checkpoint_every), "run.checkpoint_every");
  non_negative(static_cast<double>(c.keep_checkpoints), "run.keep_checkpoints");
  non_negative(static_cast<double>(c.validate_every), "run.validate_every");
  non_negative(static_cast<double>(c.stop_after), "run.stop_after");
  positive(c.world_size, "dist.world_size");
  SMPLCAP_CHECK(c.rank >= 0 && c.rank < c.world_size, ConfigError, "config key 'dist.rank': must be in [0, ",
                c.world_size, "), got ", c.rank);
  SMPLCAP_CHECK(c.batch_size % c.world_size == 0, ConfigError, "config key 'data.batch_size': ", c.batch_size,
                " is not divisible by dist.world_size = ", c.world_size);
  SMPLCAP_CHECK(!c.run_dir.empty(), ConfigError, "config key 'run.dir': must not be empty");
  try {
    (void)c10::Device(c.device);
  } catch (const std::exception&) {
    throw ConfigError(str("config key 'run.device': not a device name: '", c.device, "' (cpu, cuda, cuda:0, ...)"));
  }
}

}  // namespace

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const auto& f : fields()) keys.push_back(f.key);
  return keys;
}

TrainConfig parse_config(const std::string& text, const std::vector<std::string>& overrides, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(str(source, ": not valid YAML: ", e.what()));
  }
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  SMPLCAP_CHECK(root.IsMap(), ConfigError, source, ": expected a map of sections (run, model, data, optim, loss, dist)");
  for (const auto& o : overrides) {
    const size_t eq = o.find('=');
    SMPLCAP_CHECK(eq != std::string::npos && eq > 0, ConfigError, "--set '", o, "': expected key=value");
    const std::string key = o.substr(0, eq);
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError(str("--set ", key, ": value is not valid YAML: ", e.what()));
    }
    const auto parts = split(key, '.');
    // Reject unknown override keys early (with a suggestion); list items may go deeper.
    std::string head;
    for (size_t i = 0; i < parts.size() && !find_field(head); ++i) head += (i ? "." : "") + parts[i];
    if (!find_field(head)) unknown_key(key, config_keys());
    set_path(root, parts, 0, value, key);
  }
  TrainConfig c;
  std::set<std::string> seen;
  try {
    apply_node(c, root, "", seen);
  } catch (const ConfigError& e) {
    throw ConfigError(str(source, ": ", e.what()));
  } catch (const YAML::Exception& e) {  // a node of a shape no field check foresaw
    throw ConfigError(str(source, ": not a valid config: ", e.what()));
  }
  try {
    validate(c);
  } catch (const ConfigError& e) {
    throw ConfigError(str(source, ": ", e.what()));
  }
  return c;
}

TrainConfig load_config(const std::string& path, const std::vector<std::string>& overrides) {
  SMPLCAP_CHECK(fs::is_regular_file(path), IoError, path, ": config file not found");
  return parse_config(read_file(path), overrides, path);
}

std::string config_to_yaml(const TrainConfig& c) {
  YAML::Node root;
  for (const auto& f : fields()) {
    const auto parts = split(f.key, '.');
    root[parts[0]][parts[1]] = f.get(c);
  }
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  return std::string("# smplcap training config (resolved)\n") + out.c_str() + "\n";
}

void check_config(const TrainConfig& c) {
  SMPLCAP_CHECK(!c.train_sets.empty(), ConfigError, "config key 'data.train': no training dataset given");
  const auto check_sets = [](const std::vector<DatasetEntry>& sets, const char* key) {
    for (size_t i = 0; i < sets.size(); ++i) {
      SMPLCAP_CHECK(fs::exists(sets[i].path), ConfigError, "config key '", key, "[", i, "].path': ", sets[i].path,
                    ": no such file or folder");
      SMPLCAP_CHECK(sets[i].image_root.empty() || fs::is_directory(sets[i].image_root), ConfigError, "config key '",
                    key, "[", i, "].image_root': ", sets[i].image_root, ": no such folder");
    }
  };
  check_sets(c.train_sets, "data.train");
  check_sets(c.mocap_sets, "data.mocap");
  check_sets(c.val_sets, "data.val");
  if (!body::is_synthetic_model_name(c.body_model))
    SMPLCAP_CHECK(fs::is_regular_file(c.body_model), ConfigError, "config key 'model.body_model': ", c.body_model,
                  ": no such file");
  if (!c.encoder_weights.empty())
    SMPLCAP_CHECK(fs::is_regular_file(c.encoder_weights), ConfigError, "config key 'model.encoder_weights': ",
                  c.encoder_weights, ": no such file");
  if (!c.mean_params.empty())
    SMPLCAP_CHECK(fs::is_regular_file(c.mean_params), ConfigError, "config key 'model.mean_params': ", c.mean_params,
                  ": no such file");
  if (!c.init_checkpoint.empty()) {
    nets::CheckpointInfo info;
    try {
      info = nets::read_checkpoint_info(c.init_checkpoint);
    } catch (const Error& e) {
      throw ConfigError(str("config key 'model.init_checkpoint': ", e.what()));
    }
    SMPLCAP_CHECK(info.hmr.depth() == c.depth && info.hmr.input_size() == c.input_size &&
                      info.hmr.iterations() == c.iterations,
                  ConfigError, "config key 'model.init_checkpoint': ", c.init_checkpoint, " holds a ResNet-",
                  info.hmr.depth(), " generator at ", info.hmr.input_size(), " px with ", info.hmr.iterations(),
                  " iterations; the config asks for ResNet-", c.depth, " at ", c.input_size, " px with ", c.iterations);
  }
}

}  // namespace smplcap::train
