// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Data-parallel training on one machine: the rank launcher behind `smplcap train --nproc N`
/// (torchrun's job for one node). It starts N copies of the running program as ranks 0..N-1 with
/// torchrun's environment (RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR = 127.0.0.1 unless set,
/// MASTER_PORT = 29500 unless set) and SMPLCAP_DIST_STORE_FILE, the rendezvous file in a private
/// folder under /tmp, so that the ranks meet without a network store (docs/training.md), and
/// waits for them.
///
/// Example (a program whose main() runs the trainer when RANK is set):
/// \code
///   if (!std::getenv("RANK")) return smplcap::train::launch_local_ranks(2, {argv, argv + argc});
/// \endcode
#pragma once

#include <string>
#include <vector>

namespace smplcap::train {

/// Runs `nproc` ranks of this program (/proc/self/exe) with the arguments `args` (args[0] is the
/// program's name as given), each with `run.threads` = cores / nproc appended as `--set
/// run.threads=K` when `share_cores`. Blocks until all exit; returns 0 when every rank exited
/// with status 0, else 1 (naming the failed ranks on stderr). Error when a rank cannot be
/// started, IoError when the rendezvous folder cannot be made.
int launch_local_ranks(int nproc, const std::vector<std::string>& args, bool share_cores = true);

}  // namespace smplcap::train
