// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Video frames through OpenCV: a video file (anything OpenCV's videoio opens) or a folder of
/// images (.png, .jpg, .jpeg, .bmp, sorted by name), read one frame at a time.
///
/// Example:
/// \code
///   smplcap::io::FrameReader video("walk.mp4");
///   at::Tensor frame;                 // uint8 [H, W, 3] RGB
///   while (video.next(frame)) { ... }
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace smplcap::io {

class FrameReader {
 public:
  /// Opens a video file or an image folder, a camera device ("0", "1", ...) or a stream URL (with
  /// "://"). IoError when it cannot be opened or has no frames.
  explicit FrameReader(const std::string& path);
  ~FrameReader();
  FrameReader(FrameReader&&) noexcept;
  FrameReader& operator=(FrameReader&&) noexcept;

  /// Reads the next frame as uint8 [H, W, 3] RGB (as io::read_image); false at the end. IoError for an unreadable image.
  bool next(at::Tensor& frame);
  /// Index of the frame that next() returns next.
  int64_t position() const;
  /// Makes next() return frame `index` (random access; a video seeks only when `index` is not the
  /// next frame anyway). False for a negative index or, in a folder, one past its last image.
  bool seek(int64_t index);
  /// Frames per second (the file's; 0 for image folders or when unknown).
  double fps() const;
  /// Frame count (the file's estimate for videos; exact for folders; 0 when unknown).
  int64_t count() const;
  int64_t width() const;
  int64_t height() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace smplcap::io
