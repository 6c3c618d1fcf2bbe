// SPDX-License-Identifier: BSD-3-Clause
/// \file Shared helpers for the C++ tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace smplcap::testing {

/// This test executable's scratch folder: <build>/tests/tmp/<executable name>. SMPLCAP_TEST_TMP is
/// the same for every test target (so they share one precompiled header); the executable's name,
/// read at run time, keeps the modules' files apart when ctest runs them in parallel.
inline std::filesystem::path test_tmp_root() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return std::filesystem::path(SMPLCAP_TEST_TMP) / (ec ? std::string("test") : exe.filename().string());
}

/// A fresh folder under the build tree for this test's files.
inline std::string temp_dir(const std::string& name) {
  std::filesystem::path p = test_tmp_root() / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// `name` from the environment when set, else `fallback` (the value CMake compiled in).
inline std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : std::string(fallback);
}

/// Path of a sample file: tests/samples/<rel> (shipped with the project, see tests/samples/SOURCES.md)
/// when it is there, else <SMPLCAP_EXTERNAL_DATA>/<rel> (files whose licence keeps them out of the
/// project; the folder is set at configure time, default ../shared/data beside the checkout). Both
/// folders can be overridden at run time by the environment variables of the same names.
inline std::string shared_data(const std::string& rel) {
  const std::filesystem::path in_repo = std::filesystem::path(env_or("SMPLCAP_SAMPLES", SMPLCAP_SAMPLES)) / rel;
  if (std::filesystem::exists(in_repo)) return in_repo.string();
  return (std::filesystem::path(env_or("SMPLCAP_EXTERNAL_DATA", SMPLCAP_EXTERNAL_DATA)) / rel).string();
}

/// Why a sample file is not shipped in tests/samples (empty for files that are): exactly these two
/// paths (tests/samples/SOURCES.md, "Not shipped"), no prefix or substring of them.
inline std::string why_not_shipped(const std::string& rel) {
  if (rel == "lsp_ext/joints.mat") return "LSP-extended is research-only and its source repository has no licence";
  if (rel == "openpose_body25_seq") return "its source repository has no licence";
  return "";
}

/// Whether skips are failures: `.ci/run` sets SMPLCAP_NO_SKIP=1, so a test that CI is expected to
/// run cannot vanish by skipping (a missing package, a fixture that failed to build). The one
/// skip it allows is a sample file whose licence keeps it out of the project (why_not_shipped).
inline bool skips_fail() {
  const char* v = std::getenv("SMPLCAP_NO_SKIP");
  return v && std::string(v) == "1";
}

}  // namespace smplcap::testing

/// Skips the current test with `reason`, or fails it under SMPLCAP_NO_SKIP=1 (skips_fail()).
#define SMPLCAP_SKIP(reason)                                                                         \
  do {                                                                                               \
    if (smplcap::testing::skips_fail()) FAIL() << "would skip under SMPLCAP_NO_SKIP=1: " << reason; \
    GTEST_SKIP() << reason;                                                                          \
  } while (0)

/// Skips the current test (with a message naming the file and why it is missing) when the sample
/// file `rel` is in neither tests/samples nor SMPLCAP_EXTERNAL_DATA. Under SMPLCAP_NO_SKIP=1 only
/// a file that is not shipped for its licence may be missing; any other is a failure.
#define SMPLCAP_REQUIRE_SAMPLE(rel)                                                                     \
  do {                                                                                                  \
    const std::string smplcap_sample_ = smplcap::testing::shared_data(rel);                             \
    if (!std::filesystem::exists(smplcap_sample_)) {                                                    \
      const std::string why_ = smplcap::testing::why_not_shipped(rel);                                  \
      if (why_.empty() && smplcap::testing::skips_fail())                                               \
        FAIL() << "sample file " << (rel) << " missing from tests/samples (looked for " << smplcap_sample_ << ")"; \
      GTEST_SKIP() << "sample file " << (rel) << " not found (looked for " << smplcap_sample_ << "): " \
                   << (why_.empty() ? std::string("missing from tests/samples") : why_ + ", so it is not shipped in tests/samples; set SMPLCAP_EXTERNAL_DATA to a folder holding it"); \
    }                                                                                                   \
  } while (0)
