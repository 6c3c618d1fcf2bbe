// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// NumPy `.npy` / `.npz` reading and writing (format versions 1.0, 2.0 and 3.0).
///
/// Numeric arrays become CPU tensors of the matching dtype (`<u4`/`<u8` become int64, `<u2` int32
/// since torch 1.13 has no unsigned types beyond uint8); string arrays (`<U..`, `|S..`) become a
/// flat list in C order. Object arrays (`|O`) would need pickle and are refused.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace smplcap::io {

/// One array read from a `.npy` file or `.npz` entry.
struct NpyArray {
  /// The numpy dtype string as written in the header (e.g. "<f8", "<U13", "|b1").
  std::string descr;
  /// The array's shape (empty for a 0-d array).
  std::vector<int64_t> shape;
  /// Numeric data, C-contiguous CPU tensor of `shape`; undefined for string arrays.
  at::Tensor tensor;
  /// String data in C order (numel(shape) items) when is_string(); UTF-8, trailing NULs removed.
  std::vector<std::string> strings;
  /// True for `<U..` / `|S..` arrays.
  bool is_string() const { return !tensor.defined(); }
};

/// Parses the bytes of one `.npy` file. `what` names the file (and key) in error messages.
/// FormatError on a bad magic, header, unsupported dtype (object arrays) or truncated data.
NpyArray parse_npy(const std::string& bytes, const std::string& what);

/// Serialises a tensor (any dtype numpy knows: bool, uint8, int8..int64, float16/32/64) as `.npy`
/// bytes, version 1.0, C order, little-endian. The tensor is moved to CPU and made contiguous.
std::string format_npy(const at::Tensor& tensor);

/// Serialises strings as a `<U{maxlen}` array of `shape` (numel(shape) must equal strings.size()).
/// Strings are UTF-8 and are stored as UTF-32 as numpy does.
std::string format_npy_strings(const std::vector<std::string>& strings, const std::vector<int64_t>& shape);

/// Serialises an NpyArray (numeric or string).
std::string format_npy(const NpyArray& array);

/// Reads a `.npy` file.
NpyArray read_npy(const std::string& path);
/// Writes a `.npy` file atomically.
void write_npy(const std::string& path, const at::Tensor& tensor);

/// Reads every entry of an `.npz` archive; keys are entry names without the `.npy` suffix.
/// IoError when the file is missing, FormatError naming the file and key on any bad entry.
std::map<std::string, NpyArray> read_npz(const std::string& path);

/// Writes an `.npz` archive atomically (like numpy.savez / savez_compressed when `compress`).
void write_npz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool compress = false);
/// Convenience overload for tensors only.
void write_npz(const std::string& path, const std::map<std::string, at::Tensor>& arrays, bool compress = false);

}  // namespace smplcap::io
