// SPDX-License-Identifier: BSD-3-Clause
// Mutant (issue 33), LD_PRELOADed into a test: write_atomically without the temporary file, the
// writer called on the final path itself (truncate and write in place, no rename).
// tests/core/atomic_kill_test.cpp AtomicWrite.KilledMidWriteLeavesTheOldFile must fail on it.
#include <cstdio>
#include <functional>
#include <string>

namespace smplcap {

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  std::fprintf(stderr, "mutant in_place_write_atomically: active\n");
  write(path);
}

}  // namespace smplcap
