// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>

#include <ATen/Parallel.h>

#include <cstdlib>
#include <filesystem>
#include <algorithm>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/core/progress.h"
#include "test_util.h"

using namespace smplcap;

TEST(AtomicWrite, FailureLeavesNoFile) {
  auto dir = smplcap::testing::temp_dir("atomic");
  auto path = dir + "/out.bin";
  EXPECT_THROW(write_atomically(path,
                                [](const std::string& tmp) {
                                  write_file_atomically(tmp, "partial");
                                  throw FormatError("boom");
                                }),
               FormatError);
  EXPECT_FALSE(std::filesystem::exists(path));
  for (auto& e : std::filesystem::directory_iterator(dir)) ADD_FAILURE() << "left behind: " << e.path();
  write_file_atomically(path, "complete");
  EXPECT_EQ(read_file(path), "complete");
}

TEST(ReadFile, MissingFileNamesThePath) {
  try {
    read_file("/nonexistent/file.bin");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/file.bin"), std::string::npos);
  }
}

TEST(Log, SinkReceivesMessagesAboveLevel) {
  std::vector<std::string> got;
  set_log_sink([&](LogLevel, const std::string& m) { got.push_back(m); });
  set_log_level(LogLevel::Warning);
  log_info("hidden");
  log_warning("shown ", 3);
  set_log_level(LogLevel::Info);
  {
    Progress p("work", 4, "item", 0.0);
    for (int i = 0; i < 4; ++i) p.advance();
  }
  set_log_sink(nullptr);
  ASSERT_GE(got.size(), 2u);
  EXPECT_EQ(got[0], "shown 3");
  EXPECT_NE(got.back().find("work 4/4 item (100%)"), std::string::npos) << got.back();
  EXPECT_NE(got.back().find("ETA"), std::string::npos);
}

TEST(FileExtension, LowerCased) {
  EXPECT_EQ(file_extension("/a/B.PKL"), ".pkl");
  EXPECT_EQ(file_extension("noext"), "");
}

// set_num_threads(0) takes OMP_NUM_THREADS's first entry when it is a positive count, else all
// cores (the expectation is std::thread's count, not the function's own).
TEST(Threads, ZeroMeansOmpNumThreadsElseAllCores) {
  const char* old = std::getenv("OMP_NUM_THREADS");
  const std::optional<std::string> saved = old ? std::optional<std::string>(old) : std::nullopt;
  const int saved_threads = at::get_num_threads();
  const int all = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::vector<std::pair<const char*, int>> cases{
      {"3", 3}, {"1", 1}, {"5,2", 5}, {"0", all}, {"-2", all}, {"abc", all}, {"4x", all}, {"", all},
      {"99999999999999999999", all}};
  for (const auto& [value, want] : cases) {
    ::setenv("OMP_NUM_THREADS", value, 1);
    EXPECT_EQ(default_num_threads(), want) << "OMP_NUM_THREADS=" << value;
    set_num_threads(0);
    EXPECT_EQ(at::get_num_threads(), want) << "OMP_NUM_THREADS=" << value;
  }
  ::unsetenv("OMP_NUM_THREADS");
  EXPECT_EQ(default_num_threads(), all);
  set_num_threads(2);
  EXPECT_EQ(at::get_num_threads(), 2);  // an explicit count is kept whatever the environment says
  if (saved) ::setenv("OMP_NUM_THREADS", saved->c_str(), 1);
  at::set_num_threads(saved_threads);
}
