// SPDX-License-Identifier: BSD-3-Clause
// The person crop shared by training and inference (SPEC.md §5); conventions in camera/crop.h.
#include "smplcap/camera/crop.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "smplcap/core/error.h"

namespace smplcap::camera {

namespace {
// out[..., 0:2] = M·[x, y, 1] for a row-major 2×3 M; channels past 2 copied.
at::Tensor affine(const at::Tensor& pts, const std::array<double, 6>& M) {
  SMPLCAP_CHECK(pts.dim() >= 1 && pts.size(-1) >= 2, ConfigError, "crop: points must be [..., C >= 2], got ",
                pts.sizes());
  at::Tensor out = pts.clone();
  at::Tensor x = pts.select(-1, 0), y = pts.select(-1, 1);
  out.select(-1, 0).copy_(x * M[0] + y * M[1] + M[2]);
  out.select(-1, 1).copy_(x * M[3] + y * M[4] + M[5]);
  return out;
}

std::array<double, 6> inverse(const std::array<double, 6>& A) {
  const double det = A[0] * A[4] - A[1] * A[3];
  SMPLCAP_CHECK(std::abs(det) > 0, ConfigError, "crop transform is singular");
  const double i00 = A[4] / det, i01 = -A[1] / det, i10 = -A[3] / det, i11 = A[0] / det;
  return {i00, i01, -(i00 * A[2] + i01 * A[5]), i10, i11, -(i10 * A[2] + i11 * A[5])};
}
}  // namespace

at::Tensor CropTransform::image_to_crop(const at::Tensor& p) const { return affine(p, A); }

at::Tensor CropTransform::crop_to_image(const at::Tensor& p) const { return affine(p, inverse(A)); }

at::Tensor CropTransform::crop_to_normalized(const at::Tensor& p) const {
  const double S = static_cast<double>(crop_size);
  return affine(p, {2 / S, 0, 1 / S - 1, 0, 2 / S, 1 / S - 1});
}

at::Tensor CropTransform::normalized_to_crop(const at::Tensor& n) const {
  const double S = static_cast<double>(crop_size);
  return affine(n, {S / 2, 0, (S - 1) / 2, 0, S / 2, (S - 1) / 2});
}

at::Tensor CropTransform::image_to_normalized(const at::Tensor& p) const {
  return crop_to_normalized(image_to_crop(p));
}

at::Tensor CropTransform::normalized_to_image(const at::Tensor& n) const { return affine(n, normalized_to_image_matrix()); }

std::array<double, 6> CropTransform::normalized_to_image_matrix() const {
  // x_img = Ainv·[u, v, 1], u = (S/2)·x_n + (S − 1)/2.
  const auto I = inverse(A);
  const double h = crop_size / 2.0, c = (crop_size - 1) / 2.0;
  return {I[0] * h, I[1] * h, I[0] * c + I[1] * c + I[2], I[3] * h, I[4] * h, I[3] * c + I[4] * c + I[5]};
}

std::optional<Box> keypoint_box(const float* kp, int64_t count, int64_t stride, double min_confidence) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  int64_t n = 0;
  for (int64_t k = 0; k < count; ++k) {
    const float* p = kp + k * stride;
    if (stride >= 3 && !(p[2] > min_confidence)) continue;
    if (p[0] == 0 && p[1] == 0) continue;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) continue;
    ++n;
    x0 = std::min<double>(x0, p[0]), x1 = std::max<double>(x1, p[0]);
    y0 = std::min<double>(y0, p[1]), y1 = std::max<double>(y1, p[1]);
  }
  if (n < 2 || (x1 - x0) + (y1 - y0) <= 1e-6) return std::nullopt;
  return Box{x0, y0, x1, y1};
}

std::optional<Box> keypoint_box(const at::Tensor& keypoints, double min_confidence) {
  SMPLCAP_CHECK(keypoints.dim() == 2 && keypoints.size(1) >= 2, ConfigError,
                "keypoints must be [K, 2] or [K, 3] (x, y[, confidence]), got ", keypoints.sizes());
  at::Tensor k = keypoints.to(at::kCPU, at::kFloat).contiguous();
  return keypoint_box(k.data_ptr<float>(), k.size(0), k.size(1), min_confidence);
}

