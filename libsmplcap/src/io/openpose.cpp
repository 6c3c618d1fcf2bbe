// SPDX-License-Identifier: BSD-3-Clause
// OpenPose JSON keypoints, person tracking, boxes and crop transforms (io/openpose.h).
#include "smplcap/io/openpose.h"

#include <torch/types.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace fs = std::filesystem;

namespace smplcap::io {

namespace {

// Index in the OpenPose layout of each of the 19 keypoints (body/joint_sets.h order:
// R ankle, R knee, R hip, L hip, L knee, L ankle, R wrist, R elbow, R shoulder, L shoulder,
// L elbow, L wrist, neck, head top, nose, L eye, R eye, L ear, R ear); −1 = none (head top).
// BODY_25: 0 nose 1 neck 2–4 R arm 5–7 L arm 8 mid-hip 9–11 R leg 12–14 L leg 15/16 R/L eye
// 17/18 R/L ear 19–24 feet. COCO-18: as BODY_25 without mid-hip and feet: 8–10 R leg, 11–13 L leg,
// 14/15 R/L eye, 16/17 R/L ear.
constexpr int kBody25[19] = {11, 10, 9, 12, 13, 14, 4, 3, 2, 5, 6, 7, 1, -1, 0, 16, 15, 18, 17};
constexpr int kCoco18[19] = {10, 9, 8, 11, 12, 13, 4, 3, 2, 5, 6, 7, 1, -1, 0, 15, 14, 17, 16};

int64_t frame_number(const std::string& name, int64_t fallback) {
  const std::string suffix = "_keypoints.json";
  if (name.size() <= suffix.size()) return fallback;
  auto stem = name.substr(0, name.size() - suffix.size());
  size_t i = stem.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(stem[i - 1]))) --i;
  if (i == stem.size() || stem.size() - i > 18) return fallback;
  return std::stoll(stem.substr(i));
}

/// Box [4] of the points with confidence > thr, or undefined when fewer than 2.
at::Tensor box_of(const at::Tensor& kp, double thr) {
  auto valid = kp.select(-1, 2) > thr;
  auto pts = kp.index({valid}).narrow(-1, 0, 2);
  if (pts.size(0) < 2) return {};
  auto lo = std::get<0>(pts.min(0)), hi = std::get<0>(pts.max(0));
  return torch::cat({lo, hi}).to(torch::kDouble);
}

double box_diagonal(const at::Tensor& b) {
  auto a = b.accessor<double, 1>();
  return std::hypot(a[2] - a[0], a[3] - a[1]);
}

double iou(const at::Tensor& p, const at::Tensor& q) {
  auto a = p.accessor<double, 1>(), b = q.accessor<double, 1>();
  const double ix = std::max(0.0, std::min(a[2], b[2]) - std::max(a[0], b[0]));
  const double iy = std::max(0.0, std::min(a[3], b[3]) - std::max(a[1], b[1]));
  const double inter = ix * iy;
  const double uni = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter;
  return uni > 0 ? inter / uni : 0.0;
}

}  // namespace

void write_openpose_file(const std::string& path, const at::Tensor& people) {
  SMPLCAP_CHECK(people.defined() && people.dim() == 3 &&
                    (people.size(1) == 19 || people.size(1) == 25 || people.size(1) == 18) && people.size(2) == 3,
                ConfigError, path, ": OpenPose people are [P, 19 | 25 | 18, 3] (x px, y px, confidence), got ",
                people.defined() ? smplcap::str(people.sizes()) : std::string("an undefined tensor"));
  at::Tensor p = people.to(torch::kCPU, torch::kDouble).contiguous();
  if (p.size(1) == 19) {  // the library's keypoints → the COCO-18 layout (head top has no joint there)
    at::Tensor coco = torch::zeros({p.size(0), 18, 3}, torch::kDouble);
    for (int k = 0; k < 19; ++k)
      if (kCoco18[k] >= 0) coco.select(1, kCoco18[k]).copy_(p.select(1, k));
    p = coco;
  }
  SMPLCAP_CHECK(torch::isfinite(p).all().item<bool>(), ConfigError, path,
                ": OpenPose people must be finite (an undetected joint is 0, 0, 0)");
  nlohmann::json j;
  j["version"] = 1.3;
  j["people"] = nlohmann::json::array();
  const auto a = p.accessor<double, 3>();
  for (int64_t i = 0; i < p.size(0); ++i) {
    std::vector<double> flat;
    flat.reserve(static_cast<size_t>(p.size(1) * 3));
    for (int64_t k = 0; k < p.size(1); ++k)
      for (int c = 0; c < 3; ++c) flat.push_back(a[i][k][c]);
    nlohmann::json person;
    person["person_id"] = {-1};
    person["pose_keypoints_2d"] = flat;
    for (const char* key : {"face_keypoints_2d", "hand_left_keypoints_2d", "hand_right_keypoints_2d",
                            "pose_keypoints_3d", "face_keypoints_3d", "hand_left_keypoints_3d",
                            "hand_right_keypoints_3d"})
      person[key] = nlohmann::json::array();
    j["people"].push_back(person);
  }
  write_file_atomically(path, j.dump());
}

