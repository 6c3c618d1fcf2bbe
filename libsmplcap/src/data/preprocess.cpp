// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/data/preprocess.h"

#include <torch/types.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "preprocess_impl.h"
#include "io/image_cv.h"
#include "smplcap/core/error.h"
#include "smplcap/io/image.h"
#include "smplcap/body/joint_sets.h"

namespace smplcap::data {

AugmentParams sample_augment(const SampleOptions& o, std::mt19937_64& rng) {
  AugmentParams p;
  if (!o.augment()) return p;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  p.scale = o.scale_min() + (o.scale_max() - o.scale_min()) * u01(rng);
  // Translation of length uniform in [0, max] in a uniformly random direction; max is in pixels of
  // a 224 px crop (SPEC.md §5), scaled with the crop as the box diagonal is (camera/crop.h).
  const double px = static_cast<double>(o.crop().crop_size()) / static_cast<double>(camera::kReferenceCropSize);
  double r = o.translate_max() * px * u01(rng), phi = 2 * M_PI * u01(rng);
  p.tx = r * std::cos(phi);
  p.ty = r * std::sin(phi);
  p.flip = u01(rng) < o.flip_probability();
  return p;
}

namespace detail {

CropTransform crop_transform_raw(const float* kp, int stride, int nkp, const double center[2], double scale,
                                 const camera::CropOptions& o, const AugmentParams& aug) {
  if (auto box = camera::keypoint_box(kp, nkp, stride)) return camera::crop_transform_for_box(*box, o, aug);
  // No usable keypoint box: the file's person box (200·scale px side) stands in.
  SMPLCAP_CHECK(scale > 0, FormatError, "sample has neither two visible keypoints nor a person scale");
  return camera::crop_transform(center[0], center[1], 200.0 * scale, o, aug);
}

void warp_to_chw(const cv::Mat& rgb, const CropTransform& t, const camera::CropOptions& o, float* out) {
  SMPLCAP_CHECK(rgb.type() == CV_8UC3, ConfigError, "warp_to_chw: image must be 8-bit RGB");
  camera::crop_image_rgb8(rgb.ptr<uint8_t>(0), rgb.rows, rgb.cols, static_cast<int64_t>(rgb.step[0]), t, o, out);
}

void transform_labels(const Annotation& ann, const CropTransform& t, float* kp2d, float* kp3d, float* pose) {
  // 2D: crop pixels via A (the flip is inside A), then normalised; permutation swaps L/R labels.
  at::Tensor k2 = ann.keypoints2d.to(torch::kFloat).contiguous();
  at::Tensor k3 = ann.keypoints3d.to(torch::kFloat).contiguous();
  const float* a = k2.data_ptr<float>();
  const float* b = k3.data_ptr<float>();
  const auto& perm = body::keypoint_flip_permutation();
  const double S = static_cast<double>(t.crop_size);
  for (int k = 0; k < body::kNumKeypoints; ++k) {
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
  if (t.flipped) p = body::flip_smpl_pose(p).contiguous();
  std::memcpy(pose, p.data_ptr<float>(), 72 * sizeof(float));
}

cv::Mat imread_rgb(const std::string& path, const std::string& what) {
  return io::detail::read_image_mat(path, /*rgb=*/true, what);
}

}  // namespace detail

CropTransform crop_transform(const Annotation& ann, const camera::CropOptions& options, const AugmentParams& aug) {
  at::Tensor k2 = ann.keypoints2d.to(torch::kFloat).contiguous();
  SMPLCAP_CHECK(k2.dim() == 2 && k2.size(1) == 3, ConfigError, "keypoints2d must be [K, 3], got ", k2.sizes());
  return detail::crop_transform_raw(k2.data_ptr<float>(), 3, static_cast<int>(k2.size(0)), ann.center, ann.scale,
                                    options, aug);
}

namespace {
Sample make_sample(const cv::Mat& rgb, const Annotation& ann, const SampleOptions& o, const AugmentParams& aug) {
  Sample s;
  s.transform = crop_transform(ann, o.crop(), aug);
  s.image = torch::empty({3, o.crop().crop_size(), o.crop().crop_size()});
  detail::warp_to_chw(rgb, s.transform, o.crop(), s.image.data_ptr<float>());
  s.keypoints2d = torch::empty({body::kNumKeypoints, 3});
  s.keypoints3d = torch::empty({body::kNumKeypoints, 4});
  s.pose = torch::empty({72});
  detail::transform_labels(ann, s.transform, s.keypoints2d.data_ptr<float>(), s.keypoints3d.data_ptr<float>(),
                           s.pose.data_ptr<float>());
  s.betas = ann.betas.to(torch::kFloat).clone();
  s.height = ann.height;
  s.has_2d = ann.has_2d, s.has_3d = ann.has_3d, s.has_smpl = ann.has_smpl, s.has_height = ann.has_height;
  return s;
}
}  // namespace

Sample preprocess(const at::Tensor& image, const Annotation& ann, const SampleOptions& options, const AugmentParams& aug) {
  SMPLCAP_CHECK(image.dim() == 3 && image.size(2) == 3 && image.scalar_type() == torch::kUInt8, ConfigError,
                "preprocess: image must be [H, W, 3] uint8 RGB, got ", image.sizes(), " ", image.scalar_type());
  at::Tensor img = image.cpu().contiguous();
  cv::Mat rgb(static_cast<int>(img.size(0)), static_cast<int>(img.size(1)), CV_8UC3, img.data_ptr<uint8_t>());
  return make_sample(rgb, ann, options, aug);
}

at::Tensor read_image(const std::string& path, const std::string& what) {
  if (what.empty()) return io::read_image(path);
  try {
    return io::read_image(path);
  } catch (const IoError& e) {
    throw IoError(what + ": " + e.what());
  }
}

Sample load_sample(const Annotations& anns, int64_t i, const SampleOptions& options, std::mt19937_64& rng) {
  Annotation ann = anns.at(i);
  cv::Mat rgb = detail::imread_rgb(ann.image_path, str(anns.source, ": sample ", i));
  return make_sample(rgb, ann, options, sample_augment(options, rng));
}

}  // namespace smplcap::data
