// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/frames.h"

#include <torch/types.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/image_cv.h"
#include "smplcap/core/error.h"

namespace fs = std::filesystem;

namespace smplcap::io {

struct FrameReader::Impl {
  std::string path;
  std::vector<std::string> images;  // folder mode
  cv::VideoCapture cap;             // video mode
  int64_t pos = 0, count = 0, width = 0, height = 0;
  double fps = 0;
};

namespace {
// OpenCV's BGR (or grey, or BGRA) → RGB: the only place frames change channel order.
at::Tensor to_tensor(const cv::Mat& img) {
  cv::Mat rgb;
  cv::cvtColor(img, rgb, img.channels() == 1 ? cv::COLOR_GRAY2RGB : img.channels() == 4 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGR2RGB);
  return torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, {int64_t(rgb.step[0]), 3, 1}, torch::kUInt8).clone();
}
bool is_image(const fs::path& p) {
  auto e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".bmp";
}
}  // namespace

FrameReader::FrameReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  if (fs::is_directory(path)) {
    for (const auto& e : fs::directory_iterator(path))
      if (e.is_regular_file() && is_image(e.path())) impl_->images.push_back(e.path().string());
    std::sort(impl_->images.begin(), impl_->images.end());
    SMPLCAP_CHECK(!impl_->images.empty(), IoError, path, ": no .png/.jpg/.bmp images in this folder");
    impl_->count = int64_t(impl_->images.size());
    cv::Mat first = detail::read_image_mat(impl_->images[0], /*rgb=*/false);
    impl_->width = first.cols;
    impl_->height = first.rows;
    return;
  }
  // A camera device ("0", "1", ...) or a stream URL ("rtsp://...", "http://..."): opened by OpenCV
  // as they are (video/live.h reads them at their own rate).
  const bool device = !path.empty() && path.size() < 4 && !fs::exists(path) &&
                      std::all_of(path.begin(), path.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
  const bool url = path.find("://") != std::string::npos;
  if (device || url) {
    SMPLCAP_CHECK(device ? impl_->cap.open(std::stoi(path)) : impl_->cap.open(path), IoError, path,
                  device ? ": OpenCV cannot open this camera device" : ": OpenCV cannot open this stream");
  } else {
    SMPLCAP_CHECK(fs::exists(path), IoError, path, ": no such video file or image folder");
    SMPLCAP_CHECK(impl_->cap.open(path), IoError, path, ": OpenCV cannot open this video");
  }
  impl_->fps = impl_->cap.get(cv::CAP_PROP_FPS);
  impl_->count = std::max<int64_t>(0, int64_t(impl_->cap.get(cv::CAP_PROP_FRAME_COUNT)));
  impl_->width = int64_t(impl_->cap.get(cv::CAP_PROP_FRAME_WIDTH));
  impl_->height = int64_t(impl_->cap.get(cv::CAP_PROP_FRAME_HEIGHT));
}

FrameReader::~FrameReader() = default;
FrameReader::FrameReader(FrameReader&&) noexcept = default;
FrameReader& FrameReader::operator=(FrameReader&&) noexcept = default;

bool FrameReader::next(at::Tensor& frame) {
  cv::Mat img;
  if (!impl_->images.empty()) {
    if (impl_->pos >= int64_t(impl_->images.size())) return false;
    const auto& f = impl_->images[size_t(impl_->pos)];
    img = detail::read_image_mat(f, /*rgb=*/false);
  } else {
    if (!impl_->cap.read(img) || img.empty()) return false;
  }
  frame = to_tensor(img);
  ++impl_->pos;
  return true;
}

int64_t FrameReader::position() const { return impl_->pos; }

bool FrameReader::seek(int64_t index) {
  if (index < 0) return false;
  if (!impl_->images.empty()) {
    if (index >= int64_t(impl_->images.size())) return false;
  } else if (index != impl_->pos) {
    impl_->cap.set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(index));
  }
  impl_->pos = index;
  return true;
}
double FrameReader::fps() const { return impl_->fps; }
int64_t FrameReader::count() const { return impl_->count; }
int64_t FrameReader::width() const { return impl_->width; }
int64_t FrameReader::height() const { return impl_->height; }
const std::string& FrameReader::path() const { return impl_->path; }

}  // namespace smplcap::io