std::vector<std::string> write_openpose(const std::string& folder, const std::vector<at::Tensor>& people,
                                        const std::string& stem, int64_t first_frame) {
  std::vector<std::string> paths;
  char digits[32];
  for (size_t t = 0; t < people.size(); ++t) {
    std::snprintf(digits, sizeof(digits), "_%012lld_keypoints.json", static_cast<long long>(first_frame) + static_cast<long long>(t));
    paths.push_back((fs::path(folder) / (stem + digits)).string());
    write_openpose_file(paths.back(), people[t]);
  }
  return paths;
}

at::Tensor read_openpose_file(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(str(path, ": not valid JSON: ", e.what()));
  }
  SMPLCAP_CHECK(j.is_object() && j.contains("people") && j["people"].is_array(), FormatError, path,
                ": an OpenPose file needs a 'people' list");
  std::vector<std::vector<float>> people;
  int64_t J = 0;
  for (size_t i = 0; i < j["people"].size(); ++i) {
    const auto& p = j["people"][i];
    const char* key = p.contains("pose_keypoints_2d") ? "pose_keypoints_2d" : "pose_keypoints";
    std::vector<float> v;
    if (p.contains(key)) {
      const auto& kp = p[key];
      SMPLCAP_CHECK(kp.is_array(), FormatError, path, ": people[", i, "].", key, " must be a list");
      for (const auto& x : kp) {
        SMPLCAP_CHECK(x.is_number(), FormatError, path, ": people[", i, "].", key, " must hold numbers");
        v.push_back(x.get<float>());
      }
    }
    if (!v.empty()) {
      SMPLCAP_CHECK(v.size() % 3 == 0 && (v.size() == 75 || v.size() == 54), FormatError, path, ": people[", i,
                    "].", key, " has ", v.size(), " values; expected x, y, confidence triples of BODY_25 (75) or COCO-18 (54)");
      const int64_t Jp = int64_t(v.size() / 3);
      SMPLCAP_CHECK(J == 0 || J == Jp, FormatError, path, ": people[", i, "] has ", Jp, " joints, others ", J);
      J = Jp;
    }
    people.push_back(std::move(v));
  }
  if (J == 0) J = 25;  // nobody with keypoints: shape [P, 25, 3] of zeros
  auto out = torch::zeros({int64_t(people.size()), J, 3});
  for (size_t i = 0; i < people.size(); ++i)
    if (!people[i].empty()) out[int64_t(i)].copy_(torch::tensor(people[i]).view({J, 3}));
  return out;
}

at::Tensor openpose_to_keypoints(const at::Tensor& op) {
  SMPLCAP_CHECK(op.dim() >= 2 && (op.size(-2) == 25 || op.size(-2) == 18) && op.size(-1) == 3, ConfigError,
                "OpenPose keypoints must be [..., 25 | 18, 3] (BODY_25 or COCO-18), got ", op.sizes());
  const int* table = op.size(-2) == 25 ? kBody25 : kCoco18;
  auto sizes = op.sizes().vec();
  sizes[sizes.size() - 2] = 19;
  auto out = torch::zeros(sizes, op.options());
  for (int k = 0; k < 19; ++k)
    if (table[k] >= 0) out.select(-2, k).copy_(op.select(-2, table[k]));
  return out;
}

OpenPoseSequence read_openpose(const std::string& folder) {
  SMPLCAP_CHECK(fs::is_directory(folder), IoError, folder, ": not a folder of OpenPose *_keypoints.json files");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(folder)) {
    const auto name = e.path().filename().string();
    if (e.is_regular_file() && name.size() > 15 && name.compare(name.size() - 15, 15, "_keypoints.json") == 0)
      files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  SMPLCAP_CHECK(!files.empty(), IoError, folder, ": no *_keypoints.json files");
  OpenPoseSequence seq;
  seq.files = files;
  for (size_t i = 0; i < files.size(); ++i) {
    auto raw = read_openpose_file(files[i]);
    if (seq.layout.empty() && raw.size(0) > 0 && raw.abs().sum().item<double>() > 0)
      seq.layout = raw.size(1) == 25 ? "body25" : "coco18";
    seq.people.push_back(openpose_to_keypoints(raw));
    seq.frame_index.push_back(frame_number(fs::path(files[i]).filename().string(), int64_t(i)));
  }
  if (seq.layout.empty()) seq.layout = "body25";
  return seq;
}

