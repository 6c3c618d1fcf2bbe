// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/core/log.h"

#include <atomic>
#include <iostream>
#include <mutex>

namespace smplcap {
namespace {
std::mutex& sink_mutex() {
  static std::mutex m;
  return m;
}
LogSink& sink_ref() {
  static LogSink s;
  return s;
}
std::atomic<int>& level_ref() {
  static std::atomic<int> lvl{static_cast<int>(LogLevel::Info)};
  return lvl;
}
const char* level_name(LogLevel l) {
  switch (l) {
    case LogLevel::Debug: return "debug";
    case LogLevel::Info: return "info";
    case LogLevel::Warning: return "warning";
    case LogLevel::Error: return "error";
    default: return "";
  }
}
}  // namespace

void set_log_sink(LogSink sink) {
  std::lock_guard<std::mutex> lock(sink_mutex());
  sink_ref() = std::move(sink);
}

void set_log_level(LogLevel level) { level_ref() = static_cast<int>(level); }
LogLevel log_level() { return static_cast<LogLevel>(level_ref().load()); }

void log(LogLevel level, const std::string& message) {
  if (static_cast<int>(level) < level_ref().load()) return;
  std::lock_guard<std::mutex> lock(sink_mutex());
  if (sink_ref()) {
    sink_ref()(level, message);
  } else {
    std::cerr << "[smplcap " << level_name(level) << "] " << message << std::endl;
  }
}

}  // namespace smplcap
