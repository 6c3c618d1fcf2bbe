// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Synthetic training data in the real datasets' formats (`smplcap make-synthetic-data`): the body
/// model (the licence-free synthetic model or a real SMPL file) is posed with sampled plausible
/// poses and shapes, placed at a sampled distance and rotation in front of a pinhole camera,
/// rendered with per-part colours and shading (render/rasterizer.h) over a random background and
/// saved as JPEG; the labels are written in the chosen dataset's own format, so the readers of
/// readers.h load them unchanged. Deterministic for a seed.
///
/// Layouts written under `out_dir`:
/// | format  | labels                                        | images                      |
/// |---------|-----------------------------------------------|-----------------------------|
/// | lsp     | joints.mat (3×14×N, 0 = visible)              | images/im%04d.jpg           |
/// | lsp_ext | joints.mat (14×3×N, 1 = visible)              | images/im%05d.jpg           |
/// | mpii    | annot/train.h5 (stacked-hourglass)            | images/%09d.jpg             |
/// | coco    | annotations/person_keypoints_train2017.json   | train2017/%012d.jpg         |
/// | h36m    | h36m_train.h5 (HMR/SPIN HDF5) + h36m_train.npz (SPIN) | images/S1_Synthetic.cam0_%06d.jpg |
/// | mocap   | mocap.npz (pose [N,72], shape [N,10])         | –                           |
/// | video   | ground_truth.npz (see make_synthetic_video)   | cam0/, cam1/ frame_%06d.jpg |
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <random>
#include <string>

#include "smplcap/body/smpl.h"

namespace smplcap::data {

struct SyntheticDataOptions {
  std::string format = "lsp";  ///< lsp, lsp_ext, mpii, coco, h36m, mocap, video
  int64_t count = 100;         ///< samples (frames per camera for video)
  uint64_t seed = 0;
  int width = 320, height = 320;  ///< image size (px)
  double focal = 600;             ///< focal length (px)
  double distance_min = 3.0, distance_max = 5.5;  ///< camera-to-body distance (m)
  int jpeg_quality = 92;
};

/// Samples `n` plausible SMPL body poses [n, 72] (global orientation zero): per-joint ranges that
/// keep limbs in natural bends, arms between T-pose and down.
at::Tensor sample_plausible_poses(int64_t n, std::mt19937_64& rng);

/// Writes a synthetic set (table above); returns the path of the label file the readers take.
/// Logs progress. ConfigError for an unknown format or count < 1.
std::string make_synthetic_data(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& options);

/// Video sequence for the refinement and the demo: frame 0 is the T-pose, then a smooth motion
/// through sampled key poses; two cameras (frontal and 40° to the side). ground_truth.npz keys:
/// pose [T,72], betas [T,10], transl [T,3] (world = camera 0 frame), height [1] (f_h(β), m),
/// joints3d [2,T,19,3] (each camera's frame, m), keypoints2d [2,T,19,3] (px, visibility),
/// K [2,3,3], R [2,3,3], t [2,3] (x_cam = R·x_world + t), fps [1].
std::string make_synthetic_video(const body::SMPL& model, const std::string& out_dir, const SyntheticDataOptions& options);

}  // namespace smplcap::data
