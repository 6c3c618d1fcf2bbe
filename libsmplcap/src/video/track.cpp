// SPDX-License-Identifier: BSD-3-Clause
// Following one person through per-frame detections (video/track.h).
#include "smplcap/video/track.h"

#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"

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
  const auto chosen = camera::person_box(o.person(), "track_person: person");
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

namespace {
double median_of(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(m), v.end());
  return v[m];
}
}  // namespace

DetectionCheck check_detections(const at::Tensor& keypoints, const DetectionCheckOptions& o) {
  SMPLCAP_CHECK(keypoints.defined() && keypoints.dim() == 3 && keypoints.size(1) == 19 && keypoints.size(2) == 3,
                ConfigError, "check_detections: keypoints must be [N, 19, 3] (x px, y px, confidence), got ",
                keypoints.defined() ? smplcap::str(keypoints.sizes()) : std::string("an undefined tensor"));
  const int64_t N = keypoints.size(0);
  DetectionCheck r;
  r.keypoints = keypoints.to(torch::kCPU, torch::kFloat).contiguous().clone();
  r.flags = torch::zeros({N}, torch::kLong);
  if (!o.enabled() || N == 0) return r;
  const float* k = r.keypoints.data_ptr<float>();
  std::vector<int64_t> flag(size_t(N), 0);
  std::vector<double> diag(size_t(N), 0), cx(size_t(N), 0), cy(size_t(N), 0);
  for (int64_t t = 0; t < N; ++t) {
    const float* f = k + t * 19 * 3;
    int64_t confident = 0;
    for (int64_t j = 0; j < 14; ++j) confident += f[j * 3 + 2] >= o.confident_score() ? 1 : 0;
    const auto box = camera::keypoint_box(f, 19, 3, 0.05);
    if (!box) {
      flag[size_t(t)] |= kDetectionMissing;
      continue;
    }
    if (confident < o.min_confident_keypoints()) flag[size_t(t)] |= kDetectionPartial;
    diag[size_t(t)] = diagonal(*box);
    cx[size_t(t)] = 0.5 * (box->x0 + box->x1);
    cy[size_t(t)] = 0.5 * (box->y0 + box->y1);
  }
  // Size and jump against the neighbours that are neither partial nor missing (the first pass).
  const std::vector<int64_t> first = flag;
  for (int64_t t = 0; t < N; ++t) {
    if (first[size_t(t)] & kDetectionMissing) continue;
    std::vector<double> d, x, y;
    for (int64_t u = std::max<int64_t>(0, t - o.window()); u <= std::min(N - 1, t + o.window()); ++u)
      if (u != t && first[size_t(u)] == 0) d.push_back(diag[size_t(u)]), x.push_back(cx[size_t(u)]), y.push_back(cy[size_t(u)]);
    if (d.size() < 2) continue;  // too few good neighbours to judge by
    const double md = median_of(d), mx = median_of(x), my = median_of(y);
    const double ratio = diag[size_t(t)] / md;
    if (ratio > o.max_size_ratio() || ratio * o.max_size_ratio() < 1.0) flag[size_t(t)] |= kDetectionSize;
    if (std::hypot(cx[size_t(t)] - mx, cy[size_t(t)] - my) > o.max_jump() * md) flag[size_t(t)] |= kDetectionJump;
  }
  std::vector<int64_t> good;
  for (int64_t t = 0; t < N; ++t)
    if (flag[size_t(t)] == 0) good.push_back(t);
    else ++r.flagged;
  std::copy(flag.begin(), flag.end(), r.flags.data_ptr<int64_t>());
  if (r.flagged == 0) return r;
  if (good.empty()) {
    r.repaired = false;
    return r;
  }
  // Repair: linear in rows between the nearest good frames, held at the ends, lower confidence.
  const at::Tensor in = r.keypoints.clone();
  size_t next = 0;  // the first good frame after t
  for (int64_t t = 0; t < N; ++t) {
    while (next < good.size() && good[next] < t) ++next;
    if (flag[size_t(t)] == 0 || (flag[size_t(t)] == kDetectionPartial && !o.repair_partial())) continue;
    const int64_t a = next > 0 ? good[next - 1] : good[next];
    const int64_t b = next < good.size() ? good[next] : good[next - 1];
    const double w = b == a ? 0.0 : double(t - a) / double(b - a);
    const at::Tensor ka = in[a], kb = in[b];
    at::Tensor xy = ka.narrow(1, 0, 2) * (1.0 - w) + kb.narrow(1, 0, 2) * w;
    at::Tensor c = torch::minimum(ka.select(1, 2), kb.select(1, 2)) * o.repaired_weight();
    r.keypoints[t].narrow(1, 0, 2).copy_(xy);
    r.keypoints[t].select(1, 2).copy_(c);
  }
  return r;
}

}  // namespace smplcap::video
