// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Cropping and augmentation of training samples (SPEC.md §5): the image is scaled so that the
/// diagonal of the visible keypoints' box is 150 px, a 224 × 224 crop is taken around the box
/// centre (aspect ratio kept: one uniform scale), then random scale [0.8, 1.25], translation of up
/// to 20 px and a horizontal flip (left/right keypoints swapped, SMPL pose mirrored). The whole
/// chain is one affine map applied to the image (OpenCV warpAffine) and, exactly the same, to the
/// keypoints, so a label stays on the pixel it marks.
///
/// Conventions: pixel (i, j) has its centre at x = j, y = i (OpenCV's); normalised crop
/// coordinates map the crop's outer edges [−0.5, S − 0.5] to [−1, 1] (x_n = (2u + 1)/S − 1, the
/// `align_corners=False` convention of torch's grid_sample).
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <cstdint>
#include <random>
#include <string>

#include "smplcap/data/annotations.h"

namespace smplcap::data {

/// How samples are cropped and augmented.
struct CropOptions {
  int crop_size = 224;          ///< S: output side (px)
  double box_diagonal = 150;    ///< keypoint-box diagonal after scaling (px)
  bool augment = false;         ///< random scale / translation / flip (training)
  double scale_min = 0.8, scale_max = 1.25;  ///< random scale range
  double translate_max = 20;    ///< random translation, uniform in [0, translate_max] px (crop pixels), random direction
  double flip_probability = 0.5;  ///< horizontal flip probability when augmenting
  bool imagenet_normalize = false;  ///< subtract ImageNet mean / divide by std (else RGB in [0, 1])
};

/// One draw of the augmentation parameters.
struct AugmentParams {
  double scale = 1;        ///< multiplies the 150-px normalising scale
  double tx = 0, ty = 0;   ///< shift in crop pixels
  bool flip = false;
};

/// Draws parameters from `rng` (identity when !options.augment).
AugmentParams sample_augment(const CropOptions& options, std::mt19937_64& rng);

/// The 2×3 affine map from original-image pixels to crop pixels: u = A·[x, y, 1].
struct CropTransform {
  std::array<double, 6> A{1, 0, 0, 0, 1, 0};  ///< row-major [a00 a01 a02; a10 a11 a12]
  int crop_size = 224;
  bool flipped = false;
  /// Image pixels → crop pixels, [..., C ≥ 2] (channels past 2 copied).
  at::Tensor apply(const at::Tensor& points) const;
  /// Crop pixels → image pixels.
  at::Tensor invert(const at::Tensor& points) const;
  /// Crop pixels → normalised [−1, 1] and back.
  at::Tensor to_normalized(const at::Tensor& crop_points) const;
  at::Tensor from_normalized(const at::Tensor& normalized) const;
};

/// The crop of SPEC.md §5 for one sample: box of the visible 2D keypoints (or, with fewer than two
/// visible, the annotation's centre and 200·scale px person size), scaled to `box_diagonal`,
/// centred, then `aug` applied.
CropTransform crop_transform(const Annotation& ann, const CropOptions& options, const AugmentParams& aug);

/// A preprocessed training sample.
struct Sample {
  at::Tensor image;        ///< [3, S, S] float32 RGB
  at::Tensor keypoints2d;  ///< [19, 3] normalised crop coordinates, visibility (flip applied)
  at::Tensor keypoints3d;  ///< [19, 4] (x negated and left/right swapped when flipped)
  at::Tensor pose;         ///< [72] (mirrored when flipped)
  at::Tensor betas;        ///< [10]
  double height = 0;
  bool has_2d = false, has_3d = false, has_smpl = false, has_height = false;
  CropTransform transform;  ///< original image px → crop px
};

/// Crops `image` ([H, W, 3] uint8 RGB, CPU) for `ann` and transforms every label with it.
Sample preprocess(const at::Tensor& image, const Annotation& ann, const CropOptions& options,
                  const AugmentParams& aug = {});

/// Reads an image file as [H, W, 3] uint8 RGB. IoError naming the file (and `what`, e.g. the
/// dataset and sample) when it is missing or cannot be decoded.
at::Tensor read_image(const std::string& path, const std::string& what = "");

/// Loads and preprocesses sample i of `ann`; `rng` drives the augmentation.
Sample load_sample(const Annotations& ann, int64_t i, const CropOptions& options, std::mt19937_64& rng);

}  // namespace smplcap::data
