// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/render/rasterizer.h"

#include <torch/types.h>

#include <cmath>
#include <limits>

#include "smplcap/core/error.h"

namespace smplcap::render {

at::Tensor project_points(const at::Tensor& p, const PinholeCamera& c) {
  SMPLCAP_CHECK(p.dim() == 2 && p.size(1) == 3, ConfigError, "project_points: expected [N, 3], got ", p.sizes());
  at::Tensor z = p.select(1, 2);
  return torch::stack({p.select(1, 0) / z * c.fx + c.cx, p.select(1, 1) / z * c.fy + c.cy}, 1);
}

RenderOutput render_mesh(const at::Tensor& background, const at::Tensor& vertices, const at::Tensor& faces,
                         const at::Tensor& face_colors, const PinholeCamera& cam, const ShadingOptions& sh) {
  SMPLCAP_CHECK(background.dim() == 3 && background.size(2) == 3 && background.scalar_type() == torch::kUInt8,
                ConfigError, "render_mesh: background must be [H, W, 3] uint8, got ", background.sizes());
  SMPLCAP_CHECK(vertices.dim() == 2 && vertices.size(1) == 3, ConfigError, "render_mesh: vertices must be [V, 3]");
  SMPLCAP_CHECK(faces.dim() == 2 && faces.size(1) == 3, ConfigError, "render_mesh: faces must be [F, 3]");
  SMPLCAP_CHECK(face_colors.dim() == 2 && face_colors.size(0) == faces.size(0) && face_colors.size(1) == 3,
                ConfigError, "render_mesh: face_colors must be [F, 3]");
  const int H = static_cast<int>(background.size(0)), W = static_cast<int>(background.size(1));
  RenderOutput out;
  out.image = background.cpu().contiguous().clone();
  out.depth = torch::full({H, W}, std::numeric_limits<float>::infinity());
  out.face_index = torch::full({H, W}, -1, torch::kLong);
  at::Tensor v = vertices.detach().to(torch::kCPU, torch::kDouble).contiguous();
  at::Tensor f = faces.to(torch::kCPU, torch::kLong).contiguous();
  at::Tensor col = face_colors.detach().to(torch::kCPU, torch::kDouble).contiguous();
  const double* V = v.data_ptr<double>();
  const int64_t* F = f.data_ptr<int64_t>();
  const double* C = col.data_ptr<double>();
  uint8_t* img = out.image.data_ptr<uint8_t>();
  float* depth = out.depth.data_ptr<float>();
  int64_t* fid = out.face_index.data_ptr<int64_t>();
  const int64_t nv = v.size(0);
  double l[3] = {sh.light_dir()[0], sh.light_dir()[1], sh.light_dir()[2]};
  const double ln = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
  for (double& x : l) x /= ln > 0 ? ln : 1;
  for (int64_t t = 0; t < f.size(0); ++t) {
    const int64_t i0 = F[3 * t], i1 = F[3 * t + 1], i2 = F[3 * t + 2];
    SMPLCAP_CHECK(i0 >= 0 && i1 >= 0 && i2 >= 0 && i0 < nv && i1 < nv && i2 < nv, ConfigError,
                  "render_mesh: face ", t, " refers to a vertex outside [0, ", nv, ")");
    const double* P[3] = {V + 3 * i0, V + 3 * i1, V + 3 * i2};
    if (P[0][2] < cam.near || P[1][2] < cam.near || P[2][2] < cam.near) continue;
    double sx[3], sy[3], iz[3];
    for (int k = 0; k < 3; ++k) {
      iz[k] = 1.0 / P[k][2];
      sx[k] = cam.fx * P[k][0] * iz[k] + cam.cx;
      sy[k] = cam.fy * P[k][1] * iz[k] + cam.cy;
    }
    const double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
    if (std::abs(area) < 1e-12) continue;
    // Face normal in the camera frame for Lambert shading (two-sided: |n·l|).
    double e1[3], e2[3], n[3];
    for (int k = 0; k < 3; ++k) e1[k] = P[1][k] - P[0][k], e2[k] = P[2][k] - P[0][k];
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const double lam = nn > 0 ? std::abs(n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / nn : 1;
    const double shade = sh.ambient() + (1 - sh.ambient()) * lam;
    uint8_t rgb[3];
    for (int k = 0; k < 3; ++k)
      rgb[k] = static_cast<uint8_t>(std::lround(std::clamp(C[3 * t + k] * shade, 0.0, 1.0) * 255));
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({sx[0], sx[1], sx[2]}))));
    const int x1 = std::min(W - 1, static_cast<int>(std::floor(std::max({sx[0], sx[1], sx[2]}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({sy[0], sy[1], sy[2]}))));
    const int y1 = std::min(H - 1, static_cast<int>(std::floor(std::max({sy[0], sy[1], sy[2]}))));
    const double inv = 1.0 / area;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        // Barycentrics at the pixel centre; pixels on a shared edge are drawn by both triangles
        // and the depth test decides, which leaves no cracks.
        const double w0 = ((sx[1] - x) * (sy[2] - y) - (sx[2] - x) * (sy[1] - y)) * inv;
        const double w1 = ((sx[2] - x) * (sy[0] - y) - (sx[0] - x) * (sy[2] - y)) * inv;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // 1/z is affine in screen space: interpolate it, not z.
        const double z = 1.0 / (w0 * iz[0] + w1 * iz[1] + w2 * iz[2]);
        const size_t p = static_cast<size_t>(y) * W + x;
        if (z >= depth[p]) continue;
        depth[p] = static_cast<float>(z);
        fid[p] = t;
        img[3 * p] = rgb[0], img[3 * p + 1] = rgb[1], img[3 * p + 2] = rgb[2];
      }
    }
  }
  return out;
}

at::Tensor part_colors(const at::Tensor& weights, const at::Tensor& faces) {
  static const float palette[24][3] = {
      {0.90f, 0.30f, 0.30f}, {0.30f, 0.60f, 0.90f}, {0.95f, 0.60f, 0.20f}, {0.60f, 0.40f, 0.80f}, {0.20f, 0.75f, 0.95f},
      {0.95f, 0.45f, 0.10f}, {0.55f, 0.80f, 0.35f}, {0.10f, 0.55f, 0.85f}, {0.90f, 0.75f, 0.15f}, {0.45f, 0.70f, 0.50f},
      {0.25f, 0.45f, 0.95f}, {0.85f, 0.35f, 0.55f}, {0.80f, 0.65f, 0.55f}, {0.35f, 0.85f, 0.75f}, {0.75f, 0.55f, 0.95f},
      {0.95f, 0.85f, 0.70f}, {0.20f, 0.80f, 0.40f}, {0.95f, 0.40f, 0.75f}, {0.40f, 0.65f, 0.25f}, {0.85f, 0.25f, 0.60f},
      {0.60f, 0.85f, 0.20f}, {0.95f, 0.55f, 0.55f}, {0.50f, 0.50f, 0.85f}, {0.85f, 0.85f, 0.40f}};
  SMPLCAP_CHECK(weights.dim() == 2 && faces.dim() == 2 && faces.size(1) == 3, ConfigError,
                "part_colors: weights [V, J] and faces [F, 3] expected");
  at::Tensor part = weights.argmax(1).index_select(0, faces.select(1, 0).to(torch::kLong)).contiguous();
  at::Tensor pal = torch::from_blob(const_cast<float*>(&palette[0][0]), {24, 3}, torch::kFloat);
  return pal.index_select(0, part.remainder(24)).clone();
}

}  // namespace smplcap::render
