// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The `smplcap` command line: each group of subcommands lives in its own cmd_<group>.cpp and
/// registers itself here. Subcommands only parse arguments and call the library.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace smplcap::cli {

/// Options every subcommand shares.
struct GlobalOptions {
  int threads = 0;  ///< libtorch threads; 0 = OMP_NUM_THREADS if set, else all cores
  bool quiet = false;
  bool no_caching_allocator = false;
};

/// Registration functions, one per cmd_<group>.cpp; each adds subcommands to `app`.
void register_body_commands(CLI::App& app, GlobalOptions& global);
void register_nets_commands(CLI::App& app, GlobalOptions& global);
void register_data_commands(CLI::App& app, GlobalOptions& global);
void register_mocap_commands(CLI::App& app, GlobalOptions& global);

}  // namespace smplcap::cli
