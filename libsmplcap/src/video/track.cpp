// SPDX-License-Identifier: BSD-3-Clause
// Following one person through per-frame detections (video/track.h).
#include "smplcap/video/track.h"

#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/keypoints/movenet.h"

namespace smplcap::video {

namespace {
double diagonal(const camera::Box& b) { return std::hypot(b.x1 - b.x0, b.y1 - b.y0); }

double iou(const camera::Box& a, const camera::Box& b) {
  const double ix = std::max(0.0, std::min(a.x1, b.x1) - std::max(a.x0, b.x0));
  const double iy = std::max(0.0, std::min(a.y1, b.y1) - std::max(a.y0, b.y0));
  const double inter = ix * iy;
  const double uni = (a.x1 - a.x0) * (a.y1 - a.y0) + (b.x1 - b.x0) * (b.y1 - b.y0) - inter;
  return uni > 0 ? inter / uni : 0.0;
}
}  // namespace

TrackResult track_person(const std::vector<at::Tensor>& people, const TrackOptions& o) {
  const int64_t N = static_cast<int64_t>(people.size());
  TrackResult r;
  r.keypoints = torch::zeros({N, 19, 3});
  r.chosen.assign(size_t(N), -1);
  std::optional<camera::Box> last;  // the last tracked box
  int64_t lost = 0;
  const auto chosen = keypoints::person_box(o.person(), "track_person: person");
  for (int64_t t = 0; t < N; ++t) {
    const at::Tensor& P = people[size_t(t)];
    SMPLCAP_CHECK(P.defined() && P.dim() == 3 && P.size(1) == 19 && P.size(2) == 3, ConfigError, "track_person: frame ", t,
                  " must be [P, 19, 3] (x px, y px, confidence), got ",
                  P.defined() ? smplcap::str(P.sizes()) : std::string("an undefined tensor"));
    const at::Tensor Pf = P.to(torch::kCPU, torch::kFloat).contiguous();
    std::vector<std::optional<camera::Box>> boxes;
    for (int64_t i = 0; i < Pf.size(0); ++i)
      boxes.push_back(camera::keypoint_box(Pf.data_ptr<float>() + i * 19 * 3, 19, 3, o.min_confidence()));
    int64_t pick = -1;
    if (chosen && !last) {  // the caller's person: the best overlap with their box
      double best = o.min_iou();
      for (size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i]) {
          const double v = iou(*boxes[i], *chosen);
          if (v >= best) best = v, pick = int64_t(i);
        }
    } else if (!chosen && (!last || lost > o.reacquire_after())) {
      double best = 0;
      for (size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i] && diagonal(*boxes[i]) > best) best = diagonal(*boxes[i]), pick = int64_t(i);
    } else {
      double best = o.min_iou();
      for (size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i]) {
          const double v = iou(*boxes[i], *last);
          if (v >= best) best = v, pick = int64_t(i);
        }
    }
    if (pick >= 0) {
      r.keypoints[t].copy_(Pf[pick]);
      last = boxes[size_t(pick)];
      lost = 0;
    } else {
      ++lost;
    }
    r.chosen[size_t(t)] = pick;
  }
  return r;
}

}  // namespace smplcap::video
