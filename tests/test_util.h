// SPDX-License-Identifier: BSD-3-Clause
/// \file Shared helpers for the C++ tests.
#pragma once

#include <filesystem>
#include <string>

namespace smplcap::testing {

/// A fresh folder under the build tree for this test's files.
inline std::string temp_dir(const std::string& name) {
  std::filesystem::path p = std::filesystem::path(SMPLCAP_TEST_TMP) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// Path of a sample file in ../shared/data (may not exist outside this repository's layout).
inline std::string shared_data(const std::string& rel) { return std::string(SMPLCAP_SHARED_DATA) + "/" + rel; }

}  // namespace smplcap::testing
