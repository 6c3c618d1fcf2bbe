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
#include "smplcap/video/tpose.h"
#include "smplcap/video/track.h"

namespace smplcap::video {

/// The plausibility report's thresholds (io::CaptureReport; docs/video.md, "Plausibility report").
struct PlausibilityOptions {
  /// A body keypoint counts as confident at this detector confidence or more.
  TORCH_ARG(double, confident_score) = 0.5;
  /// A frame with fewer confident keypoints of the 14 body ones (LSP-14) is weak: too little of a
  /// person was seen to fit one.
  TORCH_ARG(int64_t, min_confident_keypoints) = 8;
  /// Warn when more than this fraction of the frames is weak.
  TORCH_ARG(double, max_weak_fraction) = 0.5;
  /// Warn when the clip's median per-frame confidence (mean of the 14) is below this.
  TORCH_ARG(double, min_median_confidence) = 0.4;
  /// m/s: faster root motion from one frame to the next is no person's (a sprinter peaks near 12).
  TORCH_ARG(double, max_root_speed) = 12.0;
  /// Focal length (px) the root depth is read through, as mocap::RootMotionOptions; 0 = max(W, H).
  TORCH_ARG(double, focal) = 0.0;
};

/// Fills r.report's detector confidence, weak frames and root speeds from r.detections,
/// r.cameras, r.crop_to_image and the frame rate, and adds a warning sentence per threshold
/// crossed (frames missing are the capture's to report). The root position is the weak-perspective
/// camera read through a pinhole of focal `o.focal()` (mocap::world_motion's camera_translation).
void assess_plausibility(io::CaptureResult& r, const PlausibilityOptions& o = {});

struct CaptureOptions {
  TORCH_ARG(RefineOptions, refine) = {};
  TORCH_ARG(TrackOptions, track) = {};
  /// Crops: the keypoint box diagonal is scaled to this many crop pixels; 0 (default) = the
  /// network's framing, 150/224 of its input size (camera::box_diagonal_px: SPEC.md §5's 150 px at 224).
  TORCH_ARG(double, target_diagonal) = 0.0;
  /// At most this many frames (0 = all).
  TORCH_ARG(int64_t, max_frames) = 0;
  /// The input's frame rate when > 0, in place of the video's own (an image folder has none: its
  /// result's fps is 0 = unknown, and the outputs then use io::kDefaultFps). Used for the T-pose
  /// search's durations and stored in the result.
  TORCH_ARG(double, fps) = 0.0;
  /// Body model name stored in the result's `model` ("" = the body's own source(): its file, or
  /// "<synthetic>"). The result's model_hash is always body.hash().
  TORCH_ARG(std::string, model_path) = "";
  /// The built-in 2D detector used when no OpenPose folder is given: MoveNet "lightning" or
  /// "thunder" (keypoints/movenet.h; its files come from `./dev.sh deps`).
  TORCH_ARG(std::string, detector) = "lightning";
  /// Folder of the detector's files ("" = $SMPLCAP_MODELS or ~/.cache/smplcap/models).
  TORCH_ARG(std::string, models_dir) = "";
  /// The detector's score threshold (keypoints below it get confidence 0).
  TORCH_ARG(double, min_score) = 0.2;
  /// Detectors often confuse a person's left and right (MoveNet does on whole runs of frames): a
  /// frame whose detections, swapped left for right, fit the single-frame prediction's projected 2D
  /// keypoints better (confidence-weighted mean distance, by more than `left_right_margin` of it)
  /// is swapped before the refinement. false: the detections are used as given.
  TORCH_ARG(bool, fix_left_right) = true;
  TORCH_ARG(double, left_right_margin) = 0.2;
  /// With refine().height() set and refine().tpose_frame() < 0: find the T-pose in the 2D
  /// keypoints (video/tpose.h) and use its middle frame; ConfigError when none lasts long enough.
  TORCH_ARG(TPoseOptions, tpose) = {};
  /// Frames the video declares but that cannot be decoded (a damaged or cut file) are reported
  /// (log, result.report, CLI); with strict they are an IoError instead.
  TORCH_ARG(bool, strict) = false;
  TORCH_ARG(PlausibilityOptions, plausibility) = {};
  /// Each frame's detection against its neighbours (video/track.h, check_detections): flagged frames
  /// (partial, off-size, jumping, missing) are interpolated from the good ones at a lower confidence
  /// before the crops are cut; the result's detection_flags say which.
  TORCH_ARG(DetectionCheckOptions, check) = {};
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
/// mocap::write_motion_outputs). With `openpose_dir` empty the built-in detector
/// (options.detector()) finds the 2D keypoints first. `fps` is the video's, 0 for an image folder
/// (unknown; consumers apply io::kDefaultFps through CaptureResult::frame_rate()).
/// `keypoints_source` records which 2D source was used ("openpose:<dir>" or "movenet-<variant>").
/// With a height and no T-pose frame, the T-pose is found in the 2D keypoints (options.tpose()).
io::CaptureResult capture(const std::string& video, const std::string& openpose_dir, nets::Hmr hmr,
                          const body::SMPL& body, const CaptureOptions& options = {});

/// The pipeline from one person's 2D keypoints already in hand: `detections` [N, 19, 3] (x px,
/// y px, confidence; 0 = undetected), row t for the video's t-th frame; `frame_index` [N] (undefined:
/// 0..N−1); `source` is stored as the result's keypoints_source ("" = "given"). The result's
/// `detections` are the ones the refinement used (after the left/right check of options).
io::CaptureResult capture_from_keypoints(const std::string& video, const at::Tensor& detections, nets::Hmr hmr,
                                         const body::SMPL& body, const CaptureOptions& options = {},
                                         const at::Tensor& frame_index = {}, const std::string& source = "");

/// The left/right check of CaptureOptions::fix_left_right on its own: `detections` [N, 19, 3] and
/// `predicted` [N, 19, 2] (the single-frame projection, same frame as the detections) → which
/// frames [N] bool fit `predicted` better swapped (by more than `margin` of the unswapped
/// confidence-weighted mean distance). Frames with fewer than 4 confident joints are kept.
at::Tensor left_right_swapped(const at::Tensor& detections, const at::Tensor& predicted, double margin = 0.2);

}  // namespace smplcap::video
