// SPDX-License-Identifier: BSD-3-Clause
/// \file Where the keypoint tests find MoveNet's files and the TF.js reference packages, and the
/// skip-or-fail policy when they are missing: tools/fetch_models.sh puts them in $SMPLCAP_MODELS
/// (default ~/.cache/smplcap/models) and $SMPLCAP_TFJS (default ~/.cache/smplcap/tfjs). Without
/// them a test skips with a message naming that command, or fails when SMPLCAP_REQUIRE_MODELS=1
/// (lightning and TF.js required) or =all (thunder too), as CI sets it.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "smplcap/keypoints/movenet.h"

namespace smplcap::testing {

inline std::string tfjs_dir() {
  const char* env = std::getenv("SMPLCAP_TFJS");
  if (env && *env) return env;
  const char* home = std::getenv("HOME");
  return std::string(home && *home ? home : ".") + "/.cache/smplcap/tfjs";
}

/// Node.js: $SMPLCAP_NODE, else /usr/bin/node, else "node" from PATH ("" when none).
inline std::string node_binary() {
  const char* env = std::getenv("SMPLCAP_NODE");
  if (env && *env) return env;
  if (std::filesystem::exists("/usr/bin/node")) return "/usr/bin/node";
  return std::system("command -v node >/dev/null 2>&1") == 0 ? "node" : "";
}

/// Why the files for `variant` (and, with `tfjs`, the TF.js packages and node) are missing; ""
/// when everything is there.
inline std::string missing_models(const std::string& variant, bool tfjs) {
  namespace fs = std::filesystem;
  const std::string fetch = variant == "thunder" ? "tools/fetch_models.sh --thunder" : "./dev.sh deps (or tools/fetch_models.sh)";
  const std::string json = keypoints::movenet_model_path(variant);
  const std::string bin = json.substr(0, json.size() - 5) + ".bin";
  if (!fs::exists(json) || !fs::exists(bin))
    return "MoveNet " + variant + " model files not found (" + json + "); fetch them with " + fetch;
  if (!tfjs) return "";
  for (const char* p : {"tfjs-core", "tfjs-converter", "tfjs-backend-cpu"})
    if (!fs::exists(fs::path(tfjs_dir()) / "node_modules/@tensorflow" / p / "package.json"))
      return std::string("TF.js reference package @tensorflow/") + p + " not found in " + tfjs_dir() +
             "; install it with " + fetch;
  if (node_binary().empty()) return "node (Node.js) not found; install Debian's nodejs package";
  return "";
}

/// SMPLCAP_REQUIRE_MODELS=1 requires lightning, =all also thunder.
inline bool models_required(const std::string& variant) {
  const char* env = std::getenv("SMPLCAP_REQUIRE_MODELS");
  const std::string v = env ? env : "";
  return v == "all" || (v == "1" && variant == "lightning");
}

}  // namespace smplcap::testing

/// Skips (or fails, see the file comment) when MoveNet `variant`'s files, and with `tfjs` the
/// TF.js packages, are missing.
#define SMPLCAP_REQUIRE_MOVENET(variant, tfjs)                                          \
  do {                                                                                  \
    const std::string smplcap_why_ = smplcap::testing::missing_models(variant, tfjs);   \
    if (!smplcap_why_.empty()) {                                                        \
      if (smplcap::testing::models_required(variant)) FAIL() << smplcap_why_;           \
      GTEST_SKIP() << smplcap_why_;                                                     \
    }                                                                                   \
  } while (0)
