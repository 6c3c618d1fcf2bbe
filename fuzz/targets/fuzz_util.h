// SPDX-License-Identifier: BSD-3-Clause
// Shared by the fuzz targets: readers that take a path get the input as a file under /dev/shm
// (or $TMPDIR when /dev/shm is missing), one per process, rewritten for every input.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "smplcap/core/error.h"

namespace smplcap::fuzz {

/// Writes data to <dir>/smplcap_fuzz_<pid><ext> and returns the path (one file per extension for
/// the whole run, removed at exit).
inline const std::string& input_file(const uint8_t* data, size_t size, const char* ext) {
  static std::map<std::string, std::string> paths;
  static struct Cleanup {
    ~Cleanup() {
      for (const auto& [e, p] : paths) std::remove(p.c_str());
    }
  } cleanup;
  auto it = paths.find(ext);
  if (it == paths.end()) {
    const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    it = paths.emplace(ext, std::string(dir) + "/smplcap_fuzz_" + std::to_string(getpid()) + ext).first;
  }
  const std::string& path = it->second;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace smplcap::fuzz

/// The contract every reader keeps: a bad file throws smplcap::Error (FormatError or IoError) with a
/// message; anything else escaping (std::bad_alloc, c10::Error, std::out_of_range, ...) is a finding.
#define SMPLCAP_FUZZ_EXPECT_CLEAN(stmt)                                                     \
  try {                                                                                       \
    stmt;                                                                                     \
  } catch (const smplcap::Error& e) {                                                         \
    if (!*e.what()) {                                                                         \
      std::fprintf(stderr, "smplcap::Error with an empty message\n");                          \
      std::abort();                                                                           \
    }                                                                                         \
  } catch (const std::exception& e) {                                                         \
    std::fprintf(stderr, "non-smplcap exception escaped the reader: %s\n", e.what());        \
    std::abort();                                                                             \
  }
