// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The end-to-end demo (`smplcap demo`, `./dev.sh demo`): the paper's own task, start to finish,
/// with nothing but the synthetic body model.
///
/// 1. A clip is rendered with the synthetic SMPL-format model (data::make_synthetic_data, format
///    "ipi", motion "arm_raise"): the subject holds a T-pose, then raises the right arm laterally
///    three times and once fast, seen by two cameras 75° apart (camera 1 pitched down 5°), over a
///    tiled floor and a plain wall. The ground truth (motion.bvh, ground_truth.npz) is written
///    beside the frames.
/// 2. 2D keypoints come from the built-in MoveNet detector on those frames (never from the ground
///    truth).
/// 3. Single-frame prediction by a small generator (ResNet-18 at 128 px) trained on the project's
///    synthetic renders by configs/synthetic_small.yaml (embedded here); trained on the first run
///    and cached (cache_dir()/generator_v3.pt: the version names the training data and crop
///    framing, so a change to them retrains), or given with `checkpoint`. It only knows synthetic
///    renders: docs/training.md trains the paper's ResNet-50 on real data with a real SMPL file.
/// 4. Video refinement per camera (Eq. 11–17) with the subject's height, after the detections'
///    left/right check against the single-frame prediction (video::CaptureOptions::fix_left_right); the T-pose frame is found
///    in the 2D keypoints (video/tpose.h), in the camera's own view or, where that view does not
///    show it clearly, in the other (synchronised) camera's. Then the two cameras are fused
///    (mocap/fuse.h).
/// 5. Outputs under `out`: cam<c>/ and fused/ with result.h5, motion.bvh, the plots (cam<c>/ also
///    overlay.mp4), motion.bvh (the fused motion) at the top, wrist_height.png (ground truth,
///    single frame, refined, fused), errors.txt and errors.json: each fit against the rendered
///    ground truth (mocap::compare_to_reference with the time offset known to be 0).
///
/// Example:
/// \code
///   auto report = smplcap::demo::run_demo(smplcap::demo::DemoOptions().out("demo_out"));
///   std::cout << report.to_text();
/// \endcode
#pragma once

#include <torch/arg.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace smplcap::demo {

/// The per-clip pipeline's settings, shared by the demo and `reproduce` (ReproduceOptions).
struct PipelineOptions {
  /// Generator checkpoint ("" = the cached demo generator, trained on the first run).
  TORCH_ARG(std::string, checkpoint) = "";
  /// Cache of the demo generator and its training data ("" = cache_dir()).
  TORCH_ARG(std::string, cache_dir) = "";
  /// Training steps of the demo generator (0 = the config's 300; quick: 60).
  TORCH_ARG(int64_t, train_steps) = 0;
  /// MoveNet variant ("lightning" or "thunder") and the folder of its files ("" = the default cache).
  TORCH_ARG(std::string, detector) = "lightning";
  TORCH_ARG(std::string, models_dir) = "";
  /// Refinement: SGD iterations per window (0 = 100, the paper's) and learning rate: 0.01, ten
  /// times the paper's, since with our loss scale 100 iterations at 0.001 lower the 2D term by under
  /// 2 % (docs/demo.md measures both).
  TORCH_ARG(int64_t, iterations) = 0;
  TORCH_ARG(double, lr) = 1e-2;
  /// Check each frame's detection against its neighbours (video::CaptureOptions::check; issue 28);
  /// false keeps the detections as given (the run before that check, for comparison).
  TORCH_ARG(bool, check_detections) = true;
};

struct DemoOptions {
  /// Output folder (created).
  TORCH_ARG(std::string, out) = "demo_out";
  /// A reduced run for tests: 90 frames and a 60-step generator. Its
  /// numbers check that the pipeline works, they are not results.
  TORCH_ARG(bool, quick) = false;
  /// Frames per camera (0 = 264, 8.8 s at 30 fps; quick: 90). At least 60.
  TORCH_ARG(int64_t, frames) = 0;
  /// The generator, the detector and the refinement.
  TORCH_ARG(PipelineOptions, pipeline) = {};
  /// Write overlay.mp4 for each camera.
  TORCH_ARG(bool, overlay) = true;
  /// Progress lines for every stage.
  TORCH_ARG(bool, progress) = true;
};

/// One fit against the ground truth (NaN where not measured).
struct DemoRow {
  std::string name;  ///< e.g. "cam0 single frame", "cam0 refined", "fused"
  double mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double pa_mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double world_mpjpe_mm = std::numeric_limits<double>::quiet_NaN();  ///< after the heading alignment, no per-frame one
  double heading_deg = 0;  ///< compare's turn about the vertical onto the ground truth's frame
  double accel_error = std::numeric_limits<double>::quiet_NaN();  ///< mm/frame², root-relative (VIBE's)
  double wrist_max_cm = std::numeric_limits<double>::quiet_NaN();  ///< |right-wrist height − truth|
  double wrist_mean_cm = std::numeric_limits<double>::quiet_NaN();
  double wrist_var_cm2 = std::numeric_limits<double>::quiet_NaN();
  double knee_mean_deg = std::numeric_limits<double>::quiet_NaN();  ///< |right-knee angle − truth|
  double knee_max_deg = std::numeric_limits<double>::quiet_NaN();
};

struct DemoReport {
  std::string out;         ///< the output folder
  std::string checkpoint;  ///< the generator used
  bool trained = false;    ///< the generator was trained by this run
  int64_t frames = 0;      ///< frames per camera
  std::vector<int64_t> tpose_frames;        ///< the T-pose frame used per camera
  std::vector<std::string> tpose_sources;  ///< the view it was found in ("cam0", "cam1") per camera
  std::vector<DemoRow> rows;
  /// The table printed at the end (also errors.txt).
  std::string to_text() const;
  /// errors.json's content.
  std::string to_json() const;
};

/// The demo's cache: $SMPLCAP_CACHE/demo, else ~/.cache/smplcap/demo.
std::string cache_dir();

/// The generator the demo uses: options.checkpoint() when given; else the cached one for the step
/// count (options.train_steps(), else 300, or 60 when `quick`), trained first (synthetic sets
/// rendered into the cache, then configs/synthetic_small.yaml) when absent. `trained` says whether
/// it was trained now.
struct GeneratorCheckpoint {
  std::string path;
  bool trained = false;
};
GeneratorCheckpoint demo_generator(const PipelineOptions& options, bool quick = false);

/// Runs the demo (file comment). ConfigError for bad options; IoError when the MoveNet files are
/// missing (naming `./dev.sh deps`).
DemoReport run_demo(const DemoOptions& options = {});

}  // namespace smplcap::demo
