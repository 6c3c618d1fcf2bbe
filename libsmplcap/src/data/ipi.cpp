// SPDX-License-Identifier: BSD-3-Clause
// iPi-style mocap sets (docs/datasets.md): BVH mocap + subject.json (height, cameras) + frames, per
// sequence folder.
#include <cstdint>
#include <torch/types.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/bvh_keypoints.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/readers.h"
#include "smplcap/io/bvh.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace smplcap::data {

namespace {

struct IpiCamera {
  std::string name;
  double K[9], R[9], t[3];
  int width = 0, height = 0;
};

struct Subject {
  double height_m = 0;
  int64_t first_frame = 0;
  std::vector<IpiCamera> cameras;
};

// A rows × cols matrix as nested arrays ([[..], [..]]) or one flat row-major array.
void read_matrix(const json& j, const std::string& key, int rows, int cols, double* out, const std::string& file,
                 const std::string& where) {
  SMPLCAP_CHECK(j.contains(key), FormatError, file, ": ", where, " has no '", key, "'");
  const json& m = j[key];
  std::vector<double> v;
  auto number = [&](const json& x) {
    SMPLCAP_CHECK(x.is_number(), FormatError, file, ": ", where, ".", key, " holds a non-number: ", x.dump());
    v.push_back(x.get<double>());
  };
  SMPLCAP_CHECK(m.is_array(), FormatError, file, ": ", where, ".", key, " must be an array");
  for (const auto& row : m) {
    if (row.is_array()) {
      SMPLCAP_CHECK(static_cast<int>(row.size()) == cols, FormatError, file, ": ", where, ".", key, " has a row of ",
                    row.size(), " values, expected ", cols);
      for (const auto& x : row) number(x);
    } else {
      number(row);
    }
  }
  SMPLCAP_CHECK(static_cast<int>(v.size()) == rows * cols, FormatError, file, ": ", where, ".", key, " has ", v.size(),
                " values, expected ", rows, "x", cols);
  std::copy(v.begin(), v.end(), out);
}

Subject read_subject(const std::string& file) {
  json j;
  try {
    j = json::parse(read_file(file));
  } catch (const json::exception& e) {
    throw FormatError(str(file, ": not valid JSON: ", e.what()));
  }
  SMPLCAP_CHECK(j.is_object(), FormatError, file, ": expected a JSON object with 'height_m' and 'cameras'");
  Subject s;
  SMPLCAP_CHECK(j.contains("height_m") && j["height_m"].is_number() && j["height_m"].get<double>() > 0, FormatError,
                file, ": 'height_m' must be the subject's height in metres (a number > 0)");
  s.height_m = j["height_m"].get<double>();
  if (j.contains("first_frame")) {
    SMPLCAP_CHECK(j["first_frame"].is_number_integer() && j["first_frame"].get<int64_t>() >= 0, FormatError, file,
                  ": 'first_frame' must be an integer >= 0 (the image index of BVH frame 0)");
    s.first_frame = j["first_frame"].get<int64_t>();
  }
  SMPLCAP_CHECK(j.contains("cameras") && j["cameras"].is_array() && !j["cameras"].empty(), FormatError, file,
                ": 'cameras' must be a non-empty list of {name, K, R, t}");
  for (size_t c = 0; c < j["cameras"].size(); ++c) {
    const json& cj = j["cameras"][c];
    const std::string where = str("cameras[", c, "]");
    SMPLCAP_CHECK(
        cj.is_object() && cj.contains("name") && cj["name"].is_string() && !cj["name"].get<std::string>().empty(),
        FormatError, file, ": ", where, " needs a non-empty 'name' (its frames folder)");
    IpiCamera cam;
    cam.name = cj["name"].get<std::string>();
    read_matrix(cj, "K", 3, 3, cam.K, file, where);
    read_matrix(cj, "R", 3, 3, cam.R, file, where);
    read_matrix(cj, "t", 1, 3, cam.t, file, where);
    SMPLCAP_CHECK(cam.K[0] > 0 && cam.K[4] > 0, FormatError, file, ": ", where, ".K must have positive focal lengths");
    for (const char* key : {"width", "height"})
      if (cj.contains(key))
        SMPLCAP_CHECK(cj[key].is_number_integer() && cj[key].get<int64_t>() > 0 && cj[key].get<int64_t>() <= INT32_MAX, FormatError, file, ": ", where, ".", key,
                      " must be a positive integer (px)");
    cam.width = cj.value("width", 0);
    cam.height = cj.value("height", 0);
    s.cameras.push_back(cam);
  }
  return s;
}

}  // namespace