at::Tensor keypoint_boxes(const at::Tensor& keypoints, double min_confidence) {
  SMPLCAP_CHECK(keypoints.defined() && keypoints.dim() == 3 && keypoints.size(2) == 3, ConfigError,
                "keypoint_boxes: keypoints must be [N, J, 3] (x, y, confidence), got ",
                keypoints.defined() ? smplcap::str(keypoints.sizes()) : std::string("an undefined tensor"));
  const at::Tensor k = keypoints.to(at::kCPU, at::kFloat).contiguous();
  const int64_t N = k.size(0), J = k.size(1);
  at::Tensor out = at::full({N, 4}, std::numeric_limits<double>::quiet_NaN(), at::kDouble);
  double* o = out.data_ptr<double>();
  std::vector<int64_t> have;
  for (int64_t t = 0; t < N; ++t)
    if (auto b = keypoint_box(k.data_ptr<float>() + t * J * 3, J, 3, min_confidence)) {
      o[4 * t] = b->x0, o[4 * t + 1] = b->y0, o[4 * t + 2] = b->x1, o[4 * t + 3] = b->y1;
      have.push_back(t);
    }
  if (have.empty()) return out;
  // Hold the nearest frame's box where there is none (the later on a tie).
  size_t i = 0;
  for (int64_t t = 0; t < N; ++t) {
    while (i + 1 < have.size() && std::llabs(have[i + 1] - t) <= std::llabs(have[i] - t)) ++i;
    if (have[i] != t) std::copy(o + 4 * have[i], o + 4 * have[i] + 4, o + 4 * t);
  }
  return out;
}

std::vector<std::optional<CropTransform>> box_crop_transforms(const at::Tensor& boxes, const CropOptions& options) {
  SMPLCAP_CHECK(boxes.defined() && boxes.dim() == 2 && boxes.size(1) == 4, ConfigError,
                "crop_transforms: boxes must be [N, 4] (x0, y0, x1, y1), got ",
                boxes.defined() ? smplcap::str(boxes.sizes()) : std::string("an undefined tensor"));
  const at::Tensor b = boxes.to(at::kCPU, at::kDouble).contiguous();
  const double* p = b.data_ptr<double>();
  std::vector<std::optional<CropTransform>> out(static_cast<size_t>(b.size(0)));
  for (auto& t : out) {
    const double d = std::hypot(p[2] - p[0], p[3] - p[1]);
    if (std::isfinite(d) && std::isfinite(p[0] + p[1]))  // else no box (keypoint_boxes' NaN rows)
      t = crop_transform(0.5 * (p[0] + p[2]), 0.5 * (p[1] + p[3]), std::max(d, 1e-6), options);
    p += 4;
  }
  return out;
}

at::Tensor normalized_to_image_matrices(const std::vector<std::optional<CropTransform>>& transforms) {
  at::Tensor A = at::full({static_cast<int64_t>(transforms.size()), 2, 3}, std::numeric_limits<double>::quiet_NaN(),
                          at::kDouble);
  double* a = A.data_ptr<double>();
  for (const auto& t : transforms) {
    if (t) {
      const auto M = t->normalized_to_image_matrix();
      std::copy(M.begin(), M.end(), a);
    }
    a += 6;
  }
  return A;
}

at::Tensor crop_transforms(const at::Tensor& boxes, double target_diagonal, int64_t crop_size) {
  return normalized_to_image_matrices(
      box_crop_transforms(boxes, CropOptions().crop_size(crop_size).box_diagonal(target_diagonal)));
}

namespace {
void check_points_and_transforms(const char* what, const at::Tensor& points, const at::Tensor& A) {
  SMPLCAP_CHECK(points.defined() && A.defined() && points.dim() == 3 && points.size(-1) == 2 && A.dim() == 3 &&
                    A.size(0) == points.size(0) && A.size(1) == 2 && A.size(2) == 3,
                ConfigError, what, ": points [N, P, 2] and transforms [N, 2, 3], got ",
                points.defined() ? smplcap::str(points.sizes()) : std::string("undefined"), " and ",
                A.defined() ? smplcap::str(A.sizes()) : std::string("undefined"));
}
}  // namespace

std::array<double, 2> image_centre(int64_t width, int64_t height) {
  return {0.5 * static_cast<double>(width - 1), 0.5 * static_cast<double>(height - 1)};
}

