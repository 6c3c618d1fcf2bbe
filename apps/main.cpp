// SPDX-License-Identifier: BSD-3-Clause
// `smplcap`: command-line entry point. Errors from the library are printed as one line and give
// exit status 1 (2 for bad command-line usage); no stack trace, no half-written files.
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <iostream>

#include "commands.h"
#include "smplcap/core/allocator.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/core/version.h"

namespace smplcap::cli {
/// cmd_train.cpp; `argc`/`argv` let `train --nproc N` start N copies of the same command line.
void register_train_commands(CLI::App& app, GlobalOptions& global, int argc, char** argv);
}  // namespace smplcap::cli
namespace smplcap::cli {
void register_video_commands(CLI::App& app, GlobalOptions& global);  // cmd_video.cpp
void register_keypoints_commands(CLI::App& app, GlobalOptions& global);  // cmd_keypoints.cpp
void register_demo_commands(CLI::App& app, GlobalOptions& global);  // cmd_demo.cpp
}

namespace {
/// OpenMP's idle threads spin (libgomp's default: 300000 turns before sleeping) unless
/// OMP_WAIT_POLICY says otherwise, and on a machine busy with other work the spinning threads take
/// the cores the working ones need: with one other CPU-bound process on 2 cores, `smplcap detect`
/// of 40 frames ran 75-170 s with the default against 11 s passive and 5.5 s on one thread
/// (docs/install.md "Threads"). libgomp reads the variable once, when it is loaded, before main
/// and before anything the executable could run (a .preinit_array setenv is undone by libc's own
/// start-up), so when it is unset the CLI sets "passive" and starts itself again (execv of
/// /proc/self/exe; a failed exec goes on as it is). Not with one thread (OMP_NUM_THREADS=1 or
/// --threads 1): nothing spins then, and the second start (~0.1-0.5 s) is saved.
void passive_wait_policy_by_default(int argc, char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (const char* n = std::getenv("OMP_NUM_THREADS"); n != nullptr && std::strcmp(n, "1") == 0) return;
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--threads=1") == 0 || (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc &&
                                                      std::strcmp(argv[i + 1], "1") == 0))
      return;
  ::setenv("OMP_WAIT_POLICY", "passive", 1);
  ::execv("/proc/self/exe", argv);
}
}  // namespace

int main(int argc, char** argv) {
  passive_wait_policy_by_default(argc, argv);
  CLI::App app{"smplcap: markerless motion capture from RGB video (SMPL pose and shape)"};
  app.set_version_flag("--version", smplcap::version());
  app.require_subcommand(1);
  smplcap::cli::GlobalOptions global;
  app.add_option("--threads", global.threads, "libtorch threads (0 = OMP_NUM_THREADS when set, else all cores)");
  app.add_flag("-q,--quiet", global.quiet, "only warnings and errors");
  app.add_flag("--no-caching-allocator", global.no_caching_allocator,
               "use libtorch's plain CPU allocator instead of smplcap's caching one (also: "
               "SMPLCAP_CACHING_ALLOCATOR=0; core/allocator.h)");
  app.parse_complete_callback([&]() {
    smplcap::set_num_threads(global.threads);
    // The process's CPU allocator is decided here, at the start, by the library's one place
    // (core/allocator.h: the caching allocator unless SMPLCAP_CACHING_ALLOCATOR=0); the flag opts out.
    if (global.no_caching_allocator)
      smplcap::set_caching_allocator(false);
    else
      smplcap::enable_caching_allocator_by_default();
    if (global.quiet) smplcap::set_log_level(smplcap::LogLevel::Warning);
  });
  smplcap::cli::register_body_commands(app, global);
  smplcap::cli::register_nets_commands(app, global);
  smplcap::cli::register_data_commands(app, global);
  smplcap::cli::register_mocap_commands(app, global);
  smplcap::cli::register_train_commands(app, global, argc, argv);
  smplcap::cli::register_video_commands(app, global);
  smplcap::cli::register_keypoints_commands(app, global);
  smplcap::cli::register_demo_commands(app, global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const smplcap::Error& e) {
    std::cerr << "smplcap: error: " << e.what() << std::endl;
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "smplcap: internal error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
