// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The paper's experiments reproduced on rendered clips with ground truth (`smplcap reproduce`,
/// docs/reproduction.md).
///
/// Section 3's tasks, each rendered with the synthetic body model and seen by the demo's two
/// cameras (75° apart, camera 1 pitched down 5°, a floor; demo/demo.h):
/// - speed: the arm raise slow (3 × 2 s) and fast (4 × 0.8 s);
/// - position: the subject 50 cm from the centre point to its left, right, front (towards camera
///   0) and rear (the centre is the slow task);
/// - orientation: the subject turned 90° left, 90° right and 180° (front is the slow task);
/// - complex: crossing the arms, kneeling as to tie a shoe, jumping, walking back and forth
///   (data::complex_motion); walking is measured by the right knee's angle, as in the paper.
/// Each runs the demo's pipeline (MoveNet 2D keypoints, the single-frame generator, refinement
/// with the height, fusion) and is compared with its ground truth by mocap::compare_to_reference:
/// the paper's measure (right-wrist height above the floor: max, mean, variance of the absolute
/// deviation, cm) per camera and fused, then MPJPE, PA-MPJPE, the root-relative acceleration error
/// and foot skating as extra columns.
/// On the slow task: the Section 2.3.1 ablation (each term of Eq. 17 removed in turn, camera 0, the
/// paper's left camera) and the Section 2.3.2 video-versus-single-frame comparison, both on the
/// paper's metric (the mean wrist-height error) with MPJPE beside it.
/// Outputs under `out`: tables.md (the tables beside the paper's values), results.json, and per
/// task <task>/ with cam0.h5, cam1.h5 and fused.h5 (the refined capture results; their *_init
/// fields hold the single-frame fits) and wrist_height.png (wrist height over time: ground truth,
/// single frame, refined, fused). The ground truth motion is <task>/truth.bvh.
///
/// Example:
/// \code
///   auto rep = smplcap::demo::run_reproduce(smplcap::demo::ReproduceOptions().out("repro").quick(true));
///   std::cout << rep.to_markdown();
/// \endcode
#pragma once

#include <torch/arg.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "smplcap/demo/demo.h"

namespace smplcap::demo {

struct ReproduceOptions {
  /// Output folder (created).
  TORCH_ARG(std::string, out) = "reproduce_out";
  /// A reduced run for tests and CI: 60 frames per clip (each whole script compressed into them) and the demo's 60-step generator. Its
  /// numbers check that the experiments run, they are not results.
  TORCH_ARG(bool, quick) = false;
  /// Frames per camera and task (0 = 264; quick: 60). At least 60.
  TORCH_ARG(int64_t, frames) = 0;
  /// Tasks to run ("" = all): slow, fast, left, right, front, rear, turned_left, turned_right, back,
  /// crossing_arms, kneel, jump, walk.
  TORCH_ARG(std::vector<std::string>, tasks) = {};
  /// Run the ablation on the slow task (needs "slow").
  TORCH_ARG(bool, ablation) = true;
  /// The demo's pipeline: the generator, the detector and the refinement (demo/demo.h).
  TORCH_ARG(PipelineOptions, pipeline) = {};
  /// Keep each task's rendered clip under out/clips/ (removed after the task otherwise).
  TORCH_ARG(bool, keep_clips) = false;
  TORCH_ARG(bool, progress) = true;
};

/// One fit of one task against its ground truth.
struct ReproduceRow {
  std::string group;  ///< speed, position, orientation, complex
  std::string task;   ///< slow, fast, left, ...
  std::string fit;    ///< "cam0 single", "cam0", "cam1 single", "cam1", "fused"
  double wrist_max_cm = std::numeric_limits<double>::quiet_NaN();
  double wrist_mean_cm = std::numeric_limits<double>::quiet_NaN();
  double wrist_var_cm2 = std::numeric_limits<double>::quiet_NaN();
  double mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double pa_mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double accel_error = std::numeric_limits<double>::quiet_NaN();  ///< mm/frame², root-relative
  double foot_skating = std::numeric_limits<double>::quiet_NaN();  ///< mm/frame
  double paper_mean_cm = std::numeric_limits<double>::quiet_NaN();  ///< the paper's mean, where its text gives it
  std::string paper_note;  ///< what the paper's text says otherwise (the complex tasks' bounds)
  double knee_max_deg = std::numeric_limits<double>::quiet_NaN();  ///< |right-knee angle − truth|
  double knee_mean_deg = std::numeric_limits<double>::quiet_NaN();
  double knee_var_deg2 = std::numeric_limits<double>::quiet_NaN();
};

/// One line of the ablation: the refinement without `removed` ("" = all terms).
struct AblationRow {
  /// "", "2d", "3d_init", "smooth", "height"; "height_m2": no term removed, the height term at its
  /// weight on (Δh in m)² instead of cm² (the units decision measured, docs/training.md).
  std::string removed;
  double wrist_mean_cm = std::numeric_limits<double>::quiet_NaN();
  double mpjpe_mm = std::numeric_limits<double>::quiet_NaN();
  double change_pct = 0;  ///< of wrist_mean_cm against the full refinement
  double paper_change_pct = std::numeric_limits<double>::quiet_NaN();
};

struct ReproduceReport {
  std::string out, checkpoint;
  int64_t frames = 0;
  std::vector<ReproduceRow> rows;
  std::vector<AblationRow> ablation;
  std::vector<std::string> tpose;  ///< per task: the T-pose frame used per camera and where it came from
  /// Video versus single frame on the slow task, per camera: the change of the mean wrist-height
  /// error (%) and of MPJPE (%), beside the paper's (−22.7 % left camera, −41.7 % right).
  std::vector<double> video_change_pct, video_mpjpe_change_pct;
  std::string to_markdown() const;
  std::string to_json() const;
};

/// The task names in their order.
std::vector<std::string> reproduce_tasks();

/// Runs the experiments (file comment). ConfigError for an unknown task or bad options.
ReproduceReport run_reproduce(const ReproduceOptions& options = {});

}  // namespace smplcap::demo
