// SPDX-License-Identifier: BSD-3-Clause
// The synthetic data's scene (data/synthetic_scene.h).
#include "data/synthetic_scene.h"

#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "smplcap/geometry/rotation.h"
#include "smplcap/io/image.h"

namespace smplcap::data::detail {

namespace fs = std::filesystem;

// A plain background: a soft vertical gradient (the demo's studio wall).
cv::Mat plain_background(int W, int H) {
  cv::Mat img(H, W, CV_8UC3);
  for (int y = 0; y < H; ++y) {
    const double t = static_cast<double>(y) / std::max(1, H - 1);
    const auto v = static_cast<uint8_t>(200 - 40 * t);
    img.row(y).setTo(cv::Scalar(v, v, static_cast<uint8_t>(std::min(255.0, v + 10.0))));
  }
  return img;
}

FloorMesh floor_mesh(double cx, double cz, double half, int tiles) {
  std::vector<double> v;
  std::vector<int64_t> f;
  std::vector<float> col;
  const double step = 2 * half / tiles;
  for (int i = 0; i <= tiles; ++i)
    for (int j = 0; j <= tiles; ++j) v.insert(v.end(), {cx - half + step * j, 0.0, cz - half + step * i});
  for (int i = 0; i < tiles; ++i)
    for (int j = 0; j < tiles; ++j) {
      const int64_t a = i * (tiles + 1) + j, b = a + 1, c = a + tiles + 1, d = c + 1;
      const float g = ((i + j) % 2) ? 0.55f : 0.45f;
      f.insert(f.end(), {a, c, b, b, c, d});
      for (int k = 0; k < 2; ++k) col.insert(col.end(), {g, g, g});
    }
  return {torch::tensor(v, torch::kDouble).view({-1, 3}), torch::tensor(f, torch::kLong).view({-1, 3}),
          torch::tensor(col).view({-1, 3})};
}

// Background: a two-colour gradient with a few random shapes, so the network cannot learn "body =
// the only thing in the image".
cv::Mat make_background(int W, int H, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> c(0, 255);
  cv::Vec3b a(c(rng), c(rng), c(rng)), b(c(rng), c(rng), c(rng));
  cv::Mat img(H, W, CV_8UC3);
  for (int y = 0; y < H; ++y) {
    const double t = static_cast<double>(y) / std::max(1, H - 1);
    cv::Vec3b v;
    for (int k = 0; k < 3; ++k) v[k] = static_cast<uint8_t>((1 - t) * a[k] + t * b[k]);
    img.row(y).setTo(cv::Scalar(v[0], v[1], v[2]));
  }
  std::uniform_int_distribution<int> px(0, W - 1), py(0, H - 1), r(4, std::max(5, W / 6)), nshape(3, 8);
  const int m = nshape(rng);
  for (int s = 0; s < m; ++s) {
    cv::Scalar col(c(rng), c(rng), c(rng));
    if (s % 2)
      cv::circle(img, {px(rng), py(rng)}, r(rng), col, cv::FILLED);
    else
      cv::rectangle(img, cv::Rect(px(rng), py(rng), r(rng), r(rng)), col, cv::FILLED);
  }
  return img;
}

at::Tensor to_tensor_rgb(const cv::Mat& m) {
  return torch::from_blob(m.data, {m.rows, m.cols, 3}, torch::kUInt8).clone();
}

// A rendered frame as JPEG through io's one image writer (its folder made first).
void write_jpeg(const std::string& path, const at::Tensor& rgb, int quality) {
  fs::create_directories(fs::path(path).parent_path());
  io::write_image(path, rgb, quality);
}

// Global rotation turning SMPL's y-up, z-front body into the camera frame (y down, facing the
// camera), then turned by `yaw` about the body's vertical axis.
at::Tensor global_orient(double yaw) {
  at::Tensor Rx = geometry::batch_rodrigues(torch::tensor({M_PI, 0.0, 0.0}, torch::kDouble).view({1, 3}));
  at::Tensor Ry = geometry::batch_rodrigues(torch::tensor({0.0, yaw, 0.0}, torch::kDouble).view({1, 3}));
  return geometry::rotation_matrix_to_axis_angle(Rx.matmul(Ry)).view({3}).to(torch::kFloat);
}

Posed pose_body(const body::SMPL& model, const at::Tensor& pose72, const at::Tensor& betas, const at::Tensor& transl) {
  body::SMPLInput in;
  in.pose = pose72.view({1, 72}).to(model.dtype());
  in.betas = betas.view({1, -1}).to(model.dtype());
  in.transl = transl.view({1, 3}).to(model.dtype());
  body::SMPLOutputOptions what;
  what.transforms(false);
  body::SMPLOutput out = model.forward(in, what);
  return {out.vertices[0].to(torch::kDouble), out.keypoints[0].to(torch::kDouble)};
}

// 2D labels [19, 3] (px, visibility = inside the image) of camera-frame keypoints.
at::Tensor labels2d(const at::Tensor& kp3, const render::PinholeCamera& cam, int W, int H) {
  at::Tensor uv = render::project_points(kp3, cam);
  at::Tensor inside = (uv.select(1, 0) >= 0) & (uv.select(1, 0) <= W - 1) & (uv.select(1, 1) >= 0) &
                      (uv.select(1, 1) <= H - 1) & (kp3.select(1, 2) > 0);
  at::Tensor vis = inside.to(torch::kDouble).unsqueeze(1);
  return torch::cat({uv * vis, vis}, 1).to(torch::kFloat);
}

std::string image_name(const std::string& format, int64_t i) {
  char buf[96];
  if (format == "lsp") std::snprintf(buf, sizeof(buf), "images/im%04lld.jpg", static_cast<long long>(i + 1));
  else if (format == "lsp_ext") std::snprintf(buf, sizeof(buf), "images/im%05lld.jpg", static_cast<long long>(i + 1));
  else if (format == "mpii") std::snprintf(buf, sizeof(buf), "images/%09lld.jpg", static_cast<long long>(i + 1));
  else if (format == "coco") std::snprintf(buf, sizeof(buf), "train2017/%012lld.jpg", static_cast<long long>(i + 1));
  else std::snprintf(buf, sizeof(buf), "images/S1_Synthetic.cam0_%06lld.jpg", static_cast<long long>(i + 1));
  return buf;
}

}  // namespace smplcap::data::detail
