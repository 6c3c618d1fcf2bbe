// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The person crop (SPEC.md §5), the one crop that training (data/preprocess, data/loader) and
/// inference (nets::HmrImpl::predict) share: image pixels ⇄ crop pixels ⇄ normalised crop
/// coordinates, and the network input built from an image.
///
/// **Pixel convention** (everywhere in smplcap): pixel (row i, column j) has its centre at
/// (x, y) = (j, i) and covers [j − ½, j + ½] × [i − ½, i + ½] (OpenCV's convention, and the one
/// annotation files use). The same holds in the crop: crop pixel (i, j) is at (u, v) = (j, i).
/// **Normalised crop coordinates** map the crop's outer edges [−½, S − ½] to [−1, 1]:
/// x_n = (2u + 1)/S − 1 (torch grid_sample's `align_corners=False`). These are the coordinates
/// the weak-perspective camera of Eq. (3) predicts (camera/projection.h).
///
/// **Geometry**: the box (of the visible keypoints, or a person box) is scaled so that its
/// diagonal is `box_diagonal` px, with one uniform scale f (aspect ratio kept), and its centre
/// (cx, cy) goes to the crop's centre: u = f·(x − cx) + (S − 1)/2, v = f·(y − cy) + (S − 1)/2.
/// A jitter (training augmentation) multiplies f, shifts by (tx, ty) crop pixels and mirrors
/// (u ← S − 1 − u). The whole chain is one affine map, applied the same way to pixels and labels.
///
/// **Framing at any input size**: SPEC.md §5's numbers are HMR's at S = 224 (box diagonal 150 px,
/// translation up to 20 px). By default (`box_diagonal` = 0) the diagonal is the same fraction of
/// the crop at every S, kBoxDiagonalFraction · S = 150/224 · S (85.7 px at 128), so a network
/// trained and run at 128 px sees the body as HMR does at 224: a standing subject with the arms
/// down (box ≈ 1.04 × the body's height) fills about 64 % of the crop's height. (A fixed 150 px at
/// 128 put the ankles outside the crop in 42 % of the slow task's frames.) Training
/// (data::SampleOptions, whose translation scales the same way) and inference (nets::HmrImpl::predict,
/// video::capture) both resolve it through box_diagonal_px().
///
/// Example:
/// \code
///   smplcap::camera::CropOptions opt;                          // 224 px, 150 px diagonal, ImageNet
///   auto box = smplcap::camera::keypoint_box(keypoints);         // [x0, y0, x1, y1] of visible points
///   auto t = smplcap::camera::crop_transform_for_box(*box, opt);
///   at::Tensor input = smplcap::camera::crop_image(image_rgb, t, opt);  // [3, 224, 224] float32
///   at::Tensor px = t.normalized_to_image(projected);            // network output → image pixels
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>
#include <string>

namespace smplcap::camera {

/// The crop's size, scale and pixel normalisation: the one options struct of the crop, used by
/// data (training) and nets (predict).
struct CropOptions {
  /// S: the square crop's side in pixels (the network input size).
  TORCH_ARG(int64_t, crop_size) = 224;
  /// The box diagonal after scaling, in crop pixels; 0 (the default) = kBoxDiagonalFraction ·
  /// crop_size, SPEC.md §5's 150 px at 224 kept as the same fraction at any crop size.
  TORCH_ARG(double, box_diagonal) = 0.0;
  /// Subtract the ImageNet mean and divide by its std per channel, as the ResNet encoder expects
  /// (else RGB in [0, 1]).
  TORCH_ARG(bool, imagenet_normalize) = true;
};

/// SPEC.md §5's framing as a fraction of the crop side: the box diagonal is 150 px of a 224 px crop.
constexpr double kBoxDiagonalFraction = 150.0 / 224.0;
/// The crop side SPEC.md §5's pixel numbers (box diagonal 150, translation 20) refer to.
constexpr int64_t kReferenceCropSize = 224;

/// The box diagonal `options` crops to, in crop pixels: options.box_diagonal() when > 0, else
/// kBoxDiagonalFraction · crop_size (150 at 224, 85.71 at 128). ConfigError when negative or not finite.
double box_diagonal_px(const CropOptions& options);

/// ImageNet normalisation constants (RGB) used by torchvision.
constexpr float kImagenetMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kImagenetStd[3] = {0.229f, 0.224f, 0.225f};

/// One draw of the training augmentation (identity by default).
struct CropJitter {
  double scale = 1;       ///< multiplies the box-diagonal scale f
  double tx = 0, ty = 0;  ///< shift in crop pixels
  bool flip = false;      ///< mirror horizontally (u ← S − 1 − u)
};

/// The affine map from image pixels to crop pixels, u = A·[x, y, 1], and the conversions around
/// it. Point tensors are [..., C ≥ 2] (x, y first; channels past 2 are copied unchanged).
struct CropTransform {
  std::array<double, 6> A{1, 0, 0, 0, 1, 0};  ///< row-major [a00 a01 a02; a10 a11 a12]
  int64_t crop_size = 224;
  bool flipped = false;

