// SPDX-License-Identifier: BSD-3-Clause
// Image files (RGB): the one reader and writer of smplcap (io/image.h, io/image_cv.h).
#include "smplcap/io/image.h"

#include <torch/types.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
#include <filesystem>
#include <vector>

#include "io/image_cv.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

namespace detail {

cv::Mat read_image_mat(const std::string& path, bool rgb, const std::string& what) {
  const std::string pre = what.empty() ? std::string() : what + ": ";
  std::error_code ec;
  SMPLCAP_CHECK(std::filesystem::is_regular_file(path, ec), IoError, pre, path, ": no such image file");
  cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);  // grey → 3 channels, alpha dropped
  SMPLCAP_CHECK(!bgr.empty(), IoError, pre, path, ": cannot decode the image (not an image, or truncated)");
  if (!rgb) return bgr;
  cv::Mat out;
  cv::cvtColor(bgr, out, cv::COLOR_BGR2RGB);
  return out;
}

void write_image_mat(const std::string& path, const cv::Mat& m) {
  const std::string ext = file_extension(path);
  static const char* known[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"};
  bool ok = false;
  for (const char* k : known) ok = ok || ext == k;
  SMPLCAP_CHECK(ok, ConfigError, path, ": unknown image extension '", ext,
                "'; expected .png, .jpg, .jpeg, .bmp, .tif, .tiff or .webp");
  SMPLCAP_CHECK(m.depth() == CV_8U && (m.channels() == 1 || m.channels() == 3), ConfigError, path,
                ": expected an 8-bit grey or 3-channel image");
  std::vector<uchar> buf;
  SMPLCAP_CHECK(cv::imencode(ext, m, buf), IoError, path, ": cannot encode the image");
  write_file_atomically(path, std::string(buf.begin(), buf.end()));
}

}  // namespace detail

at::Tensor read_image(const std::string& path) {
  cv::Mat rgb = detail::read_image_mat(path, true);
  at::Tensor t = torch::empty({rgb.rows, rgb.cols, 3}, torch::kUInt8);
  for (int i = 0; i < rgb.rows; ++i)
    std::memcpy(t.data_ptr<uint8_t>() + static_cast<size_t>(i) * rgb.cols * 3, rgb.ptr(i), static_cast<size_t>(rgb.cols) * 3);
  return t;
}

void write_image(const std::string& path, const at::Tensor& image) {
  SMPLCAP_CHECK(image.defined() && image.scalar_type() == torch::kUInt8 &&
                    ((image.dim() == 3 && image.size(2) == 3) || image.dim() == 2),
                ConfigError, path, ": write_image expects uint8 [H, W, 3] RGB or [H, W] grey, got ",
                image.defined() ? image.sizes() : at::IntArrayRef{}, image.defined() ? " " : "",
                image.defined() ? std::string(c10::toString(image.scalar_type())) : std::string("undefined"));
  at::Tensor c = image.detach().to(torch::kCPU).contiguous();
  const int h = static_cast<int>(c.size(0)), w = static_cast<int>(c.size(1));
  if (c.dim() == 2) {
    detail::write_image_mat(path, cv::Mat(h, w, CV_8UC1, c.data_ptr<uint8_t>()));
    return;
  }
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(h, w, CV_8UC3, c.data_ptr<uint8_t>()), bgr, cv::COLOR_RGB2BGR);
  detail::write_image_mat(path, bgr);
}

}  // namespace smplcap::io
