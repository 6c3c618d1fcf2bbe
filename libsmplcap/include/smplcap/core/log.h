// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Logging with a swappable sink: the default writes to stderr; Python points it at `print`/logging,
/// an application may capture it. Library code never writes to stdout/stderr directly.
#pragma once

#include <functional>
#include <string>

#include "smplcap/core/error.h"

namespace smplcap {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3, Off = 4 };

/// A sink receives each message with its level. Must be thread-safe if used from worker threads
/// (the library serialises calls with a mutex, so a simple sink is fine).
using LogSink = std::function<void(LogLevel, const std::string&)>;

/// Replaces the sink; an empty function restores the default (stderr).
void set_log_sink(LogSink sink);
/// Messages below `level` are dropped before formatting reaches the sink.
void set_log_level(LogLevel level);
LogLevel log_level();

/// Sends one message (no trailing newline needed).
void log(LogLevel level, const std::string& message);

template <typename... Args>
void log_info(const Args&... args) {
  if (log_level() <= LogLevel::Info) log(LogLevel::Info, str(args...));
}
template <typename... Args>
void log_warning(const Args&... args) {
  if (log_level() <= LogLevel::Warning) log(LogLevel::Warning, str(args...));
}
template <typename... Args>
void log_debug(const Args&... args) {
  if (log_level() <= LogLevel::Debug) log(LogLevel::Debug, str(args...));
}

}  // namespace smplcap
