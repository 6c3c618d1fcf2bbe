// SPDX-License-Identifier: BSD-3-Clause
// The capture pipeline (video/capture.h).
#include "smplcap/video/capture.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <tuple>

#include "smplcap/body/joint_sets.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/core/progress.h"
#include "smplcap/io/frames.h"
#include "smplcap/keypoints/movenet.h"

namespace smplcap::video {

io::CaptureResult to_capture_result(const RefineResult& r, const at::Tensor& A, const at::Tensor& detections,
                                    const at::Tensor& frame_index, const RefineOptions& o) {
  io::CaptureResult c;
  c.theta = r.theta;
  c.theta_init = r.theta_init;
  c.poses = r.poses;
  c.poses_init = r.poses_init;
  c.betas = r.betas;
  c.betas_init = r.betas_init;
  c.cameras = r.cameras;
  c.cameras_init = r.cameras_init;
  c.joints = r.joints;
  c.joints_init = r.joints_init;
  c.keypoints = r.keypoints;
  c.keypoints_init = r.keypoints_init;
  if (A.defined()) {
    c.crop_to_image = A.to(torch::kDouble);
    c.keypoints_2d = camera::crop_to_image_points(r.keypoints_2d, A);
    c.keypoints_2d_init = camera::crop_to_image_points(r.keypoints_2d_init, A);
  }
  c.detections = detections;
  c.frame_index = frame_index.defined() ? frame_index.to(torch::kLong)
                                        : torch::arange(r.theta.size(0), torch::kLong);
  c.loss = {{"2d", r.losses.loss_2d},
            {"3d_init", r.losses.loss_3d_init},
            {"smooth", r.losses.loss_smooth},
            {"height", r.losses.loss_height},
            {"total", r.losses.total}};
  c.height = o.height();
  c.tpose_frame = o.tpose_frame();
  c.projection = camera::projection_name(o.projection());
  return c;
}

namespace {

/// The T-pose frame the refinement uses: the given one, or (with a height) the one found in `det`.
RefineOptions with_tpose(RefineOptions r, const at::Tensor& det, double fps, const CaptureOptions& o,
                         const std::string& what) {
  if (std::isnan(r.height()) || r.tpose_frame() >= 0) return r;
  auto t = find_tpose(det, fps > 0 ? fps : io::kDefaultFps, o.tpose());
  SMPLCAP_CHECK(t.found(), ConfigError, what, ": a height was given but no T-pose was found in the 2D keypoints (arms ",
                "horizontal and legs straight for at least ", o.tpose().min_duration(),
                " s); give the frame with --tpose-frame (Python: tpose_frame=) or leave the height out");
  log_info(what, ": T-pose found in frames [", t.start, ", ", t.end, "), using frame ", t.frame, " for the height term");
  r.tpose_frame(t.frame);
  return r;
}

}  // namespace

void assess_plausibility(io::CaptureResult& r, const PlausibilityOptions& o) {
  io::CaptureReport& q = r.report;
  const int64_t n = r.num_frames();
  if (n == 0) return;
  if (r.detections.defined() && r.detections.size(0) == n) {
    // The 14 body keypoints (LSP-14); the 5 face ones say little about whether a body was seen.
    const at::Tensor c = r.detections.narrow(1, 0, 14).select(2, 2).to(torch::kDouble).clamp_min(0);
    const at::Tensor per_frame = c.mean(1);  // [n]
    q.confidence_median = per_frame.median().item<double>();
    q.confidence_max = per_frame.max().item<double>();
    q.weak_frames = ((c >= o.confident_score()).sum(1) < o.min_confident_keypoints()).sum().item<int64_t>();
    if (double(q.weak_frames) > o.max_weak_fraction() * double(n))
      q.warnings.push_back(smplcap::str(q.weak_frames, " of ", n, " frames have fewer than ", o.min_confident_keypoints(),
                                        " of the 14 body keypoints at confidence >= ", o.confident_score(),
                                        ": the detector hardly saw a person there (is anyone in the video?)."));
    if (q.confidence_median < o.min_median_confidence())
      q.warnings.push_back(smplcap::str("the detector's confidence over the clip is low (median of the per-frame mean ",
                                        q.confidence_median, ", largest ", q.confidence_max, ", below ",
                                        o.min_median_confidence(), "): the keypoints may not be a person's."));
  }
  if (r.cameras.defined() && r.cameras.size(0) == n && n >= 2) {
    // Root position through a pinhole (mocap::world_motion's camera_translation): Z = f / (a·s).
    const at::Tensor s = r.cameras.select(1, 0).to(torch::kDouble);
    at::Tensor t = r.cameras.narrow(1, 1, 2).to(torch::kDouble);
    if (r.projection == "hmr") t = t * s.unsqueeze(1);
    const double W = double(r.image_width), H = double(r.image_height);
    double f = o.focal() > 0 ? o.focal() : std::max(W, H);
    if (f <= 0) f = 1000;
    at::Tensor A = r.crop_to_image.defined() ? r.crop_to_image.to(torch::kDouble)
                                             : torch::tensor({1.0, 0.0, 0.0, 0.0, 1.0, 0.0}, torch::kDouble).view({1, 2, 3}).expand({n, 2, 3});
    const at::Tensor A2 = A.narrow(2, 0, 2);
    const at::Tensor a = torch::linalg_det(A2).abs().sqrt();
    const at::Tensor p0 = torch::matmul(A2, t.unsqueeze(2)).squeeze(2) + A.select(2, 2);
    const at::Tensor Z = f / (a * s).clamp_min(1e-12);
    const auto centre = camera::image_centre(r.image_width, r.image_height);  // the principal point
    const at::Tensor c0 = torch::tensor({centre[0], centre[1]}, torch::kDouble);
    const at::Tensor T = torch::cat({(p0 - c0) * (Z / f).unsqueeze(1), Z.unsqueeze(1)}, 1);
    at::Tensor dt = torch::ones({n - 1}, torch::kDouble);
    if (r.frame_index.defined() && r.frame_index.numel() == n)
      dt = (r.frame_index.narrow(0, 1, n - 1) - r.frame_index.narrow(0, 0, n - 1)).to(torch::kDouble).clamp_min(1);
    const at::Tensor speed = (T.narrow(0, 1, n - 1) - T.narrow(0, 0, n - 1)).norm(2, 1) * r.frame_rate() / dt;
    q.root_speed_max = speed.max().item<double>();
    q.fast_root_steps = (speed > o.max_root_speed()).sum().item<int64_t>();
    if (q.fast_root_steps > 0) {
      const int64_t first = speed.gt(o.max_root_speed()).nonzero()[0][0].item<int64_t>();
      q.warnings.push_back(smplcap::str("the root moves faster than any person in ", q.fast_root_steps, " of ", n - 1,
                                        " frame steps (up to ", q.root_speed_max, " m/s, the first at frames ", first,
                                        "-", first + 1, "; a sprinter peaks near ", o.max_root_speed(),
                                        " m/s): the depth or position jumps, the motion is not to be trusted there."));
    }
  }
}

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// Units of the 2D keypoints capture takes: image pixels of the W × H frames, as the refiner checks
/// its crop coordinates. Normalised ones (every detected joint within ±kMaxNormalised) and ones
/// mostly far outside the frames (another resolution) are refused.
void check_keypoint_units(const at::Tensor& det, int64_t W, int64_t H, const std::string& video) {
  if (W <= 16 || H <= 16) return;
  const at::Tensor seen = det.select(2, 2) > 0;  // [N, 19]
  const int64_t n = seen.sum().item<int64_t>();
  if (n == 0) return;
  const at::Tensor xy = det.narrow(2, 0, 2);
  constexpr double kMaxNormalised = 1.5;
  const double largest = xy.abs().amax(-1).masked_select(seen).max().item<double>();
  SMPLCAP_CHECK(largest > kMaxNormalised, ConfigError, video, ": every detected 2D keypoint lies within ±",
                kMaxNormalised, " (largest |x|, |y| = ", largest,
                "): capture takes image pixels (x px, y px, confidence), not normalised coordinates. Multiply "
                "fractions by the frame size (", W, " x ", H, "); map crop coordinates with "
                "camera::crop_to_image_points (Python smplcap.camera.crop_to_image_points)");
  const at::Tensor x = xy.select(2, 0), y = xy.select(2, 1);
  const at::Tensor far = ((x < -double(W)) | (x > 2.0 * double(W)) | (y < -double(H)) | (y > 2.0 * double(H))) & seen;
  const int64_t n_far = far.sum().item<int64_t>();
  SMPLCAP_CHECK(2 * n_far <= n, ConfigError, video, ": ", n_far, " of the ", n,
                " detected 2D keypoints lie more than a frame's size outside the ", W, " x ", H,
                " frames: are they image pixels of another resolution?");
}

/// The checkpoint's own record (nets::TrainingRecord) against this capture: warned once, plainly.
void training_warnings(io::CaptureResult& c, const nets::HmrImpl& hmr, const body::SMPL& body, const std::string& video) {
  const nets::TrainingRecord& t = hmr.trained_on;
  if (!t.known) return;
  const std::string ckpt = t.checkpoint.empty() ? std::string("the checkpoint") : t.checkpoint;
  if (t.synthetic_renders_only && !body::is_synthetic_data(video))
    c.report.warnings.push_back(smplcap::str(ckpt, " was trained on synthetic renders only (make-synthetic-data): on a "
                                             "real video its poses and shapes are not to be trusted; train on real "
                                             "images first (docs/training.md)."));
  if (!t.body_model_hash.empty() && t.body_model_hash != body.hash())
    c.report.warnings.push_back(smplcap::str(ckpt, " was trained with the body model ", t.body_model, " (SHA-256 ",
                                             t.body_model_hash, "), this capture uses ",
                                             body.source().empty() ? std::string("another") : body.source(), " (SHA-256 ",
                                             body.hash(), "): its shapes are of the other body."));
}
}  // namespace

