// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/types.h>

#include "smplcap/core/error.h"
#include "smplcap/render/rasterizer.h"

using namespace smplcap::render;

namespace {
// A square at depth z covering pixels [x0, x1] × [y0, y1] of a camera with f = z (so 1 m = 1 px·z).
at::Tensor square(double x0, double y0, double x1, double y1, double z, const PinholeCamera& c) {
  auto back = [&](double u, double v) { return std::vector<double>{(u - c.cx) * z / c.fx, (v - c.cy) * z / c.fy, z}; };
  std::vector<double> p;
  for (auto q : {back(x0, y0), back(x1, y0), back(x1, y1), back(x0, y1)}) p.insert(p.end(), q.begin(), q.end());
  return torch::tensor(p, torch::kDouble).view({4, 3});
}
}  // namespace

TEST(Rasterizer, CoverageDepthAndOcclusion) {
  PinholeCamera cam{100, 100, 0, 0};
  at::Tensor bg = torch::zeros({40, 40, 3}, torch::kUInt8);
  at::Tensor near = square(5.5, 5.5, 20.5, 20.5, 2.0, cam), far = square(10.5, 10.5, 30.5, 30.5, 4.0, cam);
  at::Tensor verts = torch::cat({far, near});
  at::Tensor faces = torch::tensor({0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7}, torch::kLong).view({4, 3});
  at::Tensor colors = torch::tensor({1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0}).view({4, 3});
  ShadingOptions flat;
  flat.ambient(1.0);
  RenderOutput out = render_mesh(bg, verts, faces, colors, cam, flat);
  // Pixels 6..20 belong to the near (green) square, 11..30 to the far (red) one, minus the overlap.
  EXPECT_EQ(out.image[15][15][1].item<int>(), 255);
  EXPECT_EQ(out.image[15][15][0].item<int>(), 0);
  EXPECT_EQ(out.image[25][25][0].item<int>(), 255);
  EXPECT_EQ(out.image[2][2][0].item<int>(), 0);
  EXPECT_NEAR(out.depth[15][15].item<float>(), 2.0, 1e-5);
  EXPECT_NEAR(out.depth[25][25].item<float>(), 4.0, 1e-5);
  EXPECT_TRUE(std::isinf(out.depth[1][1].item<float>()));
  EXPECT_EQ(out.face_index[1][1].item<int64_t>(), -1);
  // Coverage: exactly the pixel centres inside the near square (6..20 → 15×15 pixels), no cracks
  // along the shared diagonal.
  EXPECT_EQ((out.depth == 2.0f).sum().item<int64_t>(), 15 * 15);
  // Drawing order does not matter.
  at::Tensor swapped = torch::cat({faces.narrow(0, 2, 2), faces.narrow(0, 0, 2)});
  at::Tensor swapped_colors = torch::cat({colors.narrow(0, 2, 2), colors.narrow(0, 0, 2)});
  EXPECT_TRUE(torch::equal(render_mesh(bg, verts, swapped, swapped_colors, cam, flat).image, out.image));
  // The background is not modified.
  EXPECT_EQ(bg.sum().item<int64_t>(), 0);
}

TEST(Rasterizer, ShadingAndErrors) {
  PinholeCamera cam{100, 100, 0, 0};
  at::Tensor verts = square(0, 0, 30, 30, 2.0, cam);
  at::Tensor faces = torch::tensor({0, 1, 2, 0, 2, 3}, torch::kLong).view({2, 3});
  at::Tensor colors = torch::ones({2, 3});
  ShadingOptions s;
  s.light_dir({0, 0, -1});  // facing the camera: full intensity
  s.ambient(0.2);
  auto out = render_mesh(torch::zeros({32, 32, 3}, torch::kUInt8), verts, faces, colors, cam, s);
  EXPECT_EQ(out.image[10][10][0].item<int>(), 255);
  s.light_dir({1, 0, 0});  // grazing: ambient only
  out = render_mesh(torch::zeros({32, 32, 3}, torch::kUInt8), verts, faces, colors, cam, s);
  EXPECT_EQ(out.image[10][10][0].item<int>(), 51);
  EXPECT_THROW(render_mesh(torch::zeros({4, 4}, torch::kUInt8), verts, faces, colors, cam), smplcap::ConfigError);
  EXPECT_THROW(render_mesh(torch::zeros({4, 4, 3}, torch::kUInt8), verts, faces + 10, colors, cam),
               smplcap::ConfigError);
  at::Tensor w = torch::zeros({4, 24});
  w[0][3] = 1;
  EXPECT_EQ(part_colors(w, faces).sizes(), (std::vector<int64_t>{2, 3}));
}
