// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Cropping and augmentation of training samples (SPEC.md §5). The crop itself (geometry, pixel
/// convention, normalised coordinates, ImageNet normalisation) is camera/crop.h, the same one that
/// nets::HmrImpl::predict uses: the image is scaled so that the diagonal of the visible keypoints'
/// box is 150 px, a 224 × 224 crop is taken around the box centre (aspect ratio kept: one uniform
/// scale), then random scale [0.8, 1.25], translation of up to 20 px and a horizontal flip
/// (left/right keypoints swapped, SMPL pose mirrored). The whole chain is one affine map applied to
/// the image and, exactly the same, to the keypoints, so a label stays on the pixel it marks.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <array>
#include <cstdint>
#include <random>
#include <string>

#include "smplcap/camera/crop.h"
#include "smplcap/data/annotations.h"

namespace smplcap::data {

using camera::CropTransform;
/// One draw of the augmentation parameters (camera::CropJitter: scale, tx, ty, flip).
using AugmentParams = camera::CropJitter;

/// How training samples are cropped (`crop`, the one crop options struct) and augmented.
struct SampleOptions {
  /// Crop size, box diagonal and ImageNet normalisation (on by default, as the encoder expects).
  TORCH_ARG(camera::CropOptions, crop) = camera::CropOptions();
  TORCH_ARG(bool, augment) = false;          ///< random scale / translation / flip (training)
  TORCH_ARG(double, scale_min) = 0.8;        ///< random scale range, smallest
  TORCH_ARG(double, scale_max) = 1.25;       ///< random scale range, largest
  /// Random translation, uniform in [0, translate_max] px in a random direction; pixels of a 224 px
  /// crop (SPEC.md §5), scaled with crop().crop_size() like the default box diagonal (20 → 11.4 at 128).
  TORCH_ARG(double, translate_max) = 20;
  TORCH_ARG(double, flip_probability) = 0.5;  ///< horizontal flip probability when augmenting
};

/// Draws parameters from `rng` (identity when !options.augment).
AugmentParams sample_augment(const SampleOptions& options, std::mt19937_64& rng);

/// The crop of SPEC.md §5 for one sample: box of the visible 2D keypoints (or, with fewer than two
/// visible, the annotation's centre and 200·scale px person size), scaled to `box_diagonal`,
/// centred, then `aug` applied.
CropTransform crop_transform(const Annotation& ann, const camera::CropOptions& options, const AugmentParams& aug);

/// A preprocessed training sample.
struct Sample {
  at::Tensor image;        ///< [3, S, S] float32 RGB (camera::crop_image: ImageNet-normalised by default)
  at::Tensor keypoints2d;  ///< [19, 3] normalised crop coordinates, visibility (flip applied)
  at::Tensor keypoints3d;  ///< [19, 4] (x negated and left/right swapped when flipped)
  at::Tensor pose;         ///< [72] (mirrored when flipped)
  at::Tensor betas;        ///< [10]
  double height = 0;
  bool has_2d = false, has_3d = false, has_smpl = false, has_height = false;
  CropTransform transform;  ///< original image px → crop px
};

/// Crops `image` ([H, W, 3] uint8 RGB, CPU) for `ann` and transforms every label with it.
Sample preprocess(const at::Tensor& image, const Annotation& ann, const SampleOptions& options,
                  const AugmentParams& aug = {});

/// Reads an image file as [H, W, 3] uint8 RGB. IoError naming the file (and `what`, e.g. the
/// dataset and sample) when it is missing or cannot be decoded.
at::Tensor read_image(const std::string& path, const std::string& what = "");

/// Loads and preprocesses sample i of `ann`; `rng` drives the augmentation.
Sample load_sample(const Annotations& ann, int64_t i, const SampleOptions& options, std::mt19937_64& rng);

}  // namespace smplcap::data
