// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The viewer page of a capture (docs/outputs.md, "The viewer page"): one self-contained HTML file
/// that shows the body mesh animated in 3D (three.js: the skinned mesh of mocap::motion_to_gltf,
/// the floor, the root's path over it and a marker under the pelvis, the feet in contact marked on
/// the floor), beside the capture's overlay video when there is one, a time slider (and play button)
/// that moves all of them, the foot-contact strip with a time cursor (CaptureResult::contacts; the
/// page says when the result has none), the quality panel (the report's jitter, foot sliding, time
/// below the floor, floor tilt, contact frames, rejected detections) and the plots of the capture
/// folder as images. One camera or fused: any capture result.
///
/// Self-contained: three.js (build/three.module.js, three.core.js and OrbitControls from the npm
/// copy ./dev.sh deps installs, SMPLCAP_NPM_DIR, default ~/.cache/smplcap/npm) is inlined through
/// an import map of data: URLs, the motion and the plots (PNG as data: URLs) too; nothing is fetched
/// from the network when the page is opened. The one file it refers to is the video, by a path
/// relative to the page (a video inlined would make the page as large as the video).
///
/// Example:
/// \code
///   smplcap::view::write_folder_page("out/walk");                // out/walk/view.html
///   auto r = smplcap::io::read_capture_result("fused.h5");
///   smplcap::view::write_page(smplcap::mocap::load_result_model(r), r, "fused.html");
/// \endcode
#pragma once

#include <torch/arg.h>

#include <string>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/mocap/motion.h"

namespace smplcap::view {

struct PageOptions {
  /// The folder holding node_modules/three ("" = $SMPLCAP_NPM_DIR, else ~/.cache/smplcap/npm).
  TORCH_ARG(std::string, npm_dir) = "";
  /// A video shown beside the mesh and moved by the slider ("" = none); the page refers to it by a
  /// path relative to the page's folder.
  TORCH_ARG(std::string, video) = "";
  /// PNG images embedded below (e.g. wrist_height.png, knee_angle.png, the loss plot).
  TORCH_ARG(std::vector<std::string>, plots) = {};
  /// The page's title ("" = the result's file name).
  TORCH_ARG(std::string, title) = "";
  /// Mesh colour, RGB 0..1 (sRGB).
  TORCH_ARG(std::vector<double>, color) = std::vector<double>({0.40, 0.62, 0.95});
  TORCH_ARG(mocap::RootMotionOptions, root) = {};
};

/// Writes the page of `r` (body model `model`) to `path` atomically; returns `path`. IoError naming
/// the file when three.js is not where PageOptions::npm_dir says (with the command that installs
/// it) or a plot cannot be read; the errors of mocap::world_motion for the result.
std::string write_page(const body::SMPL& model, const io::CaptureResult& r, const std::string& path,
                       const PageOptions& options = {});

/// The page of a capture folder `dir` (mocap's capture folder: result.h5, overlay.mp4 or .avi,
/// *.png plots): `out` ("" = dir/view.html), the model the result names unless `model` is given,
/// the overlay video and every PNG of the folder (sorted by name) unless `options` names its own.
/// `dir` may also be a result file (.h5): its folder is then the capture folder. IoError naming
/// the folder when it holds no result.h5.
std::string write_folder_page(const std::string& dir, const std::string& out = "", const std::string& model = "",
                              PageOptions options = {});

}  // namespace smplcap::view