at::Tensor whole_image_crop_to_image(int64_t width, int64_t height) {
  SMPLCAP_CHECK(width > 0 && height > 0, ConfigError, "whole_image_crop_to_image: the image size must be positive, got ",
                width, " x ", height);
  const double half = 0.5 * static_cast<double>(std::max(width, height));
  const auto c = image_centre(width, height);
  return torch::tensor({half, 0.0, c[0], 0.0, half, c[1]}, at::kDouble).view({2, 3});
}

at::Tensor crop_to_image_points(const at::Tensor& points, const at::Tensor& A) {
  check_points_and_transforms("crop_to_image_points", points, A);
  const at::Tensor Ad = A.to(at::kDouble);
  const at::Tensor out = at::matmul(points.to(at::kDouble), Ad.narrow(2, 0, 2).transpose(1, 2)) + Ad.select(2, 2).unsqueeze(1);
  return out.to(points.scalar_type());
}

at::Tensor image_to_crop_points(const at::Tensor& points, const at::Tensor& A) {
  check_points_and_transforms("image_to_crop_points", points, A);
  const at::Tensor Ad = A.to(at::kDouble);
  const at::Tensor p = points.to(at::kDouble) - Ad.select(2, 2).unsqueeze(1);
  const at::Tensor out = at::matmul(p, at::inverse(Ad.narrow(2, 0, 2)).transpose(1, 2));
  return out.to(points.scalar_type());
}

double box_diagonal_px(const CropOptions& o) {
  SMPLCAP_CHECK(o.crop_size() > 0, ConfigError, "crop_size must be > 0, got ", o.crop_size());
  SMPLCAP_CHECK(std::isfinite(o.box_diagonal()) && o.box_diagonal() >= 0, ConfigError,
                "box_diagonal must be > 0 (or 0: scaled with the crop size), got ", o.box_diagonal());
  return o.box_diagonal() > 0 ? o.box_diagonal() : kBoxDiagonalFraction * static_cast<double>(o.crop_size());
}

CropTransform crop_transform(double cx, double cy, double diagonal, const CropOptions& o, const CropJitter& j) {
  SMPLCAP_CHECK(diagonal > 1e-6 && std::isfinite(diagonal), ConfigError, "the person box is empty (diagonal ",
                diagonal, " px)");
  const double f = box_diagonal_px(o) / diagonal * j.scale;
  const double half = 0.5 * static_cast<double>(o.crop_size() - 1);
  CropTransform t;
  t.crop_size = o.crop_size();
  t.flipped = j.flip;
  // u = f·(x − cx) + (S − 1)/2 + tx; flipped: u' = (S − 1) − u.
  double a00 = f, a02 = -f * cx + half + j.tx;
  if (j.flip) {
    a00 = -a00;
    a02 = static_cast<double>(o.crop_size() - 1) - a02;
  }
  t.A = {a00, 0, a02, 0, f, -f * cy + half + j.ty};
  return t;
}

CropTransform crop_transform_for_box(const Box& b, const CropOptions& o, const CropJitter& j) {
  return crop_transform(0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1), std::hypot(b.x1 - b.x0, b.y1 - b.y0), o, j);
}

