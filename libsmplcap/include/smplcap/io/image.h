// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Image files: the one reader and writer of smplcap (OpenCV's codecs inside: PNG, JPEG, BMP,
/// TIFF, WebP, ... as Debian's OpenCV 4.6 decodes them). Images cross the API as uint8
/// [H, W, 3] **RGB**, row-major, channel last (numpy's and PIL's layout); grey [H, W] is accepted
/// when writing. Writes are atomic (a temporary file renamed onto the path).
///
/// Example:
/// \code
///   at::Tensor rgb = smplcap::io::read_image("frame.jpg");  // [H, W, 3] uint8 RGB
///   smplcap::io::write_image("copy.png", rgb);
/// \endcode
///
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace smplcap::io {

/// Reads `path` as uint8 [H, W, 3] RGB; grey and RGBA files are converted (alpha dropped).
/// IoError naming the file when it is missing or cannot be decoded.
at::Tensor read_image(const std::string& path);

/// Writes uint8 [H, W, 3] RGB or [H, W] grey (any device, made contiguous) to `path`; the format
/// follows the extension (.png, .jpg/.jpeg, .bmp, .tif/.tiff, .webp); `jpeg_quality` (0..100, OpenCV's
/// default 95) applies to .jpg/.jpeg. ConfigError for another shape, dtype or extension; IoError when
/// encoding or writing fails. Nothing is left at `path` (or a previous file is unchanged) on failure.
void write_image(const std::string& path, const at::Tensor& image, int jpeg_quality = 95);

}  // namespace smplcap::io
