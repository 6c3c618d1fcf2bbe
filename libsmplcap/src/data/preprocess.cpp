// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/data/preprocess.h"

#include <torch/torch.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "preprocess_impl.h"
#include "smplcap/core/error.h"
#include "smplcap/data/joints.h"

namespace smplcap::data {

AugmentParams sample_augment(const CropOptions& o, std::mt19937_64& rng) {
  AugmentParams p;
  if (!o.augment) return p;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  p.scale = o.scale_min + (o.scale_max - o.scale_min) * u01(rng);
  // Translation of length uniform in [0, max] in a uniformly random direction.
  double r = o.translate_max * u01(rng), phi = 2 * M_PI * u01(rng);
  p.tx = r * std::cos(phi);
  p.ty = r * std::sin(phi);
  p.flip = u01(rng) < o.flip_probability;
  return p;
}

at::Tensor CropTransform::apply(const at::Tensor& pts) const {
  at::Tensor out = pts.clone();
  at::Tensor x = pts.select(-1, 0), y = pts.select(-1, 1);
  out.select(-1, 0).copy_(x * A[0] + y * A[1] + A[2]);
  out.select(-1, 1).copy_(x * A[3] + y * A[4] + A[5]);
  return out;
}

at::Tensor CropTransform::invert(const at::Tensor& pts) const {
  const double det = A[0] * A[4] - A[1] * A[3];
  const double i00 = A[4] / det, i01 = -A[1] / det, i10 = -A[3] / det, i11 = A[0] / det;
  at::Tensor out = pts.clone();
  at::Tensor u = pts.select(-1, 0) - A[2], v = pts.select(-1, 1) - A[5];
  out.select(-1, 0).copy_(u * i00 + v * i01);
  out.select(-1, 1).copy_(u * i10 + v * i11);
  return out;
}

at::Tensor CropTransform::to_normalized(const at::Tensor& p) const {
  at::Tensor out = p.clone();
  out.narrow(-1, 0, 2).copy_((p.narrow(-1, 0, 2) * 2 + 1) / crop_size - 1);
  return out;
}

at::Tensor CropTransform::from_normalized(const at::Tensor& n) const {
  at::Tensor out = n.clone();
  out.narrow(-1, 0, 2).copy_(((n.narrow(-1, 0, 2) + 1) * crop_size - 1) / 2);
  return out;
}

namespace detail {

CropTransform crop_transform_raw(const float* kp, int stride, int nkp, const double center[2], double scale,
                                 const CropOptions& o, const AugmentParams& aug) {
  double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
  int nvis = 0;
  for (int k = 0; k < nkp; ++k) {
    const float* p = kp + k * stride;
    if (p[2] <= 0) continue;
    ++nvis;
    x0 = std::min<double>(x0, p[0]), x1 = std::max<double>(x1, p[0]);
    y0 = std::min<double>(y0, p[1]), y1 = std::max<double>(y1, p[1]);
  }
  double cx, cy, diag;
  if (nvis >= 2 && (x1 - x0) + (y1 - y0) > 1e-6) {
    cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    diag = std::hypot(x1 - x0, y1 - y0);
  } else {
    // No usable keypoint box: the file's person box (200·scale px side) stands in.
    SMPLCAP_CHECK(scale > 0, FormatError, "sample has neither two visible keypoints nor a person scale");
    cx = center[0], cy = center[1];
    diag = 200.0 * scale;
  }
  const double f = o.box_diagonal / diag * aug.scale;
  const double half = 0.5 * (o.crop_size - 1);
  CropTransform t;
  t.crop_size = o.crop_size;
  t.flipped = aug.flip;
  // u = f·(x − cx) + half + tx; flipped: u' = (S − 1) − u.
  double a00 = f, a02 = -f * cx + half + aug.tx;
  if (aug.flip) {
    a00 = -a00;
    a02 = (o.crop_size - 1) - a02;
  }
  t.A = {a00, 0, a02, 0, f, -f * cy + half + aug.ty};
  return t;
}

void warp_to_chw(const cv::Mat& rgb, const CropTransform& t, const CropOptions& o, float* out) {
  const int S = o.crop_size;
  cv::Mat M(2, 3, CV_64F, const_cast<double*>(t.A.data()));
  cv::Mat crop;
  cv::warpAffine(rgb, crop, M, cv::Size(S, S), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
  static const float mean[3] = {0.485f, 0.456f, 0.406f}, stdv[3] = {0.229f, 0.224f, 0.225f};
  for (int c = 0; c < 3; ++c) {
    const float m = o.imagenet_normalize ? mean[c] : 0.f, s = o.imagenet_normalize ? 1.f / stdv[c] : 1.f;
    float* dst = out + static_cast<size_t>(c) * S * S;
    for (int i = 0; i < S; ++i) {
      const uint8_t* row = crop.ptr<uint8_t>(i);
      for (int j = 0; j < S; ++j) dst[i * S + j] = (row[3 * j + c] * (1.f / 255.f) - m) * s;
    }
  }
}

void transform_labels(const Annotation& ann, const CropTransform& t, float* kp2d, float* kp3d, float* pose) {
  // 2D: crop pixels via A (the flip is inside A), then normalised; permutation swaps L/R labels.
  at::Tensor k2 = ann.keypoints2d.to(torch::kFloat).contiguous();
  at::Tensor k3 = ann.keypoints3d.to(torch::kFloat).contiguous();
  const float* a = k2.data_ptr<float>();
  const float* b = k3.data_ptr<float>();
  const auto& perm = flip_permutation();
  const int S = t.crop_size;
  for (int k = 0; k < kNumKeypoints; ++k) {
    const int s = t.flipped ? perm[k] : k;
    const float* p = a + 3 * s;
    if (p[2] > 0) {
      double u = t.A[0] * p[0] + t.A[1] * p[1] + t.A[2];
      double v = t.A[3] * p[0] + t.A[4] * p[1] + t.A[5];
      kp2d[3 * k] = static_cast<float>((2 * u + 1) / S - 1);
      kp2d[3 * k + 1] = static_cast<float>((2 * v + 1) / S - 1);
      kp2d[3 * k + 2] = 1;
    } else {
      kp2d[3 * k] = kp2d[3 * k + 1] = kp2d[3 * k + 2] = 0;
    }
    const float* q = b + 4 * s;
    kp3d[4 * k] = t.flipped ? -q[0] : q[0];
    kp3d[4 * k + 1] = q[1];
    kp3d[4 * k + 2] = q[2];
    kp3d[4 * k + 3] = q[3];
  }
  at::Tensor p = ann.pose.to(torch::kFloat).contiguous();
  if (t.flipped) p = flip_smpl_pose(p).contiguous();
  std::memcpy(pose, p.data_ptr<float>(), 72 * sizeof(float));
}

cv::Mat imread_rgb(const std::string& path, const std::string& what) {
  cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  SMPLCAP_CHECK(!bgr.empty(), IoError, what.empty() ? std::string() : what + ": ", "cannot read image ", path);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

}  // namespace detail

CropTransform crop_transform(const Annotation& ann, const CropOptions& options, const AugmentParams& aug) {
  at::Tensor k2 = ann.keypoints2d.to(torch::kFloat).contiguous();
  SMPLCAP_CHECK(k2.dim() == 2 && k2.size(1) == 3, ConfigError, "keypoints2d must be [K, 3], got ", k2.sizes());
  return detail::crop_transform_raw(k2.data_ptr<float>(), 3, static_cast<int>(k2.size(0)), ann.center, ann.scale,
                                    options, aug);
}

namespace {
Sample make_sample(const cv::Mat& rgb, const Annotation& ann, const CropOptions& o, const AugmentParams& aug) {
  Sample s;
  s.transform = crop_transform(ann, o, aug);
  s.image = torch::empty({3, o.crop_size, o.crop_size});
  detail::warp_to_chw(rgb, s.transform, o, s.image.data_ptr<float>());
  s.keypoints2d = torch::empty({kNumKeypoints, 3});
  s.keypoints3d = torch::empty({kNumKeypoints, 4});
  s.pose = torch::empty({72});
  detail::transform_labels(ann, s.transform, s.keypoints2d.data_ptr<float>(), s.keypoints3d.data_ptr<float>(),
                           s.pose.data_ptr<float>());
  s.betas = ann.betas.to(torch::kFloat).clone();
  s.height = ann.height;
  s.has_2d = ann.has_2d, s.has_3d = ann.has_3d, s.has_smpl = ann.has_smpl, s.has_height = ann.has_height;
  return s;
}
}  // namespace

Sample preprocess(const at::Tensor& image, const Annotation& ann, const CropOptions& options, const AugmentParams& aug) {
  SMPLCAP_CHECK(image.dim() == 3 && image.size(2) == 3 && image.scalar_type() == torch::kUInt8, ConfigError,
                "preprocess: image must be [H, W, 3] uint8 RGB, got ", image.sizes(), " ", image.scalar_type());
  at::Tensor img = image.cpu().contiguous();
  cv::Mat rgb(static_cast<int>(img.size(0)), static_cast<int>(img.size(1)), CV_8UC3, img.data_ptr<uint8_t>());
  return make_sample(rgb, ann, options, aug);
}

at::Tensor read_image(const std::string& path, const std::string& what) {
  cv::Mat rgb = detail::imread_rgb(path, what);
  at::Tensor t = torch::empty({rgb.rows, rgb.cols, 3}, torch::kUInt8);
  for (int i = 0; i < rgb.rows; ++i)
    std::memcpy(t.data_ptr<uint8_t>() + static_cast<size_t>(i) * rgb.cols * 3, rgb.ptr(i), static_cast<size_t>(rgb.cols) * 3);
  return t;
}

Sample load_sample(const Annotations& anns, int64_t i, const CropOptions& options, std::mt19937_64& rng) {
  Annotation ann = anns.at(i);
  cv::Mat rgb = detail::imread_rgb(ann.image_path, str(anns.source, ": sample ", i));
  return make_sample(rgb, ann, options, sample_augment(options, rng));
}

}  // namespace smplcap::data
