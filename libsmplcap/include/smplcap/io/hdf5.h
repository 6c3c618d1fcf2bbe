// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// A small RAII wrapper over the HDF5 C API for datasets of numbers and strings.
///
/// Example:
/// \code
///   smplcap::io::H5File f("valid.h5");
///   at::Tensor center = f.read("center");             // [N, 2] float64
///   std::vector<std::string> names = f.read_strings("imgname");
///   smplcap::io::H5File::create_atomic("out.h5", [&](smplcap::io::H5File& out) {
///     out.write("results/pose", pose, /*gzip=*/4);
///   });
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <string>
#include <variant>
#include <vector>

namespace smplcap::io {

/// An attribute value: a string, a number, or a 1-D numeric array (as float64 or int64).
using H5Attribute = std::variant<std::string, int64_t, double, std::vector<double>, std::vector<int64_t>>;

/// An open HDF5 file. Not copyable; movable. All failures are thrown as IoError (the file cannot be
/// opened or written) or FormatError (missing dataset, wrong type), naming the file and dataset.
class H5File {
 public:
  enum class Mode { Read, Truncate };
  /// Opens `path` for reading (IoError when missing or not HDF5) or creates/truncates it.
  explicit H5File(const std::string& path, Mode mode = Mode::Read);
  ~H5File();
  H5File(H5File&& other) noexcept;
  H5File& operator=(H5File&& other) noexcept;
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;

  /// Creates `path` atomically: `fill` writes into a temporary file that is renamed onto `path` when
  /// it returns (and removed when it throws).
  static void create_atomic(const std::string& path, const std::function<void(H5File&)>& fill);

  const std::string& path() const { return path_; }
  /// Flushes and closes; further use throws. Called by the destructor.
  void close();

  /// True when a group or dataset exists at `path` ("a/b/c", leading '/' optional).
  bool has(const std::string& path) const;
  /// Names of the members of a group, sorted.
  std::vector<std::string> keys(const std::string& group = "/") const;
  /// True for a group, false for a dataset; FormatError when missing.
  bool is_group(const std::string& path) const;
  /// True when the dataset holds strings.
  bool is_string(const std::string& path) const;
  /// Dimensions of a dataset.
  std::vector<int64_t> shape(const std::string& path) const;

  /// Reads a numeric dataset of any rank. float32/float64/float16 → float32/float64, intN/uint8
  /// → matching torch dtype, uint16 → int32, uint32/uint64 → int64, bool enums → uint8. C order.
  at::Tensor read(const std::string& path) const;
  /// Reads a string dataset (fixed-length null- or space-padded, or variable-length), C order;
  /// also a numeric [N, L] array of character codes, 0-padded (pose-hg-train's MPII/H36M files).
  std::vector<std::string> read_strings(const std::string& path) const;

  /// Writes a tensor (moved to CPU, contiguous) as a dataset, creating intermediate groups;
  /// replaces an existing dataset. `gzip` 1..9 enables chunked deflate compression (0: none).
  void write(const std::string& path, const at::Tensor& tensor, int gzip = 0);
  /// Writes strings as a dataset of `shape` (default: 1-D of strings.size()): variable-length
  /// UTF-8, or with `fixed_length` > 0 fixed-length null-padded of max(fixed_length, longest)
  /// bytes (numpy 'S' arrays, as the dataset tools write them).
  void write_strings(const std::string& path, const std::vector<std::string>& strings,
                     std::vector<int64_t> shape = {}, size_t fixed_length = 0);

  /// Attribute names of a group or dataset.
  std::vector<std::string> attribute_names(const std::string& path = "/") const;
  bool has_attribute(const std::string& path, const std::string& name) const;
  /// Reads an attribute; scalars as int64/double/string, 1-D numeric as vectors.
  H5Attribute read_attribute(const std::string& path, const std::string& name) const;
  /// Writes (replaces) an attribute on a group or dataset.
  void write_attribute(const std::string& path, const std::string& name, const H5Attribute& value);

 private:
  std::string where(const std::string& path) const;
  std::string path_;
  int64_t id_ = -1;
  bool writable_ = false;
};

}  // namespace smplcap::io