namespace {
// Samples `get(c, y, x)` (integer pixel centres; zero outside [0, W) × [0, H)) bilinearly through the
// inverse of t, for every crop pixel; `scale` turns the pixel type into [0, 1].
template <typename Get>
void sample_crop(Get get, int64_t H, int64_t W, const CropTransform& t, const CropOptions& o, float scale, float* out) {
  const int64_t S = o.crop_size();
  const auto I = inverse(t.A);
  float mean[3] = {0, 0, 0}, inv_std[3] = {1, 1, 1};
  if (o.imagenet_normalize())
    for (int c = 0; c < 3; ++c) mean[c] = kImagenetMean[c], inv_std[c] = 1.f / kImagenetStd[c];
  for (int64_t i = 0; i < S; ++i) {
    for (int64_t j = 0; j < S; ++j) {
      const double x = I[0] * j + I[1] * i + I[2], y = I[3] * j + I[4] * i + I[5];
      const double fx0 = std::floor(x), fy0 = std::floor(y);
      float v[3] = {0, 0, 0};
      if (fx0 >= -1 && fy0 >= -1 && fx0 < W && fy0 < H) {
        const int64_t x0 = static_cast<int64_t>(fx0), y0 = static_cast<int64_t>(fy0);
        const double ax = x - fx0, ay = y - fy0;
        const double w[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
        const int64_t xs[4] = {x0, x0 + 1, x0, x0 + 1}, ys[4] = {y0, y0, y0 + 1, y0 + 1};
        for (int c = 0; c < 3; ++c) {
          double acc = 0;
          for (int q = 0; q < 4; ++q)
            if (xs[q] >= 0 && xs[q] < W && ys[q] >= 0 && ys[q] < H) acc += w[q] * get(c, ys[q], xs[q]);
          v[c] = static_cast<float>(acc) * scale;
        }
      }
      for (int c = 0; c < 3; ++c) out[(c * S + i) * S + j] = (v[c] - mean[c]) * inv_std[c];
    }
  }
}
}  // namespace

void crop_image_rgb8(const uint8_t* rgb, int64_t H, int64_t W, int64_t row_stride, const CropTransform& t,
                     const CropOptions& o, float* out) {
  SMPLCAP_CHECK(t.crop_size == o.crop_size(), ConfigError, "crop transform is for ", t.crop_size,
                " px, the options ask for ", o.crop_size());
  sample_crop([&](int c, int64_t y, int64_t x) -> double { return rgb[y * row_stride + 3 * x + c]; }, H, W, t, o,
              1.f / 255.f, out);
}

at::Tensor crop_image(const at::Tensor& image, const CropTransform& t, const CropOptions& o) {
  const int64_t S = o.crop_size();
  at::Tensor out = at::empty({3, S, S}, at::kFloat);
  if (image.scalar_type() == at::kByte) {
    SMPLCAP_CHECK(image.dim() == 3 && image.size(2) == 3, ConfigError, "uint8 images must be [H, W, 3] RGB, got ",
                  image.sizes());
    at::Tensor img = image.cpu().contiguous();
    crop_image_rgb8(img.data_ptr<uint8_t>(), img.size(0), img.size(1), img.size(1) * 3, t, o, out.data_ptr<float>());
    return out;
  }
  SMPLCAP_CHECK(image.dim() == 3 && image.size(0) == 3 && image.is_floating_point(), ConfigError,
                "images must be uint8 [H, W, 3] RGB or float [3, H, W] RGB in [0, 1], got ", image.sizes(), " ",
                image.scalar_type());
  SMPLCAP_CHECK(t.crop_size == S, ConfigError, "crop transform is for ", t.crop_size, " px, the options ask for ", S);
  at::Tensor img = image.to(at::kCPU, at::kFloat).contiguous();
  // Units: float images are RGB in [0, 1]. Above kMaxFloatPixel they are almost surely 0..255 values.
  constexpr double kMaxFloatPixel = 1.5;
  if (img.numel() > 0) {
    const double hi = img.max().item<double>();
    SMPLCAP_CHECK(!(hi > kMaxFloatPixel), ConfigError, "crop_image: float images are RGB in [0, 1], this one reaches ", hi,
                  ": values in 0..255? Divide by 255, or pass the uint8 [H, W, 3] image as read_image gives it");
  }
  const float* p = img.data_ptr<float>();
  const int64_t H = img.size(1), W = img.size(2);
  sample_crop([&](int c, int64_t y, int64_t x) -> double { return p[(c * H + y) * W + x]; }, H, W, t, o, 1.f,
              out.data_ptr<float>());
  return out;
}

std::optional<Box> person_box(const std::vector<double>& p, const std::string& what) {
  if (p.empty()) return std::nullopt;
  SMPLCAP_CHECK(p.size() == 4, ConfigError, what, ": expected 4 numbers x, y, w, h (a box around the person in the "
                "first frame, pixels), got ", p.size());
  for (double v : p) SMPLCAP_CHECK(std::isfinite(v), ConfigError, what, ": x, y, w, h must be finite, got ", v);
  SMPLCAP_CHECK(p[2] > 0 && p[3] > 0, ConfigError, what, ": width and height must be > 0 pixels, got ", p[2], " x ",
                p[3], " (x, y, w, h: top-left corner and size)");
  return Box{p[0], p[1], p[0] + p[2], p[1] + p[3]};
}

}  // namespace smplcap::camera
