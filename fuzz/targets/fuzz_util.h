// SPDX-License-Identifier: BSD-3-Clause
// Shared by the fuzz targets: readers that take a path get the input as a file under /dev/shm
// (or $TMPDIR when /dev/shm is missing), one per process, rewritten for every input.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "smplcap/core/error.h"

namespace smplcap::fuzz {

/// Writes data to <dir>/smplcap_fuzz_<pid><ext> and returns the path (the same for the whole run).
inline const std::string& input_file(const uint8_t* data, size_t size, const char* ext) {
  static const std::string path = [ext] {
    const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    return std::string(dir) + "/smplcap_fuzz_" + std::to_string(getpid()) + ext;
  }();
  static struct Cleanup {
    ~Cleanup() { std::remove(path.c_str()); }
  } cleanup;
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
