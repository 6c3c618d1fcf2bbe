// SPDX-License-Identifier: BSD-3-Clause
// The capture pipeline (video/capture.h).
#include "smplcap/video/capture.h"

#include <torch/torch.h>

#include <memory>

#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/core/progress.h"
#include "smplcap/io/frames.h"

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
    c.keypoints_2d = io::crop_to_image_points(r.keypoints_2d, A);
    c.keypoints_2d_init = io::crop_to_image_points(r.keypoints_2d_init, A);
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
  c.projection = o.projection() == camera::WeakPerspective::Paper ? "eq3" : "hmr";
  return c;
}

io::CaptureResult capture(const std::string& video, const std::string& openpose_dir, nets::Hmr hmr,
                          const body::SMPL& body, const CaptureOptions& o) {
  auto seq = io::read_openpose(openpose_dir);
  io::FrameReader frames(video);
  int64_t N = int64_t(seq.people.size());
  if (frames.count() > 0 && frames.count() != N)
    log_warning(video, " has ", frames.count(), " frames, ", openpose_dir, " has ", N,
                " keypoint files; pairing them in order");
  if (frames.count() > 0) N = std::min(N, frames.count());
  if (o.max_frames() > 0) N = std::min(N, o.max_frames());
  seq.people.resize(size_t(N));
  auto det = io::track_person(seq.people, o.track());  // [N, 19, 3] pixels
  auto boxes = io::keypoint_boxes(det, o.track().min_confidence());
  SMPLCAP_CHECK(!torch::isnan(boxes).any().item<bool>(), ConfigError, openpose_dir,
                ": no frame has a person with at least 2 keypoints");
  const int64_t S = hmr->options.input_size();
  auto A = io::crop_transforms(boxes, o.target_diagonal(), S);
  nets::CropOptions crop;
  crop.box_diagonal(o.target_diagonal()).crop_size(S);

  // Encode every frame once, in batches, while reading the video (SPEC.md §6).
  const bool was_training = hmr->is_training();
  hmr->eval();
  const auto bs = std::max<int64_t>(1, o.refine().encode_batch());
  const auto dev = hmr->encoder->conv1->weight.device();
  std::vector<at::Tensor> zs, batch;
  int64_t width = frames.width(), height = frames.height();
  {
    torch::NoGradGuard ng;
    std::unique_ptr<Progress> progress;
    if (o.refine().progress()) progress = std::make_unique<Progress>("encoding", N, "frame");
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
      auto b = boxes[t];
      batch.push_back(hmr->crop_image(img, nets::PersonHint::from_box(b[0].item<double>(), b[1].item<double>(),
                                                                       b[2].item<double>(), b[3].item<double>()),
                                      crop).image);
      if (int64_t(batch.size()) == bs) flush();
    }
    flush();
    if (progress) progress->finish();
  }
  if (was_training) hmr->train();
  auto z = torch::cat(zs, 0);

  // Detections in the normalised crop frame; undetected joints get confidence 0.
  auto conf = det.select(2, 2).clamp_min(0);
  auto x = io::image_to_crop_points(det.narrow(2, 0, 2).contiguous(), A);
  x = torch::where(conf.unsqueeze(-1) > 0, x, torch::zeros_like(x));
  VideoRefiner refiner(hmr, body, o.refine());
  auto r = refiner.refine(z, x, conf);
  auto fi = torch::tensor(std::vector<int64_t>(seq.frame_index.begin(), seq.frame_index.begin() + N), torch::kLong);
  auto c = to_capture_result(r, A, det, fi, o.refine());
  c.fps = frames.fps();
  c.image_width = width;
  c.image_height = height;
  c.model = o.model_path();
  return c;
}

}  // namespace smplcap::video