at::Tensor pad_people(const std::vector<at::Tensor>& people) {
  int64_t P = 0;
  for (const auto& p : people) P = std::max(P, p.size(0));
  auto out = torch::zeros({int64_t(people.size()), P, 19, 3});
  for (size_t i = 0; i < people.size(); ++i)
    if (people[i].size(0)) out[int64_t(i)].narrow(0, 0, people[i].size(0)).copy_(people[i]);
  return out;
}

at::Tensor track_person(const std::vector<at::Tensor>& people, const TrackOptions& o, std::vector<int64_t>* chosen) {
  const int64_t N = int64_t(people.size());
  auto out = torch::zeros({N, 19, 3});
  if (chosen) chosen->assign(size_t(N), -1);
  at::Tensor last;  // last tracked box
  int64_t lost = 0;
  for (int64_t t = 0; t < N; ++t) {
    const auto& P = people[size_t(t)];
    SMPLCAP_CHECK(P.dim() == 3 && P.size(1) == 19 && P.size(2) == 3, ConfigError, "track_person: frame ", t,
                  " must be [P, 19, 3], got ", P.sizes());
    auto Pf = P.to(torch::kFloat);
    std::vector<at::Tensor> boxes;
    for (int64_t i = 0; i < Pf.size(0); ++i) boxes.push_back(box_of(Pf[i], o.min_confidence()));
    int64_t pick = -1;
    if (!last.defined() || lost > o.reacquire_after()) {
      double best = 0;
      for (size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i].defined() && box_diagonal(boxes[i]) > best) best = box_diagonal(boxes[i]), pick = int64_t(i);
    } else {
      double best = o.min_iou();
      for (size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i].defined()) {
          const double v = iou(boxes[i], last);
          if (v >= best) best = v, pick = int64_t(i);
        }
    }
    if (pick >= 0) {
      out[t].copy_(Pf[pick]);
      last = boxes[size_t(pick)];
      lost = 0;
    } else {
      ++lost;
    }
    if (chosen) (*chosen)[size_t(t)] = pick;
  }
  return out;
}

at::Tensor keypoint_boxes(const at::Tensor& kp, double thr) {
  SMPLCAP_CHECK(kp.dim() == 3 && kp.size(2) == 3, ConfigError, "keypoint_boxes: keypoints must be [N, J, 3], got ",
                kp.sizes());
  const int64_t N = kp.size(0);
  auto kf = kp.to(torch::kFloat);
  auto out = torch::full({N, 4}, std::nan(""), torch::kDouble);
  std::vector<int64_t> have;
  for (int64_t t = 0; t < N; ++t) {
    auto b = box_of(kf[t], thr);
    if (b.defined()) {
      out[t].copy_(b);
      have.push_back(t);
    }
  }
  if (have.empty()) return out;
  // Hold the nearest frame's box where there is none.
  size_t k = 0;
  for (int64_t t = 0; t < N; ++t) {
    while (k + 1 < have.size() && std::llabs(have[k + 1] - t) <= std::llabs(have[k] - t)) ++k;
    if (have[k] != t) out[t].copy_(out[have[k]]);
  }
  return out;
}

at::Tensor crop_transforms(const at::Tensor& boxes, double target_diagonal, int64_t crop_size) {
  SMPLCAP_CHECK(boxes.dim() == 2 && boxes.size(1) == 4, ConfigError, "crop_transforms: boxes must be [N, 4], got ",
                boxes.sizes());
  // The one crop of camera/crop.h (the same that predict() and training use), per frame.
  const auto b = boxes.to(torch::kCPU, torch::kDouble).contiguous();
  const double* p = b.data_ptr<double>();
  const auto options = camera::CropOptions().crop_size(crop_size).box_diagonal(target_diagonal);
  auto A = torch::empty({b.size(0), 2, 3}, torch::kDouble);
  double* a = A.data_ptr<double>();
  for (int64_t t = 0; t < b.size(0); ++t, p += 4, a += 6) {
    const double d = std::max(std::hypot(p[2] - p[0], p[3] - p[1]), 1e-6);
    if (!std::isfinite(d) || !std::isfinite(p[0] + p[1])) {  // no box (keypoint_boxes' NaN rows)
      std::fill(a, a + 6, std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const auto M = camera::crop_transform(0.5 * (p[0] + p[2]), 0.5 * (p[1] + p[3]), d, options)
                       .normalized_to_image_matrix();
    std::copy(M.begin(), M.end(), a);
  }
  return A;
}

}  // namespace smplcap::io
