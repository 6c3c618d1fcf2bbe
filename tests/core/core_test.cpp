// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>

#include <filesystem>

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
