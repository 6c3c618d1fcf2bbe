// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// State dicts: reading torchvision `.pth` files (the zip format torch.save writes, whose
/// `data.pkl` holds an OrderedDict of tensors — read with the project's restricted unpickler, no
/// arbitrary code runs) and `.npz` files, and copying them into modules by name.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>

#include <map>
#include <string>
#include <vector>

namespace smplcap::nets {

using StateDict = std::map<std::string, at::Tensor>;

/// Reads a state dict from `.pth`/`.pt` (torch.save zip of an OrderedDict/dict of tensors),
/// `.npz` (one array per key) or a TorchScript archive written by save_state_dict().
/// IoError when the file is missing, FormatError when it holds something else.
StateDict read_state_dict(const std::string& path);

/// Writes `dict` as `.npz` (extension .npz) or as a torch::serialize archive (any other
/// extension), atomically.
void save_state_dict(const std::string& path, const StateDict& dict);

/// Parameters and buffers of `module` by their dotted names.
StateDict module_state_dict(const torch::nn::Module& module);

/// Copies `dict` into `module`'s parameters and buffers by name. Keys starting with one of
/// `ignore_prefixes` are skipped (torchvision's classifier: "fc."). With `strict`, a missing or
/// unexpected key is a FormatError; a shape mismatch always is. `what` names the source in
/// messages. Returns the number of tensors copied.
int64_t load_state_dict(torch::nn::Module& module, const StateDict& dict, bool strict = true,
                        const std::vector<std::string>& ignore_prefixes = {"fc."},
                        const std::string& what = "state dict");

}  // namespace smplcap::nets