  /// Image pixels → crop pixels.
  at::Tensor image_to_crop(const at::Tensor& points) const;
  /// Crop pixels → image pixels.
  at::Tensor crop_to_image(const at::Tensor& points) const;
  /// Crop pixels → normalised [−1, 1].
  at::Tensor crop_to_normalized(const at::Tensor& crop_points) const;
  /// Normalised [−1, 1] → crop pixels.
  at::Tensor normalized_to_crop(const at::Tensor& normalized) const;
  /// Image pixels → normalised crop coordinates.
  at::Tensor image_to_normalized(const at::Tensor& points) const;
  /// Normalised crop coordinates → image pixels (e.g. projected keypoints back onto the image).
  at::Tensor normalized_to_image(const at::Tensor& normalized) const;
  /// The map normalised → image pixels as a 2×3 matrix, row-major: x_img = M[:, :2]·x_n + M[:, 2]
  /// (the `crop_to_image` of capture results).
  std::array<double, 6> normalized_to_image_matrix() const;
};

/// An axis-aligned box in image pixels.
struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// A person box given as {x, y, w, h} (top-left corner and size, pixels; keypoints::DetectOptions and
/// video::TrackOptions' `person`) as a Box (x0, y0, x1, y1); none for an empty vector; ConfigError
/// naming `what` for another size, non-finite values or w, h ≤ 0.
std::optional<Box> person_box(const std::vector<double>& person, const std::string& what = "person");

/// The box of the usable keypoints of `keypoints` [K, 2] or [K, ≥3] (x, y[, confidence]): a point
/// counts when its confidence is > `min_confidence` (with a third channel), both coordinates are
/// finite and it is not exactly (0, 0) (the "missing" marker). Empty when fewer than two points
/// count or the box is a single point.
std::optional<Box> keypoint_box(const at::Tensor& keypoints, double min_confidence = 0.0);
/// The same on a raw row-major array of `count` points of `stride` floats (x, y, confidence, ...).
std::optional<Box> keypoint_box(const float* keypoints, int64_t count, int64_t stride, double min_confidence = 0.0);

/// Per-frame boxes of a keypoint sequence: [N, 4] float64 x0, y0, x1, y1 of each frame's
/// keypoint_box (`keypoints` [N, J, 3], points with confidence > `min_confidence`). A frame without
/// a box takes the nearest frame's box (held; the later one on a tie); all rows NaN when no frame
/// has one.
at::Tensor keypoint_boxes(const at::Tensor& keypoints, double min_confidence = 0.05);

/// Crop transforms [N, 2, 3] float64 of boxes [N, 4]: each row the normalized_to_image matrix of
/// crop_transform_for_box with box_diagonal = `target_diagonal` (0 = scaled with the crop,
/// box_diagonal_px) and crop_size = `crop_size`, i.e. x_img = A[:, :2]·x_norm + A[:, 2] for
/// normalised crop coordinates x_norm. NaN rows for NaN boxes (keypoint_boxes' frames without any box).
at::Tensor crop_transforms(const at::Tensor& boxes, double target_diagonal = 0.0, int64_t crop_size = 224);
/// The same crops as CropTransform objects (for crop_image), one per box; std::nullopt for a NaN box.
std::vector<std::optional<CropTransform>> box_crop_transforms(const at::Tensor& boxes, const CropOptions& options);
/// The [N, 2, 3] float64 normalized_to_image matrices of `transforms` (NaN rows for std::nullopt).
at::Tensor normalized_to_image_matrices(const std::vector<std::optional<CropTransform>>& transforms);

/// The whole image taken as one square crop, the fallback of a result that has no crop: the
/// crop_to_image matrix [2, 3] float64 of a crop of side max(W, H) px about the image's centre
/// ((W − 1)/2, (H − 1)/2) in the pixel convention above, x_img = max(W, H)/2 · x_norm + (W − 1)/2
/// (= crop_transform about that centre, normalized_to_image). ConfigError unless W, H > 0.
at::Tensor whole_image_crop_to_image(int64_t width, int64_t height);
/// The image's centre in the pixel convention above, ((W − 1)/2, (H − 1)/2): the principal point of
/// a centred camera, as the synthetic renderer and whole_image_crop_to_image take it.
std::array<double, 2> image_centre(int64_t width, int64_t height);

/// Maps normalised crop points [N, P, 2] to image pixels with `crop_to_image` [N, 2, 3] (one
/// crop_transforms row per frame); the result has the points' dtype.
at::Tensor crop_to_image_points(const at::Tensor& points, const at::Tensor& crop_to_image);
/// The inverse: image pixels [N, P, 2] → normalised crop coordinates.
at::Tensor image_to_crop_points(const at::Tensor& points, const at::Tensor& crop_to_image);

/// The crop around centre (cx, cy) whose `diagonal` (image px) is scaled to box_diagonal_px(options),
/// then `jitter` applied (see the file comment for the formula).
CropTransform crop_transform(double cx, double cy, double diagonal, const CropOptions& options,
                             const CropJitter& jitter = {});
/// crop_transform for a box: centre and diagonal of `box`. ConfigError when the box is empty.
CropTransform crop_transform_for_box(const Box& box, const CropOptions& options, const CropJitter& jitter = {});

/// Builds the network input: samples `image` through `t` (bilinear between pixel centres, zero
/// outside the image) into [3, S, S] float32 RGB in [0, 1], ImageNet-normalised when
/// options.imagenet_normalize. `image`: uint8 [H, W, 3] RGB (values / 255), or float [3, H, W] RGB
/// in [0, 1]; CPU or not (computed on the CPU, returned on the CPU).
at::Tensor crop_image(const at::Tensor& image, const CropTransform& t, const CropOptions& options);
/// crop_image on a raw uint8 RGB image (rows `row_stride` bytes apart) into `out` [3, S, S].
void crop_image_rgb8(const uint8_t* rgb, int64_t height, int64_t width, int64_t row_stride, const CropTransform& t,
                     const CropOptions& options, float* out);

}  // namespace smplcap::camera
