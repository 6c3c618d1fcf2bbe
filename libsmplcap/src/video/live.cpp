// SPDX-License-Identifier: BSD-3-Clause
// Live capture (video/live.h).
#include "smplcap/video/live.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/core/log.h"
#include "smplcap/io/frames.h"
#include "smplcap/keypoints/movenet.h"
#include "smplcap/video/track.h"

namespace smplcap::video {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_between(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

struct Arrived {
  at::Tensor image;
  int64_t index = 0;
  Clock::time_point at;
};

/// One frame in the window: what the refinement takes and what the answer needs.
struct Pending {
  at::Tensor z, x, conf, A, det;
  int64_t index = 0;
  Clock::time_point at;
};
}  // namespace

struct LiveCapture::Impl {
  nets::Hmr hmr;
  body::SMPL body;
  LiveOptions o;
  keypoints::MoveNet net;
  nets::CropOptions crop;
  RefineOptions refine;
  // The reader thread and its queue.
  io::FrameReader reader;
  std::thread thread;
  mutable std::mutex mu;
  std::condition_variable cv_ready, cv_space;
  std::deque<Arrived> queue;
  bool source_done = false, stopping = false;
  LiveStats stats;
  Clock::time_point first_arrival{};
  bool any_arrival = false;
  // The consumer's state.
  keypoints::FrameDetection prev;
  std::optional<camera::Box> last_box;
  std::vector<Pending> window;  // context frames first
  int64_t context = 0;          // frames at the window's start already returned
  std::deque<LiveFrame> ready;
  double latency_sum = 0;

  Impl(const std::string& source, nets::Hmr h, body::SMPL b, LiveOptions opts)
      : hmr(std::move(h)),
        body(std::move(b)),
        o(std::move(opts)),
        net(keypoints::MoveNetOptions().variant(o.detector()).models_dir(o.models_dir())),
        reader(source) {
    SMPLCAP_CHECK(o.window() >= 2, ConfigError, "live: window must be >= 2 frames, got ", o.window());
    SMPLCAP_CHECK(o.overlap() >= 0 && o.overlap() < o.window(), ConfigError, "live: overlap must be in [0, window), got ",
                  o.overlap(), " with window ", o.window());
    SMPLCAP_CHECK(o.queue() >= 1, ConfigError, "live: queue must be >= 1 frame, got ", o.queue());
    crop = hmr->crop_options(nets::CropOptions().box_diagonal(0.0));
    refine = o.refine();
    refine.progress(false).overlap(0).height(std::numeric_limits<double>::quiet_NaN()).tpose_frame(-1);
    hmr->eval();
    const bool file = reader.count() > 0 || reader.fps() > 0;
    stats.source_fps = o.rate() > 0 ? o.rate() : (reader.fps() > 0 ? reader.fps() : 30.0);
    const bool clocked = o.rate() >= 0 && file;  // a camera or stream paces itself
    thread = std::thread([this, clocked]() { read_loop(clocked); });
  }

  ~Impl() {
    {
      std::lock_guard<std::mutex> lk(mu);
      stopping = true;
    }
    cv_space.notify_all();
    if (thread.joinable()) thread.join();
  }

