// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/render/overlay.h"

#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::render {
namespace {

cv::Mat as_mat(at::Tensor& t) {  // t: contiguous [H, W, 3] uint8, shares memory
  return cv::Mat(static_cast<int>(t.size(0)), static_cast<int>(t.size(1)), CV_8UC3, t.data_ptr<uint8_t>());
}

void check_image(const at::Tensor& image, const char* fn) {
  SMPLCAP_CHECK(image.defined() && image.dim() == 3 && image.size(2) == 3 && image.scalar_type() == torch::kUInt8,
                ConfigError, fn, ": expected an image [H, W, 3] uint8, got ",
                image.defined() ? smplcap::str(image.sizes(), " ", image.scalar_type()) : std::string("nothing"));
}

}  // namespace

at::Tensor draw_keypoints(const at::Tensor& image, const at::Tensor& keypoints, const KeypointStyle& style) {
  check_image(image, "draw_keypoints");
  SMPLCAP_CHECK(keypoints.dim() == 2 && (keypoints.size(1) == 2 || keypoints.size(1) == 3), ConfigError,
                "draw_keypoints: expected keypoints [K, 2] or [K, 3], got ", keypoints.sizes());
  auto out = image.to(torch::kCPU).contiguous().clone();
  cv::Mat m = as_mat(out);
  auto k = keypoints.detach().to(torch::kCPU, torch::kDouble).contiguous();
  const auto* p = k.data_ptr<double>();
  const int64_t K = k.size(0), C = k.size(1);
  auto visible = [&](int64_t i) {
    return std::isfinite(p[i * C]) && std::isfinite(p[i * C + 1]) && (C < 3 || p[i * C + 2] >= style.min_visibility());
  };
  auto pt = [&](int64_t i) {
    return cv::Point(static_cast<int>(std::lround(std::clamp(p[i * C], -1e6, 1e6))),
                     static_cast<int>(std::lround(std::clamp(p[i * C + 1], -1e6, 1e6))));
  };
  const int thick = style.thickness() > 0 ? style.thickness()
                                        : std::max(1, static_cast<int>(std::lround(std::max(m.cols, m.rows) / 300.0)));
  const cv::Scalar bone(style.bone_color()[0], style.bone_color()[1], style.bone_color()[2]);
  const cv::Scalar point(style.point_color()[0], style.point_color()[1], style.point_color()[2]);
  if (K >= 14)
    for (const auto& b : lsp_bones())
      if (visible(b[0]) && visible(b[1])) cv::line(m, pt(b[0]), pt(b[1]), bone, thick, cv::LINE_AA);
  for (int64_t i = 0; i < K; ++i)
    if (visible(i)) cv::circle(m, pt(i), 2 * thick, point, -1, cv::LINE_AA);
  return out;
}

at::Tensor render_body_view(const at::Tensor& vertices, const at::Tensor& faces, const at::Tensor& weights, int size,
                            int background) {
  SMPLCAP_CHECK(vertices.dim() == 2 && vertices.size(1) == 3, ConfigError,
                "render_body_view: expected vertices [V, 3], got ", vertices.sizes());
  SMPLCAP_CHECK(size >= 16 && size <= 8192, ConfigError, "render_body_view: size must be in [16, 8192], got ", size);
  auto v = vertices.detach().to(torch::kCPU, torch::kDouble);
  // Model frame (y up, z towards the viewer) → camera frame (y down, z forward).
  auto cam_pts = v * torch::tensor({1.0, -1.0, -1.0}, torch::kDouble);
  auto lo = std::get<0>(cam_pts.min(0)), hi = std::get<0>(cam_pts.max(0));
  auto centre = (lo + hi) / 2;
  const double extent = std::max((hi - lo)[0].item<double>(), (hi - lo)[1].item<double>());
  const double f = 4.0 * size;  // a long lens: little perspective distortion
  const double dist = f * extent / (0.85 * size) + (hi - lo)[2].item<double>();
  cam_pts = cam_pts - centre + torch::tensor({0.0, 0.0, dist}, torch::kDouble);
  PinholeCamera cam{f, f, size / 2.0, size / 2.0};
  auto bg = torch::full({size, size, 3}, std::clamp(background, 0, 255), torch::kUInt8);
  auto colors = part_colors(weights.to(torch::kCPU), faces.to(torch::kCPU));
  return render_mesh(bg, cam_pts, faces.to(torch::kCPU), colors, cam).image;
}

}  // namespace smplcap::render
