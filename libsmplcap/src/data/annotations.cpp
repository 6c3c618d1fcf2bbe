// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/data/annotations.h"

#include <torch/types.h>

#include <filesystem>

#include "smplcap/core/error.h"
#include "smplcap/body/joint_sets.h"

namespace smplcap::data {

Annotation Annotations::at(int64_t i) const {
  const int64_t n = size();
  if (i < 0) i += n;
  SMPLCAP_CHECK(i >= 0 && i < n, ConfigError, "sample index ", i, " out of range for ", n, " samples of ", source);
  Annotation a;
  a.image_path = image_path(i);
  a.keypoints2d = keypoints2d[i];
  a.keypoints3d = keypoints3d[i];
  a.pose = pose[i];
  a.betas = betas[i];
  a.height = height[i].item<float>();
  a.center[0] = center[i][0].item<float>();
  a.center[1] = center[i][1].item<float>();
  a.scale = scale[i].item<float>();
  for (int k = 0; k < 4; ++k) a.intrinsics[k] = intrinsics[i][k].item<float>();
  a.has_2d = has_2d[i].item<bool>();
  a.has_3d = has_3d[i].item<bool>();
  a.has_smpl = has_smpl[i].item<bool>();
  a.has_height = has_height[i].item<bool>();
  return a;
}

std::string Annotations::image_path(int64_t i) const {
  const std::string& rel = image_paths.at(static_cast<size_t>(i));
  if (image_root.empty() || std::filesystem::path(rel).is_absolute()) return rel;
  return (std::filesystem::path(image_root) / rel).string();
}

Annotations Annotations::zeros(int64_t n) {
  Annotations a;
  auto f = torch::kFloat;
  a.image_paths.resize(static_cast<size_t>(n));
  a.keypoints2d = torch::zeros({n, body::kNumKeypoints, 3}, f);
  a.keypoints3d = torch::zeros({n, body::kNumKeypoints, 4}, f);
  a.pose = torch::zeros({n, 72}, f);
  a.betas = torch::zeros({n, 10}, f);
  a.height = torch::zeros({n}, f);
  a.center = torch::zeros({n, 2}, f);
  a.scale = torch::zeros({n}, f);
  a.intrinsics = torch::zeros({n, 4}, f);
  a.has_2d = torch::zeros({n}, torch::kBool);
  a.has_3d = torch::zeros({n}, torch::kBool);
  a.has_smpl = torch::zeros({n}, torch::kBool);
  a.has_height = torch::zeros({n}, torch::kBool);
  return a;
}

Annotations Annotations::select(const at::Tensor& keep) const {
  Annotations a;
  a.dataset = dataset;
  a.source = source;
  a.image_root = image_root;
  a.skipped = skipped;
  at::Tensor k = keep.to(torch::kLong).contiguous();
  auto acc = k.accessor<int64_t, 1>();
  for (int64_t i = 0; i < k.size(0); ++i) a.image_paths.push_back(image_paths.at(static_cast<size_t>(acc[i])));
  a.keypoints2d = keypoints2d.index_select(0, k);
  a.keypoints3d = keypoints3d.index_select(0, k);
  a.pose = pose.index_select(0, k);
  a.betas = betas.index_select(0, k);
  a.height = height.index_select(0, k);
  a.center = center.index_select(0, k);
  a.scale = scale.index_select(0, k);
  a.intrinsics = intrinsics.index_select(0, k);
  a.has_2d = has_2d.index_select(0, k);
  a.has_3d = has_3d.index_select(0, k);
  a.has_smpl = has_smpl.index_select(0, k);
  a.has_height = has_height.index_select(0, k);
  return a;
}

void Annotations::validate() const {
  const int64_t n = size();
  auto check = [&](const at::Tensor& t, std::vector<int64_t> shape, const char* name) {
    SMPLCAP_CHECK(t.defined() && t.sizes().vec() == shape, FormatError, source, ": ", name, " has shape ",
                  t.defined() ? c10::str(t.sizes()) : std::string("(undefined)"), ", expected ", c10::IntArrayRef(shape));
  };
  check(keypoints2d, {n, body::kNumKeypoints, 3}, "keypoints2d");
  check(keypoints3d, {n, body::kNumKeypoints, 4}, "keypoints3d");
  check(pose, {n, 72}, "pose");
  check(betas, {n, 10}, "betas");
  check(height, {n}, "height");
  check(center, {n, 2}, "center");
  check(scale, {n}, "scale");
  check(intrinsics, {n, 4}, "intrinsics");
  check(has_2d, {n}, "has_2d");
  check(has_3d, {n}, "has_3d");
  check(has_smpl, {n}, "has_smpl");
  check(has_height, {n}, "has_height");
}

}  // namespace smplcap::data
