// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The capture pipeline (SPEC.md §6): video frames + OpenPose keypoints → one followed person →
/// per-frame crops → Z (encoded once, in batches) → VideoRefiner → io::CaptureResult (the one
/// result type) with every output mapped back to image pixels.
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

/// The one conversion of a refinement into the capture result: parameters, 3D outputs and loss
/// curves as they are; 2D outputs mapped to pixels with `crop_to_image` [N, 2, 3] (kept, float64);
/// `detections` [N, 19, 3] in pixels; `frame_index` [N] int64 (undefined: 0..N−1); height,
/// tpose_frame and projection from `options`. The caller adds fps, image size and model.
io::CaptureResult to_capture_result(const RefineResult& r, const at::Tensor& crop_to_image,
                                    const at::Tensor& detections, const at::Tensor& frame_index,
                                    const RefineOptions& options);

/// Runs the whole pipeline on a video file or image folder and its OpenPose folder (frame i of the
/// video pairs with the i-th `*_keypoints.json` by name order; the shorter one sets N) and returns
/// the result in memory (write it with io::write_capture_result, pass it to
/// mocap::write_motion_outputs). `fps` is the video's, 0 for an image folder (unknown; consumers
/// apply io::kDefaultFps through CaptureResult::frame_rate()).
io::CaptureResult capture(const std::string& video, const std::string& openpose_dir, nets::Hmr hmr,
                          const body::SMPL& body, const CaptureOptions& options = {});

}  // namespace smplcap::video