Annotations read_ipi(const std::string& path, const ReaderOptions& options, int frame_step, double bvh_unit) {
  SMPLCAP_CHECK(frame_step >= 1, ConfigError, "read_ipi: frame_step must be >= 1, got ", frame_step);
  SMPLCAP_CHECK(bvh_unit > 0, ConfigError, "read_ipi: bvh_unit (metres per BVH unit) must be > 0, got ", bvh_unit);
  SMPLCAP_CHECK(fs::is_directory(path), IoError, "iPi: no such folder: ", path);
  fs::path given = fs::path(path).lexically_normal();
  if (given.filename().empty()) given = given.parent_path();  // trailing separator
  fs::path root;
  std::vector<std::string> sequences;
  if (fs::is_regular_file(given / "motion.bvh")) {
    root = given.parent_path();
    sequences.push_back(given.filename().string());
  } else {
    root = given;
    for (const auto& e : fs::directory_iterator(given))
      if (e.is_directory() && fs::is_regular_file(e.path() / "motion.bvh"))
        sequences.push_back(e.path().filename().string());
    std::sort(sequences.begin(), sequences.end());
    SMPLCAP_CHECK(!sequences.empty(), IoError, "iPi: ", path,
                  " holds neither motion.bvh nor sequence folders with one (expected <root>/<sequence>/motion.bvh, "
                  "subject.json, frames/<camera>/frame_%06d.jpg)");
  }
  std::vector<std::string> names;
  std::vector<at::Tensor> kp2, kp3, heights, intr;
  char buf[64];
  for (const auto& seq : sequences) {
    const fs::path dir = root / seq;
    const std::string bvh_file = (dir / "motion.bvh").string(), subject_file = (dir / "subject.json").string();
    SMPLCAP_CHECK(fs::is_regular_file(subject_file), IoError, "iPi: sequence ", dir.string(),
                  " has motion.bvh but no subject.json (height_m and cameras)");
    const io::Bvh bvh = io::read_bvh(bvh_file);
    const Subject subject = read_subject(subject_file);
    const body::BvhKeypointMap map = body::resolve_bvh_keypoints(bvh, bvh_file);
    at::Tensor world = body::bvh_keypoints(bvh, map, bvh_unit);  // [F, 19, 4] metres
    at::Tensor idx = torch::arange(0, bvh.num_frames, frame_step, torch::kLong);
    world = world.index_select(0, idx);
    const int64_t m = world.size(0);
    at::Tensor present = world.select(2, 3) > 0;  // [m, 19]
    at::Tensor X = world.narrow(2, 0, 3);
    for (const auto& cam : subject.cameras) {
      at::Tensor R = torch::from_blob(const_cast<double*>(cam.R), {3, 3}, torch::kDouble).clone();
      at::Tensor t = torch::from_blob(const_cast<double*>(cam.t), {3}, torch::kDouble).clone();
      at::Tensor K = torch::from_blob(const_cast<double*>(cam.K), {3, 3}, torch::kDouble).clone();
      at::Tensor Xc = torch::matmul(X, R.t()) + t;  // [m, 19, 3] camera frame
      at::Tensor z = Xc.select(2, 2);
      at::Tensor h = torch::matmul(Xc, K.t());
      at::Tensor uv = h.narrow(2, 0, 2) / h.narrow(2, 2, 1).clamp_min(1e-9);
      at::Tensor vis = present & (z > 0);
      if (cam.width > 0 && cam.height > 0)
        vis = vis & (uv.select(2, 0) >= 0) & (uv.select(2, 0) <= cam.width - 1) & (uv.select(2, 1) >= 0) &
              (uv.select(2, 1) <= cam.height - 1);
      at::Tensor v2 = vis.to(torch::kDouble).unsqueeze(2), v3 = present.to(torch::kDouble).unsqueeze(2);
      kp2.push_back(torch::cat({uv * v2, v2}, 2));
      kp3.push_back(torch::cat({Xc * v3, v3}, 2));
      heights.push_back(torch::full({m}, subject.height_m, torch::kDouble));
      intr.push_back(torch::tensor({cam.K[0], cam.K[4], cam.K[2], cam.K[5]}, torch::kDouble).expand({m, 4}));
      auto acc = idx.accessor<int64_t, 1>();
      for (int64_t i = 0; i < m; ++i) {
        std::snprintf(buf, sizeof(buf), "/frame_%06lld.jpg", static_cast<long long>(subject.first_frame + acc[i]));
        names.push_back(seq + "/frames/" + cam.name + buf);
      }
    }
  }
  const int64_t n = static_cast<int64_t>(names.size());
  Annotations ann = Annotations::zeros(n);
  ann.dataset = "ipi";
  ann.source = root.string();
  ann.image_root = root.string();
  ann.image_paths = names;
  if (n > 0) {
    ann.keypoints2d = torch::cat(kp2).to(torch::kFloat);
    ann.keypoints3d = torch::cat(kp3).to(torch::kFloat);
    ann.height = torch::cat(heights).to(torch::kFloat);
    ann.intrinsics = torch::cat(intr).to(torch::kFloat);
  }
  ann.has_2d = ann.keypoints2d.select(2, 2).sum(1) > 0;
  ann.has_3d.fill_(true);
  ann.has_height.fill_(true);
  return detail::finish(std::move(ann), options);
}

}  // namespace smplcap::data
