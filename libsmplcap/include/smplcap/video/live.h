// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Live capture (docs/video.md, "Live capture"): a source read at its own rate → each frame's pose
/// within a fixed latency, through a sliding-window refinement.
///
/// The source is a video file or an image folder (fed at its frame rate, `rate`), a camera device
/// ("0", "1", ... through OpenCV) or a stream URL (anything with "://"). A reader thread takes the
/// frames as they arrive into a queue of `queue` frames; a frame that arrives when the queue is full
/// is dropped and counted (LiveStats::dropped; never silently). The consumer (next()) detects
/// (MoveNet, keypoints/movenet.h, one frame at a time as detect_video), crops and encodes each frame
/// and collects it in the window: when the window holds `window` frames, the refinement (the
/// paper's terms, Eq. 11–16, VideoRefiner over the window's frames from their single-frame codes) runs
/// and the window's new frames are final (their answers do not change again) and are returned; its
/// last `overlap` frames stay as the next window's first (context: refined again, not returned
/// again). At the source's end the rest is refined and returned. A frame's latency is the wall time
/// from its arrival to its return: at most about (window − overlap) frame intervals plus one
/// window's refinement.
///
/// With `window` at least the clip's length, the one refinement is the whole-clip refinement
/// (video::capture_from_keypoints with fix_left_right off, on the same detections).
///
/// Example:
/// \code
///   smplcap::video::LiveCapture live("walk.mp4", hmr, body, smplcap::video::LiveOptions().window(30));
///   smplcap::video::LiveFrame f;
///   while (live.next(f)) use(f.index, f.theta, f.latency_s);
///   auto s = live.stats();  // arrived, dropped, returned, latency, rate
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <memory>
#include <string>

#include "smplcap/body/smpl.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/refiner.h"

namespace smplcap::video {

struct LiveOptions {
  /// The refinement's terms, weights, learning rate and iterations (its window/overlap/progress are
  /// set from the fields below).
  TORCH_ARG(RefineOptions, refine) = RefineOptions().iterations(20);
  /// Frames per refinement window (W).
  TORCH_ARG(int64_t, window) = 30;
  /// Frames of a window kept as the next one's context (in [0, window)).
  TORCH_ARG(int64_t, overlap) = 10;
  TORCH_ARG(std::string, detector) = "lightning";
  /// Folder of the detector's files ("" = $SMPLCAP_MODELS or ~/.cache/smplcap/models).
  TORCH_ARG(std::string, models_dir) = "";
  TORCH_ARG(double, min_score) = 0.2;
  /// Frames per second a file or folder is fed at: 0 = its own (30 for a folder); < 0 = as fast as
  /// the consumer takes them (no clock, nothing dropped). A camera or stream comes at its own rate.
  TORCH_ARG(double, rate) = 0.0;
  /// Frames that may wait for the consumer; one arriving to a full queue is dropped.
  TORCH_ARG(int64_t, queue) = 4;
  /// Stop after this many frames arrived (0 = the whole source).
  TORCH_ARG(int64_t, max_frames) = 0;
};

/// One returned frame (CPU tensors; the refined values).
struct LiveFrame {
  int64_t index = -1;       ///< the source's frame number (from 0)
  at::Tensor theta;         ///< [85]
  at::Tensor poses;         ///< [72]
  at::Tensor betas;         ///< [10]
  at::Tensor cameras;       ///< [3] weak perspective, normalised crop frame
  at::Tensor joints;        ///< [24, 3] model frame, metres
  at::Tensor keypoints_2d;  ///< [19, 2] image pixels
  at::Tensor detection;     ///< [19, 3] the detector's keypoints (x px, y px, confidence)
  at::Tensor crop_to_image; ///< [2, 3] float64
  double latency_s = 0;     ///< from the frame's arrival to its return
};

struct LiveStats {
  int64_t arrived = 0;   ///< frames the source gave
  int64_t dropped = 0;   ///< of those, dropped because the queue was full
  int64_t returned = 0;  ///< frames returned by next()
  double latency_mean_s = 0, latency_max_s = 0;
  double seconds = 0;    ///< wall time since the first frame arrived
  double rate() const { return seconds > 0 ? double(returned) / seconds : 0.0; }  ///< returned frames/s
  double source_fps = 0; ///< the rate the source was fed or came at
};

class LiveCapture {
 public:
  /// Opens `source` and starts reading it (IoError when it cannot be opened).
  LiveCapture(const std::string& source, nets::Hmr hmr, body::SMPL body, LiveOptions options = {});
  ~LiveCapture();
  LiveCapture(const LiveCapture&) = delete;
  LiveCapture& operator=(const LiveCapture&) = delete;
  /// The next final frame, in order; false when the source has ended and every frame was returned.
  bool next(LiveFrame& frame);
  LiveStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace smplcap::video
