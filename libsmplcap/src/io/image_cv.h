// SPDX-License-Identifier: BSD-3-Clause
// io/image.h on OpenCV matrices, for the library's own units that already work on cv::Mat (the
// data loader's crops, plots, overlays): the same decoder, checks and atomic writes.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace smplcap::io::detail {

/// Reads `path` as an 8-bit 3-channel matrix, RGB when `rgb` (else OpenCV's BGR). `what`
/// prefixes the error message (e.g. "lsp: sample 12"). FormatError for a truncated JPEG.
cv::Mat read_image_mat(const std::string& path, bool rgb, const std::string& what = "");
/// False for JPEG bytes (they start FF D8) without an end-of-image marker after their last scan:
/// a file cut off inside the image data, which libjpeg would decode half, with grey rows below the
/// cut. True for complete JPEGs (trailers after the EOI allowed) and for every other format.
bool jpeg_is_complete(const std::string& bytes);
/// Writes an 8-bit 1- or 3-channel matrix (3 channels in BGR, OpenCV's order) to `path`, format
/// by extension (`jpeg_quality` 0..100 for .jpg/.jpeg), atomically.
void write_image_mat(const std::string& path, const cv::Mat& bgr_or_grey, int jpeg_quality = 95);

}  // namespace smplcap::io::detail
