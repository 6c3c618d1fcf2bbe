// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The capture result: the one type for a capture's per-frame SMPL motion, in memory and on disk
/// (HDF5, one file per capture, readable by h5py; layout in docs/video.md). What `video::capture`
/// returns, what `smplcap capture` writes, and what every consumer takes (BVH export, the motion
/// outputs, fusion, the comparison, Python's `smplcap.io.CaptureResult`).
///
/// Parameters. The refined fit is `theta` [N, 85] = [s, tx, ty | pose 72 | betas 10] (HMR order);
/// `cameras`, `poses` and `betas` are the same numbers split. A result needs one of the two forms
/// (derive_parameters() makes the other); the single-frame initialisation (`*_init`) likewise,
/// optionally. Files hold both forms. validate() refuses the two forms disagreeing: after changing
/// one in memory, reset the other (`r.theta = {}`) and call derive_parameters().
///
/// Frame rate. `fps` 0 means unknown (an image folder has none); consumers that need a frame time
/// (BVH's Frame Time, plots over seconds, the overlay video, the comparison's clock) take
/// frame_rate(), which falls back to kDefaultFps.
///
/// Example:
/// \code
///   smplcap::io::CaptureResult r = smplcap::io::read_capture_result("out/result.h5");
///   r.theta;          // [N, 85] float64
///   r.keypoints_2d;   // [N, 19, 2] image pixels
///   r.frame_rate();   // fps, or 30 when the file does not know it
///   smplcap::io::write_capture_result("copy.h5", r);  // every field read is written back
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace smplcap::io {

/// Frame rate used where a result's `fps` is unknown (0): the common video rate.
inline constexpr double kDefaultFps = 30.0;

/// What a capture found about its own input and output (docs/video.md, "Plausibility report"):
/// video::capture fills it, the result file keeps it (root attributes report_*), the CLI prints
/// `warnings`. Counts of -1 and NaN mean "not measured" (a result made elsewhere).
struct CaptureReport {
  int64_t frames_declared = 0;       ///< frames the video file declares (0 = unknown, e.g. an image folder)
  int64_t frames_missing = 0;        ///< of those, frames not decoded (a damaged or cut video)
  int64_t first_missing_frame = -1;  ///< the first frame not decoded; -1 = none
  /// Detector confidence over the clip: per frame the mean of the 14 body keypoints' confidences
  /// (0 for undetected ones); the median and the largest over the frames.
  double confidence_median = std::numeric_limits<double>::quiet_NaN();
  double confidence_max = std::numeric_limits<double>::quiet_NaN();
  int64_t weak_frames = -1;          ///< frames with too few confident body keypoints (video::PlausibilityOptions)
  double root_speed_max = std::numeric_limits<double>::quiet_NaN();  ///< m/s, the fastest frame-to-frame root motion
  int64_t fast_root_steps = -1;      ///< frame-to-frame steps faster than any person moves
  /// Frames whose detection did not hold against its neighbours (video::check_detections; their
  /// rows of CaptureResult::detection_flags are non-zero), repaired from the good frames.
  int64_t detections_flagged = -1;
  /// Quality without ground truth (eval/quality.h; mocap::assess_world fills them from the world
  /// motion over the fitted floor): the mean norm of the world joints' third difference (m/s³);
  /// the mean horizontal motion of a foot in contact (mm/frame); the fraction of frames with a foot
  /// below the floor by more than eval::QualityOptions::below_floor_m; the floor plane's tilt
  /// against the camera's level (degrees, NaN = no floor found); frames with a foot in contact.
  double jitter = std::numeric_limits<double>::quiet_NaN();
  double foot_sliding_mm = std::numeric_limits<double>::quiet_NaN();
  double below_floor_fraction = std::numeric_limits<double>::quiet_NaN();
  double floor_tilt_deg = std::numeric_limits<double>::quiet_NaN();
  int64_t contact_frames = -1;
  /// One plain sentence per problem found (empty: none); the CLI prints them.
  std::vector<std::string> warnings;
  /// Wall seconds per pipeline stage, in the order run (video::capture: "decode", "detect", "crop",
  /// "encode", "refine"; mocap::write_capture_folder: "world motion", "outputs"; the CLI: "load"
  /// first); empty = not measured. Kept in the file as root attribute report_stage_seconds, one
  /// "name=seconds" line each (docs/benchmarks.md, "The pipeline end to end").
  std::vector<std::pair<std::string, double>> stage_seconds;
  /// Wall seconds of the whole (0 = not measured); total − Σ stage_seconds is the time outside the stages.
  double total_seconds = 0.0;
};

/// One capture. Per-frame tensors share N; any may be undefined when not available (reading
/// accepts files without the optional ones; writing skips undefined ones). Dtypes: the reader
/// returns float64 (int64 for `frame_index`); producers may hold float32; to() converts.
struct CaptureResult {
  at::Tensor theta, theta_init;                ///< [N, 85] HMR order [s, tx, ty | pose 72 | betas 10]
  at::Tensor poses, poses_init;                ///< [N, 72] axis-angle (global_orient 3 | body_pose 69), model frame
  at::Tensor betas, betas_init;                ///< [N, 10]
  at::Tensor cameras, cameras_init;            ///< [N, 3] weak perspective s, tx, ty (normalised crop frame)
  at::Tensor joints, joints_init;              ///< [N, 24, 3] SMPL joints, model frame (x right, y down, z forward), metres
  at::Tensor keypoints, keypoints_init;        ///< [N, 19, 3] LSP-14 + 5 face, model frame, metres
  at::Tensor keypoints_2d, keypoints_2d_init;  ///< [N, 19, 2] projected keypoints, image pixels
  at::Tensor detections;                       ///< [N, 19, 3] input keypoints (x px, y px, confidence)
  at::Tensor crop_to_image;                    ///< [N, 2, 3] float64: x_img = A[:, :2]·x_norm + A[:, 2]
  at::Tensor frame_index;                      ///< [N] int64 video frame numbers
  /// [N] int64 bit flags of the detection check (video::check_detections; 0 = the frame's detection
  /// held against its neighbours, else video::DetectionFlag bits: partial, size, jump, missing).
  /// A flagged frame's `detections` are interpolated from the good neighbours at a lower confidence.
  at::Tensor detection_flags;
  /// [N, 2] int64 foot contact (1 = in contact) of the left and right foot (SMPL ankles), found in
  /// the world motion over the fitted floor (mocap::find_contacts); undefined = not found (no floor).
  at::Tensor contacts;
  /// Loss terms by name ("2d", "3d_init", "smooth", "height", "total"): [windows, iterations].
  std::map<std::string, at::Tensor> loss;
  double fps = 0.0;  ///< frames per second; 0 = unknown (frame_rate() applies kDefaultFps)
  int64_t image_width = 0, image_height = 0;  ///< pixels; 0 = unknown
  double height = std::numeric_limits<double>::quiet_NaN();  ///< subject height (m), NaN if unknown
  int64_t tpose_frame = -1;        ///< frame of the T-pose the height term used; -1 = none
  std::string projection = "paper";  ///< "paper" (Eq. 3: x̂ = s·Π(X) + t) or "hmr" (x̂ = s·(Π(X) + t)); camera::projection_name
  std::string model;               ///< body model path ("" or "<synthetic>" for the synthetic model)
  /// body::SMPL::hash() of the model the capture used ("" = not recorded: an older file). Consumers
  /// (BVH export, motion outputs, fusion, comparison) refuse a model with another hash
  /// (mocap::check_result_model).
  std::string model_hash;
  /// Where `detections` came from: "openpose:<folder>", "movenet-lightning", "movenet-thunder",
  /// "given" (passed in memory), "" = not recorded.
  std::string keypoints_source;
  CaptureReport report;            ///< what the capture found about its input (frames missing, plausibility)
  std::string smplcap_version;     ///< the writer's version; write_capture_result fills it when empty
  /// The file this result was read from ("" for one made in memory), for messages. Not stored:
  /// it would only name the file itself.
  std::string source;

  /// Frames N: the first defined of theta, poses, theta_init, poses_init; 0 when none is.
  int64_t num_frames() const;
  /// `fps` when known (> 0), else kDefaultFps: the one place the fallback is applied.
  double frame_rate() const;
  /// Fills the missing form of the parameters, for the refined fit and for `*_init`: theta from
  /// cameras, poses and betas (all three defined), or the three from theta; betas [1, 10] are
  /// expanded to [N, 10]. Returns *this.
  CaptureResult& derive_parameters();
  /// Checks the result: theta or all of cameras, poses and betas; every defined per-frame tensor
  /// [N, ...] with its trailing shape; theta agreeing with cameras/poses/betas where both are given;
  /// fps finite and ≥ 0; projection "paper" or "hmr". ConfigError naming `what` and the field.
  void validate(const std::string& what) const;
  /// A copy with the floating-point tensors (not `crop_to_image`, kept float64) in `dtype` on the
  /// CPU, `frame_index` int64 (0..N−1 when undefined), and the parameters derived.
  CaptureResult to(at::ScalarType dtype) const;
  /// Frames [start, start + count) of every per-frame tensor (loss curves and metadata kept).
  CaptureResult slice_frames(int64_t start, int64_t count) const;
  /// The frames at rows `rows` (int64 [M], in range) of every per-frame tensor, `frame_index` with
  /// them (so the kept frames keep their numbers and times); loss curves and metadata kept.
  CaptureResult select_frames(const at::Tensor& rows) const;
};

/// Writes `r` atomically (temp file + rename) with both forms of the parameters (derived where
/// missing), every defined tensor (float32; crop_to_image float64, frame_index int64, 0..N−1 when
/// undefined), loss/<term> and the metadata as root attributes. ConfigError naming `path` and the
/// field when validate() fails.
void write_capture_result(const std::string& path, const CaptureResult& r);
/// Reads a capture result file (write_capture_result's, or any producer of the same names):
/// theta [N, 85] or poses [N, 72] + betas [N|1, 10] + cameras [N, 3] required, the rest optional;
/// metadata as root attributes or scalar datasets under meta/ (the attribute wins). Tensors are
/// float64; the parameters are derived; `source` = path. FormatError naming the file and the
/// dataset or attribute otherwise.
CaptureResult read_capture_result(const std::string& path);

}  // namespace smplcap::io
