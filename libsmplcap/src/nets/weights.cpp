// SPDX-License-Identifier: BSD-3-Clause
// State dicts in and out of modules; torchvision `.pth` via the restricted unpickler.
#include "smplcap/nets/weights.h"

#include <torch/torch.h>

#include <filesystem>
#include <set>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/zip.h"
#include "nets/pth.h"

namespace smplcap::nets {

StateDict module_state_dict(const torch::nn::Module& module) {
  StateDict d;
  for (const auto& p : module.named_parameters(/*recurse=*/true)) d[p.key()] = p.value();
  for (const auto& b : module.named_buffers(/*recurse=*/true)) d[b.key()] = b.value();
  return d;
}

int64_t load_state_dict(torch::nn::Module& module, const StateDict& dict, bool strict,
                        const std::vector<std::string>& ignore_prefixes, const std::string& what) {
  auto ignored = [&](const std::string& k) {
    for (const auto& p : ignore_prefixes)
      if (k.rfind(p, 0) == 0) return true;
    return false;
  };
  auto own = module_state_dict(module);
  std::vector<std::string> missing, unexpected;
  for (const auto& [k, v] : dict)
    if (!ignored(k) && !own.count(k)) unexpected.push_back(k);
  for (const auto& [k, v] : own)
    if (!dict.count(k)) missing.push_back(k);
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (size_t i = 0; i < v.size() && i < 8; ++i) s += (i ? ", " : "") + v[i];
    if (v.size() > 8) s += str(", ... (", v.size(), " in all)");
    return s;
  };
  if (strict) {
    // num_batches_tracked is bookkeeping only; older state dicts lack it.
    std::vector<std::string> real_missing;
    for (const auto& k : missing)
      if (k.size() < 20 || k.compare(k.size() - 19, 19, "num_batches_tracked") != 0) real_missing.push_back(k);
    SMPLCAP_CHECK(real_missing.empty(), FormatError, what, ": missing keys: ", join(real_missing));
    SMPLCAP_CHECK(unexpected.empty(), FormatError, what, ": unexpected keys: ", join(unexpected));
  }
  torch::NoGradGuard guard;
  int64_t copied = 0;
  for (auto& [k, dst] : own) {
    auto it = dict.find(k);
    if (it == dict.end()) continue;
    const auto& src = it->second;
    SMPLCAP_CHECK(src.sizes() == dst.sizes(), FormatError, what, ": '", k, "' has shape ", src.sizes(),
                  ", the model expects ", dst.sizes());
    dst.copy_(src.to(dst.device(), dst.scalar_type()));
    ++copied;
  }
  return copied;
}

StateDict read_state_dict(const std::string& path) {
  const auto ext = file_extension(path);
  StateDict d;
  if (ext == ".npz") {
    for (auto& [k, a] : io::read_npz(path)) {
      SMPLCAP_CHECK(!a.is_string(), FormatError, path, ": '", k, "' is a string array, not a tensor");
      d[k] = a.tensor;
    }
    return d;
  }
  SMPLCAP_CHECK(std::filesystem::exists(path), IoError, "cannot open ", path, ": no such file");
  {
    // torch.save's zip format: <name>/data.pkl + <name>/data/N.
    io::ZipReader zip(path);
    for (const auto& n : zip.names()) {
      if (n.size() >= 9 && n.compare(n.size() - 9, 9, "/data.pkl") == 0) return detail::read_pth(zip, path);
    }
  }
  // Otherwise a torch::serialize archive written by save_state_dict().
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path);
  } catch (const c10::Error& e) {
    throw FormatError(str(path, ": not a state dict (.pth zip, .npz, or torch archive): ", e.what_without_backtrace()));
  }
  for (const auto& k : ar.keys()) {
    at::Tensor t;
    if (ar.try_read(k, t)) d[k] = t;
  }
  return d;
}

void save_state_dict(const std::string& path, const StateDict& dict) {
  if (file_extension(path) == ".npz") {
    std::map<std::string, at::Tensor> m(dict.begin(), dict.end());
    io::write_npz(path, m);
    return;
  }
  torch::serialize::OutputArchive ar;
  for (const auto& [k, v] : dict) ar.write(k, v.detach().cpu());
  write_atomically(path, [&](const std::string& tmp) { ar.save_to(tmp); });
}

}  // namespace smplcap::nets
