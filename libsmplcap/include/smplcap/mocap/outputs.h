// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The pictures and files of a capture (SPEC.md §7): the recovered mesh over each video frame
/// (z-buffered, shaded, semi-transparent) beside a side view, as MP4 (OpenCV VideoWriter; H.264
/// `avc1`, else MPEG-4 `mp4v`, else MJPG in an .avi with a warning) and PNG frames on request; and
/// write_motion_outputs(), the one call `smplcap capture` makes with its in-memory result: motion.bvh,
/// overlay.mp4 and the plots.
///
/// The mesh is placed exactly as Eq. 3 sees it: vertex X of the model frame lands on
/// u = A·(s·X_xy + t) + b (crop_to_image = [A | b]); the z-buffer uses the model frame's z.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <string>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/mocap/motion.h"

namespace smplcap::mocap {

struct OverlayOptions {
  /// Opacity of the mesh over the frame (0..1).
  TORCH_ARG(double, alpha) = 0.6;
  /// Add a side view (the world-frame mesh seen from its right, 90° about the vertical) beside the frame.
  TORCH_ARG(bool, side_view) = true;
  /// Also write every composed frame as PNG into this folder ("" = none).
  TORCH_ARG(std::string, png_dir) = "";
  /// Write at most this many frames (0 = all).
  TORCH_ARG(int64_t, max_frames) = 0;
  /// Mesh colour, RGB 0..1 (frames are RGB, io::FrameReader).
  TORCH_ARG(std::vector<double>, color) = std::vector<double>({0.55, 0.75, 0.95});
};

/// One composed frame.
struct OverlayFrame {
  at::Tensor image;  ///< [H, W (+ H for the side view), 3] uint8, the frame's channel order
  at::Tensor mask;   ///< [H, W] bool: pixels the mesh covers in the frame
};

/// Mesh of result frame `k` over `image` [H, W, 3] uint8 (undefined: a grey frame of the result's
/// image size). ConfigError for k out of range.
OverlayFrame render_overlay_frame(const body::SMPL& model, const io::CaptureResult& result, int64_t k,
                                  const at::Tensor& image, const OverlayOptions& options = {});

/// Writes the overlay video of `result` with frames from `frames` (video, image folder or "") to
/// `out_path` (.mp4; codec fallback in the file comment) at the result's frame_rate(). Returns the
/// path actually written (the .avi when falling back). Progress line with rate and ETA.
std::string write_overlay_video(const body::SMPL& model, const io::CaptureResult& result, const std::string& frames,
                                const std::string& out_path, const OverlayOptions& options = {});

struct MotionOutputOptions {
  TORCH_ARG(BvhExportOptions, bvh) = {};
  /// The BVH text: 6 decimals (µm in cm files, 1e-6 degrees).
  TORCH_ARG(io::BvhWriteOptions, bvh_text) = io::BvhWriteOptions().precision(6);
  TORCH_ARG(RootMotionOptions, root) = {};
  TORCH_ARG(OverlayOptions, overlay) = {};
  /// Body model file ("" = the one the result names, else the synthetic model).
  TORCH_ARG(std::string, model) = "";
  TORCH_ARG(bool, write_bvh) = true;
  TORCH_ARG(bool, write_overlay) = true;
  TORCH_ARG(bool, write_plots) = true;
};

/// Paths written by write_motion_outputs.
struct MotionOutputs {
  std::string bvh, overlay;
  std::vector<std::string> plots;
  double world_seconds = 0.0;  ///< wall seconds of the plots' world_motion (0 without plots)
};

/// Writes, for `result` (in memory: `smplcap capture` passes its own, `motion-outputs` the file it
/// read), into `out_dir` (created): motion.bvh (capture_result_to_bvh), overlay.mp4 (or .avi,
/// write_overlay_video) and plots over seconds (frame_index / frame_rate()): trajectories.png
/// (world positions of the pelvis, wrists and ankles), wrist_height.png (right/left wrist height
/// above the floor, cm), knee_angle.png (right/left knee angle, degrees). `video_or_frames`: the
/// video file or image folder ("" = grey).
MotionOutputs write_motion_outputs(const io::CaptureResult& result, const std::string& video_or_frames,
                                   const std::string& out_dir, const MotionOutputOptions& options = {});

}  // namespace smplcap::mocap
