// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The capture folder (SPEC.md §7, docs/outputs.md): what one capture leaves on disk, written by one
/// function for the CLI (`smplcap capture`), the demo (each camera's folder and the fused one) and
/// Python (`smplcap.mocap.write_capture_folder`):
///
///   <dir>/result.h5        the capture result (io::write_capture_result)
///   <dir>/loss_curves.png  the refinement's loss terms per iteration (video::write_loss_plot; only
///                          when the result has loss curves, e.g. not a fused result)
///   <dir>/motion.bvh, overlay.mp4, trajectories.png, wrist_height.png, knee_angle.png
///                          the motion outputs (mocap::write_motion_outputs, from the result in memory)
///
/// Example:
/// \code
///   auto result = smplcap::video::capture("walk.mp4", "", hmr, body, opts);
///   auto written = smplcap::mocap::write_capture_folder(result, "walk.mp4", "walk_capture/");
/// \endcode
#pragma once

#include <torch/arg.h>

#include <string>

#include "smplcap/io/capture_result.h"
#include "smplcap/mocap/outputs.h"
#include "smplcap/mocap/world.h"

namespace smplcap::mocap {

struct CaptureFolderOptions {
  /// The motion outputs (BVH, overlay video, plots) and the body model they use.
  TORCH_ARG(MotionOutputOptions, outputs) = {};
  /// Write loss_curves.png when the result has loss curves.
  TORCH_ARG(bool, write_loss_plot) = true;
  /// Find the floor and the foot contacts and measure the world motion's quality (mocap/world.h,
  /// assess_world) into result.h5's contacts and report; the world motion's focal length is
  /// outputs().root().focal() unless world().focal() is set.
  TORCH_ARG(bool, assess_world) = true;
  TORCH_ARG(WorldOptions, world) = {};
};

/// Paths written by write_capture_folder.
struct CaptureFolder {
  std::string result;     ///< <dir>/result.h5
  std::string loss_plot;  ///< <dir>/loss_curves.png, "" when not written
  MotionOutputs outputs;  ///< motion.bvh, the overlay, the plots
  /// The report written into result.h5: the result's with the world quality (assess_world), and
  /// "world motion" and "outputs" appended to
  /// its stage_seconds (and their time to total_seconds) when the result's stages were measured.
  io::CaptureReport report;
  /// The contacts written into result.h5 ([N, 2] int64; undefined without a floor or assess_world).
  at::Tensor contacts;
};

/// Writes the capture folder of `result` into `dir` (created; each file atomically, as its writer
/// does), result.h5 last: a folder holding result.h5 is complete (mocap/corpus.h skips it). `video_or_frames`: the video file or image folder the overlay draws on ("" = grey frames).
CaptureFolder write_capture_folder(const io::CaptureResult& result, const std::string& video_or_frames,
                                   const std::string& dir, const CaptureFolderOptions& options = {});

}  // namespace smplcap::mocap
