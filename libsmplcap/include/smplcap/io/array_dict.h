// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Model-file entry points: a flat dictionary of named arrays read from or written to `.pkl`
/// (official SMPL layout), `.npz` or `.h5`/`.hdf5`. No SMPL semantics here: the body module
/// interprets the keys.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <map>
#include <set>
#include <string>

namespace smplcap::io {

/// Options of write_array_dict.
struct ArrayDictWriteOptions {
  /// `.pkl`: keys written as chumpy `Ch` objects.
  TORCH_ARG(std::set<std::string>, chumpy_keys) = {"v_template", "shapedirs", "J", "weights", "posedirs"};
  /// `.pkl`: 2-D keys written as `scipy.sparse.csc csc_matrix` (float64).
  TORCH_ARG(std::set<std::string>, sparse_keys) = {"J_regressor", "cocoplus_regressor"};
  /// String entries added to the file (`.pkl`: str values; `.npz`: `<U` arrays; `.h5`: string datasets).
  using Strings = std::map<std::string, std::string>;
  TORCH_ARG(Strings, strings) = Strings{{"bs_style", "lbs"}, {"bs_type", "lrotmin"}};
  /// `.npz`: deflate entries; `.h5`: gzip level 4 on datasets.
  TORCH_ARG(bool, compress) = false;
};

/// Reads every numeric array of a model file, by extension:
/// - `.pkl`: the top-level dict (restricted unpickler); ndarrays as they are, chumpy objects unwrapped
///   to their `x`, scipy sparse matrices densified to float64 [rows, cols]; strings and other
///   non-numeric values skipped.
/// - `.npz`: every numeric entry (string arrays skipped).
/// - `.h5` / `.hdf5`: numeric datasets at the root.
/// Tensors are CPU, C-contiguous, in the file's dtype (uint32/uint64 → int64).
/// IoError naming the path when missing; FormatError for an unknown extension (listing the
/// supported ones) or bad content (naming the file and key).
std::map<std::string, at::Tensor> read_array_dict(const std::string& path);

/// Writes `arrays` to `path` atomically, by extension (see ArrayDictWriteOptions for `.pkl`).
void write_array_dict(const std::string& path, const std::map<std::string, at::Tensor>& arrays,
                      const ArrayDictWriteOptions& opts = {});

}  // namespace smplcap::io
