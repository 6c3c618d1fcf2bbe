// SPDX-License-Identifier: BSD-3-Clause
// OpenPose JSON keypoints (io/openpose.h).
#include "smplcap/io/openpose.h"

#include <torch/types.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace fs = std::filesystem;

namespace smplcap::io {

namespace {

// OpenPose's two layouts by their joint count; what the joints are is body/joint_sets.h's table.
constexpr int64_t kBody25Joints = 25, kCoco18Joints = 18;

int64_t frame_number(const std::string& name, int64_t fallback) {
  const std::string suffix = "_keypoints.json";
  if (name.size() <= suffix.size()) return fallback;
  auto stem = name.substr(0, name.size() - suffix.size());
  size_t i = stem.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(stem[i - 1]))) --i;
  if (i == stem.size() || stem.size() - i > 18) return fallback;
  return std::stoll(stem.substr(i));
}

}  // namespace

void write_openpose_file(const std::string& path, const at::Tensor& people) {
  SMPLCAP_CHECK(people.defined() && people.dim() == 3 &&
                    (people.size(1) == kBody25Joints || people.size(1) == kCoco18Joints) && people.size(2) == 3,
                ConfigError, path,
                ": OpenPose people are [P, 25 | 18, 3] (x px, y px, confidence) in BODY_25 or COCO-18 order "
                "(map the 19 keypoints with body::unmap_joints), got ",
                people.defined() ? smplcap::str(people.sizes()) : std::string("an undefined tensor"));
  at::Tensor p = people.to(torch::kCPU, torch::kDouble).contiguous();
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
        SMPLCAP_CHECK(x.is_number() && std::fabs(x.get<double>()) <= 3.4e38, FormatError, path, ": people[", i, "].", key,
                      " must hold numbers within float range, got ", x.dump());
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
  if (J == 0) J = kBody25Joints;  // nobody with keypoints: shape [P, 25, 3] of zeros
  auto out = torch::zeros({int64_t(people.size()), J, 3});
  for (size_t i = 0; i < people.size(); ++i)
    if (!people[i].empty()) out[int64_t(i)].copy_(torch::tensor(people[i]).view({J, 3}));
  return out;
}

std::string openpose_layout(const at::Tensor& op) {
  SMPLCAP_CHECK(op.defined() && op.dim() >= 2 && (op.size(-2) == kBody25Joints || op.size(-2) == kCoco18Joints) &&
                    op.size(-1) == 3,
                ConfigError, "OpenPose keypoints must be [..., 25 | 18, 3] (BODY_25 or COCO-18), got ",
                op.defined() ? smplcap::str(op.sizes()) : std::string("an undefined tensor"));
  return op.size(-2) == kBody25Joints ? "body25" : "coco18";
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
  std::string first;  // the file that set the layout
  for (size_t i = 0; i < files.size(); ++i) {
    auto raw = read_openpose_file(files[i]);
    if (seq.layout.empty() && raw.size(0) > 0 && raw.abs().sum().item<double>() > 0) {
      seq.layout = openpose_layout(raw);
      first = files[i];
    }
    seq.people.push_back(raw);
    seq.frame_index.push_back(frame_number(fs::path(files[i]).filename().string(), int64_t(i)));
  }
  if (seq.layout.empty()) seq.layout = "body25";
  const int64_t J = seq.layout == "body25" ? kBody25Joints : kCoco18Joints;
  for (size_t i = 0; i < files.size(); ++i) {
    at::Tensor& p = seq.people[i];
    if (p.size(1) == J) continue;
    // A file with nobody (or only people without keypoints) reads as [P, 25, 3] zeros: the layout's zeros.
    SMPLCAP_CHECK(p.abs().sum().item<double>() == 0, FormatError, files[i], ": OpenPose people with ", p.size(1),
                  " joints, but ", first, " set the folder's layout to ", seq.layout, " (", J, " joints)");
    p = torch::zeros({p.size(0), J, 3});
  }
  return seq;
}

at::Tensor pad_people(const std::vector<at::Tensor>& people) {
  int64_t P = 0;
  const int64_t J = people.empty() ? 19 : people[0].size(1);
  for (const auto& p : people) {
    SMPLCAP_CHECK(p.dim() == 3 && p.size(1) == J && p.size(2) == 3, ConfigError,
                  "pad_people: every frame is [P_t, ", J, ", 3], got ", p.sizes());
    P = std::max(P, p.size(0));
  }
  auto out = torch::zeros({int64_t(people.size()), P, J, 3});
  for (size_t i = 0; i < people.size(); ++i)
    if (people[i].size(0)) out[int64_t(i)].narrow(0, 0, people[i].size(0)).copy_(people[i]);
  return out;
}

}  // namespace smplcap::io
