// SPDX-License-Identifier: BSD-3-Clause
// Private to the demo module: one rendered two-camera clip through the paper's pipeline (MoveNet,
// single frame, refinement with the height, fusion) and its comparisons with the clip's ground
// truth. `smplcap demo` runs it on one clip, `smplcap reproduce` on each Section 3 task.
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>
#include <string>
#include <vector>

#include "smplcap/body/smpl.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/keypoints/movenet.h"
#include "smplcap/mocap/compare.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/capture.h"

namespace smplcap::demo::detail {

inline constexpr double kFps = 30.0;

/// The rendered clip of the demo and the reproduction: 640×480, focal 650 px, cameras 3.6 m from
/// the centre point, 75° apart, camera 1 pitched down 5°, a floor; the arm-raise motion.
data::SyntheticDataOptions clip_options(int64_t frames);

/// The single-frame fit of a capture as a result of its own (the *_init fields as the fit).
io::CaptureResult single_frame(const io::CaptureResult& r);

struct ClipOptions {
  std::string model_path;     ///< the body model file the results name
  int64_t iterations = 100;   ///< refinement iterations per window
  double lr = 1e-2;           ///< refinement learning rate
  bool check_detections = true;  ///< video::CaptureOptions::check().enabled()
  std::string detector = "lightning";
  bool progress = true;
  bool write_outputs = true;  ///< cam<c>/ and fused/ folders with result.h5, motion.bvh, plots
  bool overlay = true;        ///< ... and overlay.mp4 per camera
  /// The T-pose frame to use when neither view shows one the detector finds (the clip's script
  /// knows its hold); −1 = an error instead.
  int64_t fallback_tpose_frame = -1;
  /// Progress hook for the stages ("camera 0: MoveNet 2D keypoints", ...); may be empty.
  std::function<void(const std::string&)> stage;
};

struct ClipRun {
  double height = 0;          ///< the subject's height (ground_truth.npz)
  double focal = 0;           ///< the cameras' focal length (px, ground_truth.npz K[0][0][0])
  at::Tensor extrinsics;      ///< [2, 3, 3] world → camera
  io::Bvh reference;          ///< the ground-truth motion
  std::vector<at::Tensor> detections;  ///< MoveNet's, per camera [N, 19, 3]
  std::vector<int64_t> tpose_frames;
  std::vector<std::string> tpose_sources;  ///< "cam0"/"cam1": the view the T-pose was found in; "script": the fallback
  std::vector<io::CaptureResult> results;  ///< refined, per camera
  io::CaptureResult fused;
  std::vector<mocap::Comparison> single, refined;  ///< per camera, against the ground truth
  mocap::Comparison fused_cmp;
};

/// The comparison options of both tools: the time offset known (0: frames and motion.bvh start
/// together) and the root motion read through the clip's focal length (`focal` px, the rendered
/// cameras' K[0, 0]; 0 = the library's max(W, H), 640 for these clips where they render at 650).
mocap::CompareOptions compare_options(double focal = 0);

/// Runs the pipeline on the clip rendered at `clip` (make_synthetic_data format ipi, one sequence);
/// outputs under `out` when options.write_outputs.
ClipRun run_clip(const std::string& clip, const std::string& out, const body::SMPL& model, const nets::Hmr& hmr,
                 keypoints::MoveNet& detector, const ClipOptions& options);

/// The capture options run_clip uses for camera `c` (tests and the ablation vary its refinement).
video::CaptureOptions capture_options(const ClipRun& run, int c, const ClipOptions& options);

/// Right-wrist height over time: ground truth, camera 0's single frame and refined fits, the fused
/// fit (the paper's Figures 6–8 and 12–15), as a PNG.
void write_wrist_height_figure(const ClipRun& run, const std::string& path, const std::string& title);

/// The frame folder of camera `c` of the clip.
std::string clip_frames(const std::string& clip, int c);

}  // namespace smplcap::demo::detail
