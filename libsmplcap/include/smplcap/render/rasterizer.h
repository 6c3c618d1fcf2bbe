// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// A z-buffered triangle rasteriser for meshes (synthetic training images, overlays): pinhole
/// projection, per-face colours, Lambert shading with an ambient term, depth test per pixel.
/// Deterministic (no randomness, no threads), CPU, plain loops over the triangles' bounding boxes.
///
/// Camera frame: x right, y down, z forward (OpenCV's); a point (X, Y, Z) lands on pixel
/// (fx·X/Z + cx, fy·Y/Z + cy).
///
/// Example:
/// \code
///   smplcap::render::PinholeCamera cam{500, 500, 160, 160};
///   auto img = torch::zeros({320, 320, 3}, torch::kUInt8);
///   auto out = smplcap::render::render_mesh(img, vertices_cam, faces, colors, cam);
///   out.image;  // [320, 320, 3] uint8 with the mesh drawn over `img`
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <array>

namespace smplcap::render {

/// Pinhole intrinsics in pixels.
struct PinholeCamera {
  double fx = 500, fy = 500, cx = 0, cy = 0;
  double near = 1e-3;  ///< triangles with a vertex closer than this are dropped
};

/// Lighting of render_mesh.
struct ShadingOptions {
  /// Direction towards the light (camera frame).
  using Direction = std::array<double, 3>;
  TORCH_ARG(Direction, light_dir) = Direction{0.3, -0.5, -1.0};
  /// Intensity = ambient + (1 − ambient)·|n·l| (two-sided).
  TORCH_ARG(double, ambient) = 0.35;
};

struct RenderOutput {
  at::Tensor image;       ///< [H, W, 3] uint8 RGB
  at::Tensor depth;       ///< [H, W] float32 camera z of the visible surface, +inf where empty
  at::Tensor face_index;  ///< [H, W] int64 visible face, −1 where empty
};

/// Projects camera-frame points [N, 3] to pixels [N, 2].
at::Tensor project_points(const at::Tensor& points, const PinholeCamera& camera);

/// Draws `vertices` [V, 3] (camera frame, metres) with `faces` [F, 3] and `face_colors` [F, 3]
/// (RGB in [0, 1]) over `background` [H, W, 3] uint8 (copied, not modified).
RenderOutput render_mesh(const at::Tensor& background, const at::Tensor& vertices, const at::Tensor& faces,
                         const at::Tensor& face_colors, const PinholeCamera& camera, const ShadingOptions& shading = {});

/// Per-face colours from skinning weights: each face takes the colour of the joint that
/// dominates its first vertex (a fixed 24-colour palette, repeated beyond 24). `weights` [V, J],
/// `faces` [F, 3] → [F, 3] float32 in [0, 1].
at::Tensor part_colors(const at::Tensor& weights, const at::Tensor& faces);

}  // namespace smplcap::render
