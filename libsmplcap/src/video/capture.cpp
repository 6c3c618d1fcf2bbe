// SPDX-License-Identifier: BSD-3-Clause
// The capture pipeline (video/capture.h).
#include "smplcap/video/capture.h"

#include <torch/torch.h>

#include <cmath>
#include <limits>
#include <memory>
#include <tuple>

#include "smplcap/body/joint_sets.h"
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
  {
    torch::NoGradGuard ng;
    std::unique_ptr<Progress> progress;
    if (refine_options.progress()) progress = std::make_unique<Progress>("encoding", N, "frame");
    at::Tensor img;
    auto flush = [&]() {
      if (batch.empty()) return;
      zs.push_back(hmr->encode(torch::stack(batch).to(dev, torch::kFloat)).to(torch::kCPU));
      if (progress) progress->advance(int64_t(batch.size()));
      batch.clear();
    };
    for (int64_t t = 0; t < N; ++t) {
      SMPLCAP_CHECK(frames.next(img), IoError, video, ": ended after ", t, " frames, expected ", N);
      width = img.size(1), height = img.size(0);
      batch.push_back(camera::crop_image(img, *transforms[static_cast<size_t>(t)], crop));  // RGB, as the network takes
      if (int64_t(batch.size()) == bs) flush();
    }
    flush();
    if (progress) progress->finish();
  }
  if (was_training) hmr->train();
  auto z = torch::cat(zs, 0);

  // Detections in the normalised crop frame; undetected joints get confidence 0.
  auto to_crop = [&](const at::Tensor& d) {
    auto conf = d.select(2, 2).clamp_min(0);
    auto x = camera::image_to_crop_points(d.narrow(2, 0, 2).contiguous(), A);
    return std::make_pair(torch::where(conf.unsqueeze(-1) > 0, x, torch::zeros_like(x)), conf);
  };
  auto [x, conf] = to_crop(det);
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
  auto fi = frame_index.defined() ? frame_index.to(torch::kCPU, torch::kLong).narrow(0, 0, N)
                                  : torch::arange(N, torch::kLong);
  auto c = to_capture_result(r, A, det, fi, refine_options);
  c.fps = fps;
  c.image_width = width;
  c.image_height = height;
  c.model = o.model_path();
  c.keypoints_source = source.empty() ? "given" : source;
  return c;
}

io::CaptureResult capture(const std::string& video, const std::string& openpose_dir, nets::Hmr hmr,
                          const body::SMPL& body, const CaptureOptions& o) {
  if (openpose_dir.empty()) {
    keypoints::MoveNet net(keypoints::MoveNetOptions().variant(o.detector()).models_dir(o.models_dir()));
    auto det = keypoints::detect_video(net, video,
                                       keypoints::DetectVideoOptions()
                                           .detect(keypoints::DetectOptions().min_score(o.min_score()).person(o.track().person()))
                                           .max_frames(o.max_frames())
                                           .progress(o.refine().progress()));
    return capture_from_keypoints(video, det.keypoints, hmr, body, o, {}, "movenet-" + o.detector());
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
