// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Progress reporting for long work: a line with done/total, rate and ETA, sent to the log sink
/// at most every `min_interval_s` seconds (and always at the end).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace smplcap {

class Progress {
 public:
  /// `label` names the work ("rendering", "epoch 3"); `unit` names one item ("img", "frame").
  Progress(std::string label, int64_t total, std::string unit = "it", double min_interval_s = 1.0);
  /// Marks `n` more items done; may emit a progress line.
  void advance(int64_t n = 1);
  /// Emits the final line (idempotent). Called by the destructor if not called before.
  void finish();
  ~Progress();

  int64_t done() const { return done_; }
  /// The line that would be printed now, e.g. "rendering 40/100 img (40%) 12.5 img/s ETA 4.8s".
  std::string line() const;

 private:
  std::string label_, unit_;
  int64_t total_, done_ = 0;
  double min_interval_s_;
  std::chrono::steady_clock::time_point start_, last_emit_;
  bool finished_ = false;
};

}  // namespace smplcap
