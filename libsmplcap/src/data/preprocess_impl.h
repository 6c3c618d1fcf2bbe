// SPDX-License-Identifier: BSD-3-Clause
// Private pieces of preprocess.cpp that the loader reuses on raw buffers (not installed).
#pragma once

#include <opencv2/core.hpp>

#include <string>

#include "smplcap/data/preprocess.h"

namespace smplcap::data::detail {

/// crop_transform on a raw [nkp, stride] keypoint array (x, y, vis, ...).
CropTransform crop_transform_raw(const float* kp, int stride, int nkp, const double center[2], double scale,
                                 const camera::CropOptions& o, const AugmentParams& aug);
/// Crops `rgb` (CV_8UC3, RGB) through t into `out` [3, S, S] float32 (camera::crop_image_rgb8).
void warp_to_chw(const cv::Mat& rgb, const CropTransform& t, const camera::CropOptions& o, float* out);
/// Transforms the labels of `ann` into kp2d [19,3] (normalised), kp3d [19,4], pose [72].
void transform_labels(const Annotation& ann, const CropTransform& t, float* kp2d, float* kp3d, float* pose);
/// cv::imread as RGB; IoError naming `path` and `what`.
cv::Mat imread_rgb(const std::string& path, const std::string& what);

}  // namespace smplcap::data::detail
