// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// File helpers shared by every writer: outputs are written atomically (to a temporary file in the
/// same folder, then renamed), so a crash or an error never leaves a half-written file behind.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace smplcap {

/// Calls `write(tmp_path)` and renames tmp_path onto `path` when it returns; on exception the
/// temporary file is removed and the exception re-thrown. Creates missing parent folders.
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

/// Writer-kill tests (python/tests/test_atomic_writes.py): when the environment variable
/// SMPLCAP_TEST_STOP_AT names `path`'s file name, the process stops itself (SIGSTOP) at `point`
/// (write_atomically and the video writer call it with "before rename", once the temporary file is
/// complete, and "after rename"), so a test can SIGKILL it at exactly that point. Does nothing
/// otherwise.
void test_stop_point(const std::string& path, const char* point);

/// Writes `bytes` to `path` atomically.
void write_file_atomically(const std::string& path, const std::string& bytes);

/// Reads a whole file; IoError naming the path when it cannot.
std::string read_file(const std::string& path);

/// Lower-cased extension with the dot (".pkl"), or "" when none.
std::string file_extension(const std::string& path);

/// Sets libtorch's intra-op thread count. n <= 0 means the default: OMP_NUM_THREADS when it is set
/// to a positive count (its first entry, as OpenMP reads "4,2"), else all cores, so several
/// processes on one machine (ctest -j, a batch of captures) can share the cores without each
/// being told. libtorch on Debian defaults to 1.
void set_num_threads(int n);

/// The count set_num_threads(0) uses: OMP_NUM_THREADS's first entry when positive, else all cores.
int default_num_threads();
/// Threads libtorch currently uses for intra-op work.
int num_threads();

}  // namespace smplcap
