// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The capture pipeline (SPEC.md §6): video frames + OpenPose keypoints → one followed person →
/// per-frame crops → Z (encoded once, in batches) → VideoRefiner → io::CaptureResult with every
/// output mapped back to image pixels.
///
/// Example:
/// \code
///   auto hmr = smplcap::nets::HmrImpl::load("generator.pt");
///   smplcap::body::SMPL body("SMPL_NEUTRAL.pkl");
///   auto result = smplcap::video::capture("walk.mp4", "walk_openpose/", smplcap::nets::Hmr(hmr), body,
///                                         smplcap::video::CaptureOptions());
///   smplcap::io::write_capture_result("out/result.h5", result);
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <string>

#include "smplcap/io/capture_result.h"
#include "smplcap/io/openpose.h"
#include "smplcap/video/refiner.h"

namespace smplcap::video {

struct CaptureOptions {
  TORCH_ARG(RefineOptions, refine) = {};
  TORCH_ARG(io::TrackOptions, track) = {};
  /// Crops: the keypoint box diagonal is scaled to this many pixels (SPEC.md §5).
  TORCH_ARG(double, target_diagonal) = 150.0;
  /// At most this many frames (0 = all).
  TORCH_ARG(int64_t, max_frames) = 0;
  /// Body model path, stored in the result's metadata.
  TORCH_ARG(std::string, model_path) = "";
};

/// Packs a refinement into the capture result layout: 2D outputs mapped to pixels with
/// `crop_to_image` [N, 2, 3]; `detections` [N, 19, 3] in pixels; `frame_index` [N] int64.
io::CaptureResult to_capture_result(const RefineResult& r, const at::Tensor& crop_to_image,
                                    const at::Tensor& detections, const at::Tensor& frame_index,
                                    const RefineOptions& options);

/// Runs the whole pipeline on a video file or image folder and its OpenPose folder (frame i of the
/// video pairs with the i-th `*_keypoints.json` by name order; the shorter one sets N). Optional
/// `refined` receives the refiner's own result (crop-frame 2D, latent codes).
io::CaptureResult capture(const std::string& video, const std::string& openpose_dir, nets::Hmr hmr,
                          const body::SMPL& body, const CaptureOptions& options = {},
                          RefineResult* refined = nullptr);

}  // namespace smplcap::video
