// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/core/fs.h"

#include <ATen/Parallel.h>
#include <torch/types.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "smplcap/core/error.h"

namespace fs = std::filesystem;

namespace smplcap {

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  static std::atomic<unsigned> counter{0};
  fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    SMPLCAP_CHECK(!ec, IoError, path, ": cannot create the folder ", target.parent_path().string(),
                  ": ", ec.message());
  }
  // Same folder as the target so the rename is atomic (same filesystem).
  std::string tmp = str(path, ".tmp.", ::getpid(), ".", counter++);
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  test_stop_point(path, "before rename");
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw IoError(str(path, ": cannot move the finished file into place: ", ec.message()));
  }
  test_stop_point(path, "after rename");
}

void test_stop_point(const std::string& path, const char* point) {
  const char* name = std::getenv("SMPLCAP_TEST_STOP_AT");
  if (!name || !*name || fs::path(path).filename().string() != name) return;
  (void)point;
  ::raise(SIGSTOP);
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    SMPLCAP_CHECK(out.good(), IoError, path, ": cannot open for writing: ", std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    SMPLCAP_CHECK(out.good(), IoError, path, ": write failed (disk full?)");
  });
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  SMPLCAP_CHECK(fs::exists(path, ec), IoError, path, ": no such file");
  SMPLCAP_CHECK(!fs::is_directory(path, ec), IoError, path, ": is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  SMPLCAP_CHECK(in.good(), IoError, path, ": cannot open for reading: ", std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  SMPLCAP_CHECK(!in.bad(), IoError, path, ": read failed");
  return ss.str();
}

std::string file_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

int default_num_threads() {
  if (const char* env = std::getenv("OMP_NUM_THREADS")) {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(env, &end, 10);
    // "4" or "4,2" (one count per nesting level): the first; anything else is not a count.
    if (end != env && errno == 0 && v > 0 && v <= 1 << 16 && (*end == '\0' || *end == ',')) return static_cast<int>(v);
  }
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void set_num_threads(int n) { at::set_num_threads(n > 0 ? n : default_num_threads()); }

int num_threads() { return at::get_num_threads(); }

}  // namespace smplcap
