// SPDX-License-Identifier: BSD-3-Clause
// The synthetic data's scene (private to data): backgrounds, the floor, the posed body in the camera
// frame, its 2D labels, image names and the frame writer. The motions are synthetic_motions.cpp,
// the writers of the formats synthetic.cpp.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <string>

#include "smplcap/body/smpl.h"
#include "smplcap/render/rasterizer.h"

namespace smplcap::data::detail {

/// A plain background: a soft vertical gradient (the demo's studio wall).
cv::Mat plain_background(int W, int H);

/// A tiled floor around (cx, cz) at y = 0 (world, y up): vertices [V, 3], faces [F, 3], colours [F, 3].
struct FloorMesh {
  at::Tensor vertices, faces, colors;
};
FloorMesh floor_mesh(double cx, double cz, double half, int tiles);

/// Background: a two-colour gradient with a few random shapes, so the network cannot learn "body =
/// the only thing in the image".
cv::Mat make_background(int W, int H, std::mt19937_64& rng);

/// An 8-bit 3-channel matrix as uint8 [H, W, 3].
at::Tensor to_tensor_rgb(const cv::Mat& m);

/// A rendered frame as JPEG through io's one image writer (its folder made first).
void write_jpeg(const std::string& path, const at::Tensor& rgb, int quality);

/// Global rotation turning SMPL's y-up, z-front body into the camera frame (y down, facing the
/// camera), then turned by `yaw` about the body's vertical axis.
at::Tensor global_orient(double yaw);

struct Posed {
  at::Tensor vertices;   // [V, 3] camera frame
  at::Tensor keypoints;  // [19, 3] camera frame
};
Posed pose_body(const body::SMPL& model, const at::Tensor& pose72, const at::Tensor& betas, const at::Tensor& transl);

/// 2D labels [19, 3] (px, visibility = inside the image) of camera-frame keypoints.
at::Tensor labels2d(const at::Tensor& kp3, const render::PinholeCamera& cam, int W, int H);

/// The image file name of sample `i` in `format`'s layout.
std::string image_name(const std::string& format, int64_t i);

}  // namespace smplcap::data::detail