  void read_loop(bool clocked) {
    const auto start = Clock::now();
    const double dt = 1.0 / stats.source_fps;
    for (int64_t k = 0;; ++k) {
      if (o.max_frames() > 0 && k >= o.max_frames()) break;
      if (clocked) std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(double(k) * dt)));
      at::Tensor img;
      bool ok = false;
      try {
        ok = reader.next(img);
      } catch (const std::exception& e) {
        log_warning("live: ", e.what(), "; the source ends here");
      }
      if (!ok) break;
      std::unique_lock<std::mutex> lk(mu);
      if (stopping) return;
      const auto now = Clock::now();
      if (!any_arrival) first_arrival = now, any_arrival = true;
      ++stats.arrived;
      if (clocked || o.rate() >= 0) {
        if (int64_t(queue.size()) >= o.queue()) {  // the consumer fell behind: this frame is dropped
          ++stats.dropped;
          continue;
        }
      } else {
        cv_space.wait(lk, [&] { return stopping || int64_t(queue.size()) < o.queue(); });
        if (stopping) return;
      }
      queue.push_back({img, k, now});
      lk.unlock();
      cv_ready.notify_one();
    }
    std::lock_guard<std::mutex> lk(mu);
    source_done = true;
    cv_ready.notify_all();
  }

  /// Detect, crop and encode one frame into the window.
  void add(const Arrived& a) {
    torch::NoGradGuard ng;
    prev = net->detect_frame(a.image, prev, keypoints::DetectOptions().min_score(o.min_score()));
    const at::Tensor det = prev.keypoints.to(torch::kFloat);  // [19, 3]
    auto box = camera::keypoint_box(det, TrackOptions().min_confidence());
    if (box) last_box = box;
    // No person yet: the whole image (as a capture holds the nearest frame's box, here the last one).
    const camera::Box b = last_box ? *last_box : camera::Box{0, 0, double(a.image.size(1)), double(a.image.size(0))};
    const auto boxes = torch::tensor({b.x0, b.y0, b.x1, b.y1}, torch::kDouble).view({1, 4});
    const auto transforms = camera::box_crop_transforms(boxes, crop);
    const at::Tensor A = camera::normalized_to_image_matrices(transforms);
    const at::Tensor input = camera::crop_image(a.image, *transforms[0], crop).unsqueeze(0);
    const auto dev = hmr->encoder->conv1->weight.device();
    Pending p;
    p.z = hmr->encode(input.to(dev, torch::kFloat)).to(torch::kCPU);
    const at::Tensor d = det.unsqueeze(0);
    p.conf = d.select(2, 2).clamp_min(0);
    const at::Tensor xc = camera::image_to_crop_points(d.narrow(2, 0, 2).contiguous(), A);
    p.x = torch::where(p.conf.unsqueeze(-1) > 0, xc, torch::zeros_like(xc));
    p.A = A;
    p.det = d;
    p.index = a.index;
    p.at = a.at;
    window.push_back(std::move(p));
  }

  /// Refines the window and makes its new frames ready; keeps the last `keep` as context.
  void refine_window(int64_t keep) {
    const int64_t n = int64_t(window.size());
    if (n <= context) return;
    std::vector<at::Tensor> z, x, c;
    for (const auto& p : window) z.push_back(p.z), x.push_back(p.x), c.push_back(p.conf);
    RefineOptions r = refine;
    r.window(std::max<int64_t>(2, n));
    VideoRefiner refiner(hmr, body, r);
    const RefineResult res = refiner.refine(torch::cat(z), torch::cat(x), torch::cat(c));
    const auto now = Clock::now();
    for (int64_t i = context; i < n; ++i) {
      const Pending& p = window[size_t(i)];
      LiveFrame f;
      f.index = p.index;
      f.theta = res.theta[i];
      f.poses = res.poses[i];
      f.betas = res.betas[i];
      f.cameras = res.cameras[i];
      f.joints = res.joints[i];
      f.keypoints_2d = camera::crop_to_image_points(res.keypoints_2d.narrow(0, i, 1), p.A)[0];
      f.detection = p.det[0];
      f.crop_to_image = p.A[0];
      f.latency_s = seconds_between(p.at, now);
      ready.push_back(std::move(f));
    }
    keep = std::min(keep, n);
    window.erase(window.begin(), window.begin() + (n - keep));
    context = keep;
  }

  bool next(LiveFrame& out) {
    while (ready.empty()) {
      Arrived a;
      {
        std::unique_lock<std::mutex> lk(mu);
        cv_ready.wait(lk, [&] { return !queue.empty() || source_done; });
        if (queue.empty()) {  // the source ended: the rest of the window
          lk.unlock();
          refine_window(0);
          if (ready.empty()) return false;
          break;
        }
        a = std::move(queue.front());
        queue.pop_front();
      }
      cv_space.notify_one();
      add(a);
      if (int64_t(window.size()) >= o.window()) refine_window(o.overlap());
    }
    out = std::move(ready.front());
    ready.pop_front();
    std::lock_guard<std::mutex> lk(mu);
    ++stats.returned;
    latency_sum += out.latency_s;
    stats.latency_mean_s = latency_sum / double(stats.returned);
    stats.latency_max_s = std::max(stats.latency_max_s, out.latency_s);
    if (any_arrival) stats.seconds = seconds_between(first_arrival, Clock::now());
    return true;
  }
};

LiveCapture::LiveCapture(const std::string& source, nets::Hmr hmr, body::SMPL body, LiveOptions options)
    : impl_(std::make_unique<Impl>(source, std::move(hmr), std::move(body), std::move(options))) {}
LiveCapture::~LiveCapture() = default;
bool LiveCapture::next(LiveFrame& frame) { return impl_->next(frame); }
LiveStats LiveCapture::stats() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return impl_->stats;
}

}  // namespace smplcap::video
