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

bool jpeg_is_complete(const std::string& bytes) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  if (n < 4 || p[0] != 0xFF || p[1] != 0xD8) return true;  // not a JPEG: not ours to judge
  // Inside entropy-coded data a 0xFF byte is followed by 0x00 or a restart marker (0xD0-0xD7), so
  // FF DA (start of scan) and FF D9 (end of image) occur only as markers. An EXIF thumbnail has its
  // own SOS ... EOI before the main image's scans; data appended after the EOI (camera trailers)
  // does not matter.
  size_t last_sos = std::string::npos;
  for (size_t i = 2; i + 1 < n; ++i)
    if (p[i] == 0xFF && p[i + 1] == 0xDA) last_sos = i;
  if (last_sos == std::string::npos) return false;  // no image data at all
  for (size_t i = last_sos + 2; i + 1 < n; ++i)
    if (p[i] == 0xFF && p[i + 1] == 0xD9) return true;
  return false;
}

cv::Mat read_image_mat(const std::string& path, bool rgb, const std::string& what) {
  const std::string pre = what.empty() ? std::string() : what + ": ";
  std::error_code ec;
  SMPLCAP_CHECK(std::filesystem::is_regular_file(path, ec), IoError, pre, path, ": no such image file");
  const std::string bytes = read_file(path);
  // libjpeg decodes a cut-off JPEG with a warning and grey rows below the cut (GAP-10 of
  // docs/bad_input.md): refuse it instead of feeding half a picture to the network.
  SMPLCAP_CHECK(jpeg_is_complete(bytes), FormatError, pre, path,
                ": truncated JPEG (no end-of-image marker after its last scan: the file was cut off; "
                "copy or export it again)");
  const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat bgr = bytes.empty() ? cv::Mat() : cv::imdecode(buf, cv::IMREAD_COLOR);  // grey → 3 channels, alpha dropped
  SMPLCAP_CHECK(!bgr.empty(), IoError, pre, path, ": cannot decode the image (not an image, or truncated)");
  if (!rgb) return bgr;
  cv::Mat out;
  cv::cvtColor(bgr, out, cv::COLOR_BGR2RGB);
  return out;
}

void write_image_mat(const std::string& path, const cv::Mat& m, int jpeg_quality) {
  const std::string ext = file_extension(path);
  static const char* known[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"};
  bool ok = false;
  for (const char* k : known) ok = ok || ext == k;
  SMPLCAP_CHECK(ok, ConfigError, path, ": unknown image extension '", ext,
                "'; expected .png, .jpg, .jpeg, .bmp, .tif, .tiff or .webp");
  SMPLCAP_CHECK(m.depth() == CV_8U && (m.channels() == 1 || m.channels() == 3), ConfigError, path,
                ": expected an 8-bit grey or 3-channel image");
  SMPLCAP_CHECK(jpeg_quality >= 0 && jpeg_quality <= 100, ConfigError, path, ": JPEG quality must be 0..100, got ",
                jpeg_quality);
  std::vector<uchar> buf;
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  SMPLCAP_CHECK(cv::imencode(ext, m, buf, jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, jpeg_quality} : std::vector<int>{}),
                IoError, path, ": cannot encode the image");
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

void write_image(const std::string& path, const at::Tensor& image, int jpeg_quality) {
  SMPLCAP_CHECK(image.defined() && image.scalar_type() == torch::kUInt8 &&
                    ((image.dim() == 3 && image.size(2) == 3) || image.dim() == 2),
                ConfigError, path, ": write_image expects uint8 [H, W, 3] RGB or [H, W] grey, got ",
                image.defined() ? image.sizes() : at::IntArrayRef{}, image.defined() ? " " : "",
                image.defined() ? std::string(c10::toString(image.scalar_type())) : std::string("undefined"));
  at::Tensor c = image.detach().to(torch::kCPU).contiguous();
  const int h = static_cast<int>(c.size(0)), w = static_cast<int>(c.size(1));
  if (c.dim() == 2) {
    detail::write_image_mat(path, cv::Mat(h, w, CV_8UC1, c.data_ptr<uint8_t>()), jpeg_quality);
    return;
  }
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(h, w, CV_8UC3, c.data_ptr<uint8_t>()), bgr, cv::COLOR_RGB2BGR);
  detail::write_image_mat(path, bgr, jpeg_quality);
}

}  // namespace smplcap::io
