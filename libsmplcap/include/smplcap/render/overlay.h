// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Pictures people look at: the 19 keypoints (LSP-14 + 5 face points) and their bones drawn over an
/// image and a posed mesh shown from a virtual camera. Images are tensors [H, W, 3] uint8 RGB, as
/// everywhere in smplcap (io::read_image, io::FrameReader); colours are RGB too. Files are read and
/// written by io (io::read_image, io::write_image).
///
/// Example:
/// \code
///   auto img = smplcap::io::read_image("frame.jpg");                // [H, W, 3] uint8 RGB
///   auto out = smplcap::render::draw_keypoints(img, keypoints2d);   // keypoints2d [19, 2|3]
///   smplcap::io::write_image("overlay.png", out);                   // atomic
/// \endcode
#pragma once

#include <torch/arg.h>
#include <torch/types.h>

#include <array>
#include <string>

#include "smplcap/body/joint_sets.h"
#include "smplcap/render/rasterizer.h"

namespace smplcap::render {

/// LSP-14 bones as keypoint index pairs (the table lives in body/joint_sets.h).
using body::lsp_bones;

/// An RGB colour, 0-255 per channel.
using Rgb = std::array<double, 3>;

struct KeypointStyle {
  TORCH_ARG(Rgb, point_color) = Rgb{0, 255, 0};  ///< green
  TORCH_ARG(Rgb, bone_color) = Rgb{0, 128, 255};  ///< light blue
  /// Line thickness in pixels; 0 = about max(H, W) / 300.
  TORCH_ARG(int, thickness) = 0;
  /// Keypoints whose third column (visibility or confidence) is below this are not drawn.
  TORCH_ARG(double, min_visibility) = 0.1;
};

/// Draws `keypoints` [K, 2] or [K, 3] (x, y[, visibility]) in pixels over `image` [H, W, 3]
/// uint8 (copied); bones are drawn for the LSP-14 pairs when K ≥ 14.
at::Tensor draw_keypoints(const at::Tensor& image, const at::Tensor& keypoints, const KeypointStyle& style = {});

/// Renders `vertices` [V, 3] (any frame, metres) with part colours from `weights` [V, J] seen
/// from a camera looking at the mesh's bounding-box centre along +z (camera frame = model frame
/// with y and z flipped, so a y-up SMPL body stands upright), framed to fill `size` pixels.
/// `background` 0-255 grey level. Returns [size, size, 3] uint8 RGB.
at::Tensor render_body_view(const at::Tensor& vertices, const at::Tensor& faces, const at::Tensor& weights,
                            int size = 512, int background = 255);

}  // namespace smplcap::render
