// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Minimal zip archive access over libzip, as needed for `.npz` files.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace smplcap::io {

/// Read-only view of a zip archive. Entries are read whole into memory.
class ZipReader {
 public:
  /// Opens `path`. IoError when the file cannot be opened, FormatError when it is not a zip.
  explicit ZipReader(const std::string& path);
  ~ZipReader();
  ZipReader(const ZipReader&) = delete;
  ZipReader& operator=(const ZipReader&) = delete;
  ZipReader(ZipReader&&) noexcept;
  ZipReader& operator=(ZipReader&&) noexcept;

  /// Entry names in archive order.
  std::vector<std::string> names() const;
  /// True when an entry called `name` exists.
  bool has(const std::string& name) const;
  /// The decompressed bytes of entry `name`; FormatError naming the file and the entry when it is
  /// missing or corrupt (bad CRC, truncated data).
  std::string read(const std::string& name) const;
  /// The archive's path as given to the constructor.
  const std::string& path() const { return path_; }

 private:
  struct Impl;
  std::string path_;
  std::unique_ptr<Impl> impl_;
};

/// One entry to write: name inside the archive and its bytes.
using ZipEntry = std::pair<std::string, std::string>;

/// Writes a zip archive holding `entries` (in order) to `path`, atomically. `compress` selects
/// deflate, otherwise entries are stored. IoError when the file cannot be written.
void write_zip(const std::string& path, const std::vector<ZipEntry>& entries, bool compress = false);

}  // namespace smplcap::io
