// SPDX-License-Identifier: BSD-3-Clause
// Internal: reading torch.save zip files (torchvision `.pth`) into a state dict.
#pragma once

#include <map>
#include <string>

#include <ATen/core/Tensor.h>

#include "smplcap/io/zip.h"

namespace smplcap::nets::detail {

/// Reads `<prefix>/data.pkl` of an open torch.save zip (an OrderedDict or dict of str → tensor)
/// with the restricted unpickler; storages come from `<prefix>/data/<key>`.
std::map<std::string, at::Tensor> read_pth(const io::ZipReader& zip, const std::string& path);

}  // namespace smplcap::nets::detail
