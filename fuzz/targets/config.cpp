// SPDX-License-Identifier: BSD-3-Clause
// train::parse_config (a training config's YAML text, yaml-cpp underneath), then its YAML round trip
// and the range checks: a bad config is a ConfigError naming the key, never a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "smplcap/train/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    const auto c = smplcap::train::parse_config(text);
    const std::string again = smplcap::train::config_to_yaml(c);
    (void)smplcap::train::parse_config(again);
  });
  return 0;
}
