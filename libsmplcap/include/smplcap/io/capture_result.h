// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The capture result file (HDF5, one per capture; layout in docs/video.md and
/// /work/notes/INTERFACES.md): per-frame SMPL parameters, joints, keypoints and cameras before
/// (`*_init`, single-frame) and after the video refinement, the input detections, the crop
/// transforms back to image pixels, loss curves and metadata. Readable by h5py.
///
/// Example:
/// \code
///   smplcap::io::CaptureResult r = smplcap::io::read_capture_result("out/result.h5");
///   r.theta;          // [N, 85]
///   r.keypoints_2d;   // [N, 19, 2] image pixels
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>

namespace smplcap::io {

/// One capture. Tensors are float32 unless stated; any may be undefined when not available
/// (reading accepts files without the optional ones; writing skips undefined ones).
struct CaptureResult {
  at::Tensor theta, theta_init;                ///< [N, 85] HMR order [s, tx, ty | pose 72 | betas 10]
  at::Tensor poses, poses_init;                ///< [N, 72] axis-angle
  at::Tensor betas, betas_init;                ///< [N, 10]
  at::Tensor cameras, cameras_init;            ///< [N, 3] s, tx, ty (normalised crop frame)
  at::Tensor joints, joints_init;              ///< [N, 24, 3] model frame, metres
  at::Tensor keypoints, keypoints_init;        ///< [N, 19, 3] LSP-14 + 5 face, 3D
  at::Tensor keypoints_2d, keypoints_2d_init;  ///< [N, 19, 2] projected, image pixels
  at::Tensor detections;                       ///< [N, 19, 3] input keypoints (x px, y px, confidence)
  at::Tensor crop_to_image;                    ///< [N, 2, 3] float64: x_img = A[:, :2]·x_norm + A[:, 2]
  at::Tensor frame_index;                      ///< [N] int64 video frame numbers
  /// Loss terms by name ("2d", "3d_init", "smooth", "height", "total"): [windows, iterations].
  std::map<std::string, at::Tensor> loss;
  double fps = 0.0;
  int64_t image_width = 0, image_height = 0;
  double height = std::numeric_limits<double>::quiet_NaN();  ///< subject height, NaN if unknown
  int64_t tpose_frame = -1;
  std::string projection = "eq3";  ///< "eq3" (paper Eq. 3) or "hmr"
  std::string model;               ///< body model path
  std::string smplcap_version;     ///< written by write_capture_result when empty

  /// Frames N (from theta, else theta_init); 0 when empty.
  int64_t num_frames() const;
};

/// Writes `r` atomically (temp file + rename). ConfigError when the per-frame tensors disagree on
/// N or have the wrong trailing shape (naming the field).
void write_capture_result(const std::string& path, const CaptureResult& r);
/// Reads a file written by write_capture_result (or any producer of the same names). FormatError
/// naming the dataset when a present dataset has the wrong shape; `theta` or `theta_init` required.
CaptureResult read_capture_result(const std::string& path);

/// Maps normalised crop points [N, P, 2] to image pixels with `crop_to_image` [N, 2, 3].
at::Tensor crop_to_image_points(const at::Tensor& points, const at::Tensor& crop_to_image);
/// The inverse: image pixels [N, P, 2] → normalised crop coordinates.
at::Tensor image_to_crop_points(const at::Tensor& points, const at::Tensor& crop_to_image);

}  // namespace smplcap::io
