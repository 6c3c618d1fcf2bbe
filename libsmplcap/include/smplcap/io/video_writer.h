// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Video files through OpenCV's videoio, the one video writer of smplcap (io::FrameReader reads).
/// Frames go in as uint8 [H, W, 3] RGB, as every image in smplcap; the BGR of OpenCV stays inside.
/// The file is written under a temporary name beside the final one (`.tmp_<name>`) and renamed onto
/// it by close(), so a killed writer leaves the old file or none under the final name.
///
/// Example:
/// \code
///   smplcap::io::VideoWriter video("overlay.mp4", 30.0);
///   for (const at::Tensor& rgb : frames) video.write(rgb);  // uint8 [H, W, 3] RGB
///   std::string written = video.close();  // "overlay.mp4", or "overlay.avi" without an MP4 encoder
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>
#include <string>

namespace smplcap::io {

class VideoWriter {
 public:
  /// A writer for `path` at `fps` frames per second (> 0; ConfigError otherwise). Nothing is
  /// opened until the first frame, whose size is the video's. A `.mp4` path is written as H.264
  /// ('avc1') or MPEG-4 Part 2 ('mp4v'), whichever this OpenCV build has; without either, or for
  /// another extension, as Motion-JPEG in an `.avi` beside it (a warning says so).
  VideoWriter(const std::string& path, double fps);
  /// Without close(), removes the temporary file: nothing appears under the final name.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Appends one frame, uint8 [H, W, 3] RGB (any device, any strides); every frame must have the
  /// first one's size (ConfigError naming the frame otherwise). IoError when no encoder opens.
  void write(const at::Tensor& rgb);
  /// Finishes the file and renames it onto its final name; returns that name (the `.avi` one when
  /// it fell back). IoError when no frame was written or the rename fails. Once only.
  std::string close();
  /// Frames written so far.
  int64_t frames() const;
  /// The file the frames go to in the end ("" before the first frame chose the codec).
  std::string path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace smplcap::io
