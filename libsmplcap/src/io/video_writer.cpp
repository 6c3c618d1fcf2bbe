// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/video_writer.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <torch/types.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"

namespace fs = std::filesystem;

namespace smplcap::io {

struct VideoWriter::Impl {
  std::string requested, final_path, tmp_path;
  double fps = 0;
  cv::VideoWriter writer;
  int64_t frames = 0, width = 0, height = 0;
  bool closed = false;

  static std::string tmp_of(const fs::path& p) { return (p.parent_path() / (".tmp_" + p.filename().string())).string(); }

  // At the first frame: the first encoder that opens for the frame size.
  void open(int64_t w, int64_t h) {
    const fs::path req(requested);
    if (req.has_parent_path()) fs::create_directories(req.parent_path());
    const cv::Size size(static_cast<int>(w), static_cast<int>(h));
    std::string ext = req.extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".mp4") {
      for (const char* cc : {"avc1", "mp4v"}) {
        // OpenCV picks the container by extension: keep it and write under a temporary name.
        if (writer.open(tmp_of(req), cv::VideoWriter::fourcc(cc[0], cc[1], cc[2], cc[3]), fps, size)) {
          final_path = requested;
          tmp_path = tmp_of(req);
          return;
        }
      }
      log_warning("video: no MP4 encoder (avc1, mp4v) in this OpenCV build; writing Motion-JPEG .avi instead of ",
                  requested);
    }
    const fs::path avi = fs::path(requested).replace_extension(".avi");
    SMPLCAP_CHECK(writer.open(tmp_of(avi), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size), IoError, requested,
                  ": OpenCV cannot open a video writer (avc1, mp4v, MJPG) for ", w, " x ", h, " frames");
    final_path = avi.string();
    tmp_path = tmp_of(avi);
  }
};

VideoWriter::VideoWriter(const std::string& path, double fps) : impl_(std::make_unique<Impl>()) {
  SMPLCAP_CHECK(!path.empty(), ConfigError, "VideoWriter: empty path");
  SMPLCAP_CHECK(fps > 0 && std::isfinite(fps), ConfigError, path, ": the frame rate must be > 0, got ", fps);
  impl_->requested = path;
  impl_->fps = fps;
}

VideoWriter::~VideoWriter() {
  if (!impl_ || impl_->closed) return;
  impl_->writer.release();
  if (!impl_->tmp_path.empty()) {
    std::error_code ec;
    fs::remove(impl_->tmp_path, ec);
  }
}

void VideoWriter::write(const at::Tensor& rgb) {
  SMPLCAP_CHECK(!impl_->closed, ConfigError, impl_->requested, ": write() after close()");
  SMPLCAP_CHECK(rgb.defined() && rgb.dim() == 3 && rgb.size(2) == 3 && rgb.scalar_type() == torch::kUInt8, ConfigError,
                impl_->requested, ": frame ", impl_->frames, " must be uint8 [H, W, 3] RGB, got ",
                rgb.defined() ? smplcap::str(rgb.scalar_type(), " ", rgb.sizes()) : std::string("an undefined tensor"));
  const int64_t h = rgb.size(0), w = rgb.size(1);
  SMPLCAP_CHECK(h > 0 && w > 0, ConfigError, impl_->requested, ": frame ", impl_->frames, " is empty");
  if (impl_->frames == 0) {
    impl_->open(w, h);
    impl_->width = w;
    impl_->height = h;
  }
  SMPLCAP_CHECK(w == impl_->width && h == impl_->height, ConfigError, impl_->requested, ": frame ", impl_->frames,
                " is ", w, " x ", h, ", the video's frames are ", impl_->width, " x ", impl_->height);
  const at::Tensor c = rgb.to(torch::kCPU).contiguous();
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(static_cast<int>(h), static_cast<int>(w), CV_8UC3, const_cast<uint8_t*>(c.data_ptr<uint8_t>())), bgr,
               cv::COLOR_RGB2BGR);
  impl_->writer.write(bgr);
  ++impl_->frames;
}

std::string VideoWriter::close() {
  SMPLCAP_CHECK(!impl_->closed, ConfigError, impl_->requested, ": close() called twice");
  SMPLCAP_CHECK(impl_->frames > 0, IoError, impl_->requested, ": no frames were written");
  impl_->writer.release();
  impl_->closed = true;
  std::error_code ec;
  test_stop_point(impl_->final_path, "before rename");
  fs::rename(impl_->tmp_path, impl_->final_path, ec);
  if (ec) {
    std::error_code ignore;
    fs::remove(impl_->tmp_path, ignore);
  }
  SMPLCAP_CHECK(!ec, IoError, impl_->final_path, ": cannot write the video (", ec.message(), ")");
  test_stop_point(impl_->final_path, "after rename");
  return impl_->final_path;
}

int64_t VideoWriter::frames() const { return impl_->frames; }

std::string VideoWriter::path() const { return impl_->final_path; }

}  // namespace smplcap::io
