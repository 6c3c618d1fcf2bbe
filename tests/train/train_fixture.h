// SPDX-License-Identifier: BSD-3-Clause
// Tiny synthetic datasets shared by the trainer tests.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/data/synthetic.h"

#include "test_util.h"

namespace smplcap::testing {

// Tiny synthetic sets, written once per build tree (atomically: several test processes may race).
struct Sets {
  std::string h36m, val, lsp, mocap;
};

inline const Sets& sets() {
  static Sets s = [] {
    const std::filesystem::path root = smplcap::testing::test_tmp_root() / "synthetic_sets";
    Sets out{(root / "h36m" / "h36m_train.h5").string(), (root / "val" / "h36m_train.h5").string(),
             (root / "lsp" / "joints.mat").string(), (root / "mocap" / "mocap.npz").string()};
    if (std::filesystem::exists(root / "done")) return out;
    const std::filesystem::path tmp = smplcap::testing::test_tmp_root() / ("synthetic_sets.tmp" + std::to_string(::getpid()));
    std::filesystem::remove_all(tmp);
    body::SMPL model(body::make_synthetic_model());
    const auto make = [&](const char* fmt, const char* sub, int64_t n, uint64_t seed) {
      data::SyntheticDataOptions o;
      o.format(fmt);
      o.count(n);
      o.seed(seed);
      o.width(96).height(96);
      o.focal(180);
      data::make_synthetic_data(model, (tmp / sub).string(), o);
    };
    make("h36m", "h36m", 12, 1);
    make("h36m", "val", 6, 2);
    make("lsp", "lsp", 6, 3);
    make("mocap", "mocap", 64, 4);
    std::ofstream(tmp / "done") << "ok\n";
    std::error_code ec;
    std::filesystem::rename(tmp, root, ec);  // loses the race harmlessly when another process got there first
    if (ec) std::filesystem::remove_all(tmp);
    return out;
  }();
  return s;
}


}  // namespace smplcap::testing
