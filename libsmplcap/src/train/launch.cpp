// SPDX-License-Identifier: BSD-3-Clause
// The one-machine rank launcher (train/launch.h).
#include "smplcap/train/launch.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>

#include "smplcap/core/error.h"

namespace smplcap::train {

int launch_local_ranks(int nproc, const std::vector<std::string>& args_in, bool share_cores) {
  SMPLCAP_CHECK(nproc >= 1, ConfigError, "launch_local_ranks: nproc must be >= 1, got ", nproc);
  std::vector<std::string> args = args_in;
  if (share_cores) {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    args.push_back("--set");
    args.push_back("run.threads=" + std::to_string(std::max(1u, cores / static_cast<unsigned>(nproc))));
  }
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  // Rendezvous through a file in a private folder, not a TCP store: libtorch's TCPStore listens on
  // every interface and trusts whoever connects, which a run on one machine never needs. Gloo's
  // pairs bind to MASTER_ADDR, the loopback address unless the user says otherwise.
  char store_dir[] = "/tmp/smplcap-train-XXXXXX";
  SMPLCAP_CHECK(mkdtemp(store_dir) != nullptr, IoError,
                "train --nproc: cannot create a folder in /tmp for the ranks' rendezvous file");
  const std::string store_file = std::string(store_dir) + "/store";
  std::vector<pid_t> pids;
  for (int r = 0; r < nproc; ++r) {
    const pid_t pid = fork();
    SMPLCAP_CHECK(pid >= 0, Error, "train --nproc: cannot start rank ", r);
    if (pid == 0) {
      setenv("RANK", std::to_string(r).c_str(), 1);
      setenv("WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      setenv("MASTER_ADDR", std::getenv("MASTER_ADDR") ? std::getenv("MASTER_ADDR") : "127.0.0.1", 1);
      if (!std::getenv("MASTER_PORT")) setenv("MASTER_PORT", "29500", 1);
      setenv("SMPLCAP_DIST_STORE_FILE", store_file.c_str(), 1);
      execv("/proc/self/exe", cargs.data());
      std::perror("smplcap train --nproc: exec");
      _exit(127);
    }
    pids.push_back(pid);
  }
  int failed = 0;
  for (size_t r = 0; r < pids.size(); ++r) {
    int status = 0;
    waitpid(pids[r], &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::cerr << "smplcap train: rank " << r << " failed (status " << status << ")" << std::endl;
      failed = 1;
    }
  }
  std::error_code ec;
  std::filesystem::remove_all(store_dir, ec);
  return failed;
}

}  // namespace smplcap::train