at::Tensor left_right_swapped(const at::Tensor& detections, const at::Tensor& predicted, double margin) {
  SMPLCAP_CHECK(detections.dim() == 3 && detections.size(1) == 19 && detections.size(2) == 3 && predicted.dim() == 3 &&
                    predicted.size(0) == detections.size(0) && predicted.size(1) == 19 && predicted.size(2) == 2,
                ConfigError, "left_right_swapped: detections [N, 19, 3] and predicted [N, 19, 2] expected, got ",
                detections.sizes(), " and ", predicted.sizes());
  const auto perm = torch::tensor(body::keypoint_flip_permutation(), torch::kLong);
  auto det = detections.to(torch::kDouble), pred = predicted.to(torch::kDouble);
  auto fit = [&](const at::Tensor& d) {
    auto c = d.select(2, 2).clamp_min(0);
    auto dist = (d.narrow(2, 0, 2) - pred).norm(2, -1);
    return std::make_pair((c * dist).sum(1) / c.sum(1).clamp_min(1e-9), (c > 0).sum(1));
  };
  auto [as_given, n] = fit(det);
  auto [swapped, n_swapped] = fit(det.index_select(1, perm));
  return (swapped < (1.0 - margin) * as_given) & (n >= 4);
}

io::CaptureResult capture_from_keypoints(const std::string& video, const at::Tensor& detections, nets::Hmr hmr,
                                         const body::SMPL& body, const CaptureOptions& o, const at::Tensor& frame_index,
                                         const std::string& source) {
  const auto started = Clock::now();
  double decode_s = 0, crop_s = 0, encode_s = 0, refine_s = 0;
  SMPLCAP_CHECK(detections.defined() && detections.dim() == 3 && detections.size(1) == 19 && detections.size(2) == 3,
                ConfigError, video, ": the 2D keypoints must be [N, 19, 3] (x px, y px, confidence)",
                detections.defined() ? smplcap::str(", got ", detections.sizes()) : std::string(", got none"));
  io::FrameReader frames(video);
  int64_t N = detections.size(0);
  SMPLCAP_CHECK(N > 0, ConfigError, video, ": no 2D keypoints (0 frames)");
  SMPLCAP_CHECK(!frame_index.defined() || frame_index.numel() == N, ConfigError, video, ": ", frame_index.numel(),
                " frame numbers for ", N, " frames of keypoints");
  if (frames.count() > 0) N = std::min(N, frames.count());
  if (o.max_frames() > 0) N = std::min(N, o.max_frames());
  auto det = detections.narrow(0, 0, N).to(torch::kCPU, torch::kFloat);
  SMPLCAP_CHECK(torch::isfinite(det).all().item<bool>(), ConfigError, video, ": the 2D keypoints hold NaN or Inf");
  check_keypoint_units(det, frames.width(), frames.height(), video);
  // Detections that hold: each frame against its neighbours, the flagged ones repaired before cropping.
  const DetectionCheck checked = check_detections(det, o.check());
  at::Tensor flags = checked.flags;
  if (checked.flagged > 0 && checked.repaired) det = checked.keypoints;
  auto boxes = camera::keypoint_boxes(det, o.track().min_confidence());
  SMPLCAP_CHECK(!torch::isnan(boxes).any().item<bool>(), ConfigError, video,
                ": no frame has a person with at least 2 keypoints",
                source.empty() ? std::string() : smplcap::str(" (2D keypoints from ", source, ")"));
  const double fps = o.fps() > 0 ? o.fps() : frames.fps();
  const RefineOptions refine_options = with_tpose(o.refine(), det, fps, o, video);
  // One crop per frame: the network input below and the crop ↔ image maps of the result.
  const nets::CropOptions crop = hmr->crop_options(nets::CropOptions().box_diagonal(o.target_diagonal()));
  const auto transforms = camera::box_crop_transforms(boxes, crop);
  auto A = camera::normalized_to_image_matrices(transforms);

  // Encode every frame once, in batches, while reading the video (SPEC.md §6).
  const bool was_training = hmr->is_training();
  hmr->eval();
  const auto bs = std::max<int64_t>(1, refine_options.encode_batch());
  const auto dev = hmr->encoder->conv1->weight.device();
  std::vector<at::Tensor> zs, batch;
  int64_t width = frames.width(), height = frames.height();
  int64_t decoded = N;  // frames read; fewer than N when the video ends (is damaged) early
  {
    torch::NoGradGuard ng;
    std::unique_ptr<Progress> progress;
    if (refine_options.progress()) progress = std::make_unique<Progress>("encoding", N, "frame");
    at::Tensor img;
    auto flush = [&]() {
      if (batch.empty()) return;
      const auto t0 = Clock::now();
      zs.push_back(hmr->encode(torch::stack(batch).to(dev, torch::kFloat)).to(torch::kCPU));
      encode_s += seconds_since(t0);
      if (progress) progress->advance(int64_t(batch.size()));
      batch.clear();
    };
    for (int64_t t = 0; t < N; ++t) {
      auto t0 = Clock::now();
      if (!frames.next(img)) {
        decoded = t;
        break;
      }
      decode_s += seconds_since(t0);
      t0 = Clock::now();
      width = img.size(1), height = img.size(0);
      batch.push_back(camera::crop_image(img, *transforms[static_cast<size_t>(t)], crop));  // RGB, as the network takes
      crop_s += seconds_since(t0);
      if (int64_t(batch.size()) == bs) flush();
    }
    flush();
    if (progress) progress->finish();
  }
  if (was_training) hmr->train();
  // Frames declared but not decoded: a damaged or cut video (read_frames_report's rule). A video
  // that goes on after the keypoints' last frame is not damaged: one more frame is tried.
  io::CaptureReport report;
  report.frames_declared = frames.count();
  {
    const int64_t declared = frames.count();
    const bool limited = o.max_frames() > 0 && decoded >= o.max_frames();
    at::Tensor probe;
    if (decoded < N || (declared > decoded && !limited && !frames.next(probe))) {
      report.frames_missing = std::max(declared, N) - decoded;
      report.first_missing_frame = decoded;
      const std::string msg =
          smplcap::str(video, ": the video declares ", std::max(declared, N), " frames but only ", decoded,
                       " could be decoded (", report.frames_missing, " missing from frame ", decoded,
                       "): the file is damaged or cut short");
      SMPLCAP_CHECK(!o.strict(), IoError, msg, " (strict: refused; without --strict / strict=True the capture "
                    "goes on with the decoded frames and reports the missing ones)");
      SMPLCAP_CHECK(decoded > 0, IoError, msg);
      log_warning(msg, "; the result has the ", decoded, " decoded frames (--strict / strict=True refuses)");
      report.warnings.push_back(smplcap::str(msg, "; the result has only the ", decoded, " decoded frames."));
    }
  }
  if (decoded < N) {
    N = decoded;
    det = det.narrow(0, 0, N);
    A = A.narrow(0, 0, N);
    flags = flags.narrow(0, 0, N);
  }
  auto z = torch::cat(zs, 0);

  // Detections in the normalised crop frame; undetected joints get confidence 0.
  auto to_crop = [&](const at::Tensor& d) {
    auto conf = d.select(2, 2).clamp_min(0);
    auto x = camera::image_to_crop_points(d.narrow(2, 0, 2).contiguous(), A);
    return std::make_pair(torch::where(conf.unsqueeze(-1) > 0, x, torch::zeros_like(x)), conf);
  };
  auto [x, conf] = to_crop(det);
  const auto refine_started = Clock::now();
  if (o.fix_left_right()) {
    // The single-frame prediction arbitrates the detector's left/right (a decoding, no optimisation).
    auto probe = refine_options;
    probe.iterations(0).progress(false).height(std::numeric_limits<double>::quiet_NaN()).tpose_frame(-1);
    auto init = VideoRefiner(hmr, body, probe).refine(z, x, conf);
    auto in_crop = torch::cat({x, conf.unsqueeze(-1)}, 2);
    auto swap = left_right_swapped(in_crop, init.keypoints_2d_init, o.left_right_margin());
    const int64_t n_swap = swap.sum().item<int64_t>();
    if (n_swap > 0) {
      const auto perm = torch::tensor(body::keypoint_flip_permutation(), torch::kLong);
      det = torch::where(swap.view({-1, 1, 1}), det.index_select(1, perm), det);
      std::tie(x, conf) = to_crop(det);
      log_info(video, ": left and right of the 2D keypoints swapped in ", n_swap, " of ", N,
               " frames (they fit the single-frame prediction better swapped)");
    }
  }
  VideoRefiner refiner(hmr, body, refine_options);
  auto r = refiner.refine(z, x, conf);
  refine_s = seconds_since(refine_started);
  auto fi = frame_index.defined() ? frame_index.to(torch::kCPU, torch::kLong).narrow(0, 0, N)
                                  : torch::arange(N, torch::kLong);
  auto c = to_capture_result(r, A, det, fi, refine_options);
  c.fps = fps;
  c.image_width = width;
  c.image_height = height;
  c.model = o.model_path().empty() ? body.source() : o.model_path();
  c.model_hash = body.hash();
  c.keypoints_source = source.empty() ? "given" : source;
  c.detection_flags = flags;
  report.detections_flagged = (flags != 0).sum().item<int64_t>();
  if (report.detections_flagged > 0) {
    const at::Tensor rows = flags.nonzero().flatten();
    std::string list;
    for (int64_t i = 0; i < std::min<int64_t>(rows.numel(), 10); ++i)
      list += (i ? ", " : "") + std::to_string(fi[rows[i].item<int64_t>()].item<int64_t>());
    if (rows.numel() > 10) list += ", ...";
    report.warnings.push_back(smplcap::str(
        report.detections_flagged, " of ", N, " frames have a detection that does not hold against its neighbours ",
        "(partial, off-size, jumping or missing; frames ", list, "): ",
        checked.repaired ? "interpolated from the good frames at a lower confidence (result detection_flags)."
                         : "no frame held, so they were used as given."));
  }
  c.report = std::move(report);
  assess_plausibility(c, o.plausibility());
  training_warnings(c, *hmr, body, video);
  for (size_t i = c.report.frames_missing > 0 ? 1 : 0; i < c.report.warnings.size(); ++i)
    log_warning(video, ": ", c.report.warnings[i]);
  c.report.stage_seconds = {{"decode", decode_s}, {"crop", crop_s}, {"encode", encode_s}, {"refine", refine_s}};
  c.report.total_seconds = seconds_since(started);
  return c;
}

