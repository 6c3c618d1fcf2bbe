// SPDX-License-Identifier: BSD-3-Clause
// A training run's folder bookkeeping (train/run_folder.h).
#include "train/run_folder.h"

#include <torch/types.h>

#include <algorithm>
#include <fstream>
#include <utility>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/nets/checkpoint.h"

namespace smplcap::train::detail {

namespace fs = std::filesystem;
using nlohmann::json;

std::string hex_encode(const at::Tensor& bytes) {
  auto t = bytes.contiguous().to(torch::kUInt8);
  const auto* p = t.data_ptr<uint8_t>();
  static const char* digits = "0123456789abcdef";
  std::string out(static_cast<size_t>(t.numel()) * 2, '0');
  for (int64_t i = 0; i < t.numel(); ++i) {
    out[static_cast<size_t>(2 * i)] = digits[p[i] >> 4];
    out[static_cast<size_t>(2 * i + 1)] = digits[p[i] & 15];
  }
  return out;
}

at::Tensor hex_decode(const std::string& s) {
  auto t = torch::empty({static_cast<int64_t>(s.size() / 2)}, torch::kUInt8);
  auto* p = t.data_ptr<uint8_t>();
  const auto v = [](char c) { return static_cast<uint8_t>(c <= '9' ? c - '0' : c - 'a' + 10); };
  for (size_t i = 0; i + 1 < s.size(); i += 2) p[i / 2] = static_cast<uint8_t>(v(s[i]) << 4 | v(s[i + 1]));
  return t;
}

json read_trainer_state(const std::string& ckpt, const TrainConfig& c) {
  const nets::CheckpointInfo info = nets::read_checkpoint_info(ckpt);
  SMPLCAP_CHECK(info.hmr.depth() == c.depth && info.hmr.input_size() == c.input_size &&
                    info.hmr.iterations() == c.iterations,
                ConfigError, ckpt, ": holds a ResNet-", info.hmr.depth(), " at ", info.hmr.input_size(),
                " px; config.yaml asks for ResNet-", c.depth, " at ", c.input_size, " px");
  json state;
  try {
    state = json::parse(info.meta.extra_json);
  } catch (const json::exception& e) {
    throw FormatError(str(ckpt, ": trainer state is not valid JSON: ", e.what()));
  }
  SMPLCAP_CHECK(state.contains("phase") && state.contains("step"), FormatError, ckpt,
                ": not a trainer checkpoint (no phase/step in its metadata)");
  return state;
}

void trim_log(const std::string& log_path, int64_t step, std::map<std::string, render::Series>& history) {
  std::ifstream in(log_path);
  std::string line, kept;
  while (std::getline(in, line)) {
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception&) {
      continue;
    }
    if (!j.is_object() || !j.contains("step") || !j["step"].is_number() || j["step"].get<double>() > double(step)) continue;
    kept += line + "\n";
    for (const auto& [k, v] : j.items())
      if (v.is_number() && k != "step" && k != "epoch") {
        auto& ser = history[k];
        ser.label = k;
        ser.x.push_back(j["step"].get<double>());
        ser.y.push_back(v.get<double>());
      }
  }
  write_file_atomically(log_path, kept);
}

void prune_step_checkpoints(const fs::path& dir, int64_t keep) {
  std::vector<std::pair<int64_t, fs::path>> steps;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= 8 || name.rfind("step_", 0) != 0 || e.path().extension() != ".pt") continue;
    const std::string digits = name.substr(5, name.size() - 8);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    steps.emplace_back(std::stoll(digits), e.path());
  }
  std::sort(steps.begin(), steps.end());
  for (size_t i = 0; i + static_cast<size_t>(keep) < steps.size(); ++i) fs::remove(steps[i].second);
}

}  // namespace smplcap::train::detail
