// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/core/progress.h"

#include <cstdio>

#include "smplcap/core/log.h"

namespace smplcap {

Progress::Progress(std::string label, int64_t total, std::string unit, double min_interval_s)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), min_interval_s_(min_interval_s),
      start_(std::chrono::steady_clock::now()), last_emit_(start_) {}

void Progress::advance(int64_t n) {
  done_ += n;
  auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_emit_).count() >= min_interval_s_ && done_ < total_) {
    last_emit_ = now;
    log(LogLevel::Info, line());
  }
}

std::string Progress::line() const {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  char buf[256];
  if (total_ > 0) {
    double eta = rate > 0 ? static_cast<double>(total_ - done_) / rate : 0.0;
    std::snprintf(buf, sizeof(buf), "%s %lld/%lld %s (%.0f%%) %.3g %s/s ETA %.1fs elapsed %.1fs",
                  label_.c_str(), static_cast<long long>(done_), static_cast<long long>(total_),
                  unit_.c_str(), 100.0 * static_cast<double>(done_) / static_cast<double>(total_), rate,
                  unit_.c_str(), eta, elapsed);
  } else {
    std::snprintf(buf, sizeof(buf), "%s %lld %s %.3g %s/s elapsed %.1fs", label_.c_str(),
                  static_cast<long long>(done_), unit_.c_str(), rate, unit_.c_str(), elapsed);
  }
  return buf;
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  log(LogLevel::Info, line());
}

Progress::~Progress() {
  try {
    finish();
  } catch (...) {
  }
}

}  // namespace smplcap
