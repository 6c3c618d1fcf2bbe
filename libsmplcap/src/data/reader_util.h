// SPDX-License-Identifier: BSD-3-Clause
// Private helpers shared by the dataset readers and writers (not installed).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <vector>

#include "smplcap/data/annotations.h"

namespace smplcap::data::detail {

/// `path` itself when it is a file; otherwise the first of `candidates` (relative to the folder)
/// that exists. IoError listing what was tried.
std::string resolve_file(const std::string& path, const std::vector<std::string>& candidates, const char* what);

/// Fills center/scale from the keypoint box where the reader had none (scale == 0): centre of the
/// visible keypoints' box, scale = 1.2·max(w,h)/200 (SPIN); then applies ReaderOptions (image
/// checks, dropping bad samples, logging how many were skipped). Returns the final set.
Annotations finish(Annotations ann, const ReaderOptions& options);

/// Minimal HDF5 access through the C API: real datasets as float64, string datasets (fixed or
/// variable length, or float arrays of char codes as pose-hg-train's converter writes them).
class H5Reader {
 public:
  explicit H5Reader(const std::string& path);
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;
  bool has(const std::string& name) const;
  std::vector<std::string> keys() const;
  /// Dataset as a float64 tensor of its shape. FormatError naming the file and key.
  at::Tensor read(const std::string& name) const;
  std::vector<std::string> read_strings(const std::string& name) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int64_t file_ = -1;
};

/// Writes HDF5 datasets (contiguous, no filters) into a new file.
class H5Writer {
 public:
  explicit H5Writer(const std::string& path);
  ~H5Writer();
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;
  /// Any real/integer tensor, stored as float64.
  void write(const std::string& name, const at::Tensor& t);
  /// Fixed-length null-padded strings of the longest item's length (≥ min_len).
  void write_strings(const std::string& name, const std::vector<std::string>& s, size_t min_len = 1);
  void write_attribute(const std::string& name, const std::string& value);
  void close();

 private:
  std::string path_;
  int64_t file_ = -1;
};

}  // namespace smplcap::data::detail