io::CaptureResult capture(const std::string& video, const std::string& openpose_dir, nets::Hmr hmr,
                          const body::SMPL& body, const CaptureOptions& o) {
  if (openpose_dir.empty()) {
    const auto started = Clock::now();
    keypoints::MoveNet net(keypoints::MoveNetOptions().variant(o.detector()).models_dir(o.models_dir()));
    auto det = keypoints::detect_video(net, video,
                                       keypoints::DetectVideoOptions()
                                           .detect(keypoints::DetectOptions().min_score(o.min_score()).person(o.track().person()))
                                           .max_frames(o.max_frames())
                                           .progress(o.refine().progress()));
    const double detect_wall = seconds_since(started);
    auto c = capture_from_keypoints(video, det.keypoints, hmr, body, o, {}, "movenet-" + o.detector());
    // The detector's pass reads the video once more: its decoding joins the stage's, then "detect".
    auto& st = c.report.stage_seconds;
    st.front().second += det.decode_seconds;
    st.insert(st.begin() + 1, {"detect", det.detect_seconds});
    c.report.total_seconds += detect_wall;
    return c;
  }
  auto seq = io::read_openpose(openpose_dir);
  io::FrameReader frames(video);
  int64_t N = int64_t(seq.people.size());
  if (frames.count() > 0 && frames.count() != N)
    log_warning(video, " has ", frames.count(), " frames, ", openpose_dir, " has ", N,
                " keypoint files; pairing them in order");
  if (frames.count() > 0) N = std::min(N, frames.count());
  if (o.max_frames() > 0) N = std::min(N, o.max_frames());
  seq.people.resize(size_t(N));
  const body::JointMap& layout = body::joint_map(seq.layout);  // OpenPose's order → the 19 keypoints
  for (auto& p : seq.people) p = body::map_joints(p, layout);
  auto det = track_person(seq.people, o.track()).keypoints;  // [N, 19, 3] pixels
  auto fi = torch::tensor(std::vector<int64_t>(seq.frame_index.begin(), seq.frame_index.begin() + N), torch::kLong);
  return capture_from_keypoints(video, det, hmr, body, o, fi, "openpose:" + openpose_dir);
}

}  // namespace smplcap::video
