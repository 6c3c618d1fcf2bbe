// SPDX-License-Identifier: BSD-3-Clause
// COCO person keypoints JSON (FORMATS.md §3) through nlohmann_json.
#include <torch/types.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "io/json_number.h"
#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/readers.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace smplcap::data {

namespace {
// Numbers through io/json_number.h: nlohmann's own get<>() casts a float out of the target's
// range (2e59 as an id, 1e300 as a keypoint) without a word.
using io::detail::json_float;
using io::detail::json_integer;

int64_t integer_or(const json& obj, const char* key, int64_t fallback) {
  return obj.contains(key) ? json_integer(obj[key], key) : fallback;
}

std::string id_of(const json& a) { return a.contains("id") ? a["id"].dump() : std::string("-1"); }
}  // namespace

Annotations read_coco(const std::string& path, const ReaderOptions& options, int min_keypoints) {
  const std::string file = detail::resolve_file(
      path, {"annotations/person_keypoints_train2017.json", "annotations/person_keypoints_val2017.json",
             "person_keypoints_train2017.json", "person_keypoints_val2017.json"},
      "COCO");
  json j;
  try {
    j = json::parse(read_file(file));
  } catch (const json::exception& e) {
    throw FormatError(str(file, ": not valid JSON: ", e.what()));
  }
  SMPLCAP_CHECK(j.is_object() && j.contains("images") && j.contains("annotations"), FormatError, file,
                ": expected a COCO object with 'images' and 'annotations'");
  SMPLCAP_CHECK(j["images"].is_array() && j["annotations"].is_array(), FormatError, file,
                ": 'images' and 'annotations' must be lists, got ", j["images"].type_name(), " and ",
                j["annotations"].type_name());
  std::unordered_map<int64_t, std::string> names;
  int64_t i_image = 0;
  for (const auto& im : j["images"]) {
    try {
      SMPLCAP_CHECK(im.is_object(), FormatError, file, ": image ", i_image, " is ", im.type_name(),
                    ", expected an object with 'id' and 'file_name'");
      names[json_integer(im.at("id"), "id")] = im.at("file_name").get<std::string>();
    } catch (const json::exception& e) {
      throw FormatError(str(file, ": image ", i_image, ": ", e.what(), " (expected an object with an integer 'id' and a 'file_name')"));
    }
    ++i_image;
  }
  // Images of `annotations/person_keypoints_<split>.json` live in `<root>/<split>/`; a JSON
  // elsewhere has its images beside it.
  fs::path jf(file);
  std::string image_root = jf.parent_path().string(), prefix;
  if (jf.parent_path().filename() == "annotations") {
    image_root = jf.parent_path().parent_path().string();
    std::string stem = jf.stem().string();
    auto pos = stem.rfind('_');
    if (pos != std::string::npos) prefix = stem.substr(pos + 1) + "/";
  }
  struct Row {
    std::string image;
    std::array<float, 51> kp;
    std::array<float, 4> bbox;
  };
  std::vector<Row> rows;
  int64_t skipped = 0, k = 0;
  for (const auto& a : j["annotations"]) {
    ++k;
    try {
      SMPLCAP_CHECK(a.is_object(), FormatError, file, ": annotation ", k - 1, " is ", a.type_name(),
                    ", expected an object with 'keypoints' and 'image_id'");
      if (integer_or(a, "category_id", 1) != 1 || integer_or(a, "iscrowd", 0) != 0) continue;
      const auto& kps = a.at("keypoints");
      SMPLCAP_CHECK(kps.is_array() && kps.size() == 51, FormatError, file, ": annotation ", k - 1, " (id ",
                    id_of(a), ") has ", kps.size(), " keypoint values, expected 51");
      Row r;
      int labelled = 0;
      for (size_t i = 0; i < 51; ++i) r.kp[i] = json_float(kps[i], "a keypoint value");
      for (size_t i = 0; i < 17; ++i) labelled += r.kp[3 * i + 2] > 0;
      if (labelled < min_keypoints) continue;
      r.bbox = {0, 0, 0, 0};
      if (a.contains("bbox")) {
        const auto& b = a["bbox"];
        SMPLCAP_CHECK(b.is_array() && b.size() == 4, FormatError, file, ": annotation ", k - 1, " (id ",
                      id_of(a), ") has a bbox of ", b.is_array() ? b.size() : 1,
                      " values, expected [x, y, width, height]");
        for (size_t i = 0; i < 4; ++i) r.bbox[i] = json_float(b[i], "a bbox value");
        SMPLCAP_CHECK(std::isfinite(r.bbox[0]) && std::isfinite(r.bbox[1]) && std::isfinite(r.bbox[2]) &&
                          std::isfinite(r.bbox[3]) && r.bbox[2] >= 0 && r.bbox[3] >= 0,
                      FormatError, file, ": annotation ", k - 1, " (id ", id_of(a),
                      ") has a bbox that is not finite x, y and a width and height >= 0");
      }
      const int64_t image_id = json_integer(a.at("image_id"), "image_id");
      auto it = names.find(image_id);
      SMPLCAP_CHECK(it != names.end(), FormatError, file, ": annotation ", k - 1, " refers to unknown image_id ",
                    image_id);
      r.image = prefix + it->second;
      rows.push_back(r);
    } catch (const json::exception& e) {
      SMPLCAP_CHECK(options.skip_bad(), FormatError, file, ": annotation ", k - 1, ": ", e.what());
      ++skipped;
    } catch (const FormatError&) {
      if (!options.skip_bad()) throw;
      ++skipped;
    }
  }
  const int64_t n = static_cast<int64_t>(rows.size());
  Annotations ann = Annotations::zeros(n);
  ann.dataset = "coco";
  ann.source = file;
  ann.image_root = image_root;
  ann.skipped = skipped;
  at::Tensor src = torch::zeros({n, 17, 3});
  auto s = src.accessor<float, 3>();
  auto c = ann.center.accessor<float, 2>();
  auto sc = ann.scale.accessor<float, 1>();
  for (int64_t i = 0; i < n; ++i) {
    const Row& r = rows[static_cast<size_t>(i)];
    ann.image_paths[static_cast<size_t>(i)] = r.image;
    for (int q = 0; q < 17; ++q) {
      bool lab = r.kp[3 * q + 2] > 0;  // 1 = labelled but hidden, 2 = visible: both usable (SPIN)
      s[i][q][0] = lab ? r.kp[3 * q] : 0;
      s[i][q][1] = lab ? r.kp[3 * q + 1] : 0;
      s[i][q][2] = lab ? 1 : 0;
    }
    if (r.bbox[2] > 0 && r.bbox[3] > 0) {
      c[i][0] = r.bbox[0] + 0.5f * r.bbox[2];
      c[i][1] = r.bbox[1] + 0.5f * r.bbox[3];
      sc[i] = 1.2f * std::max(r.bbox[2], r.bbox[3]) / 200.f;
    }
  }
  ann.keypoints2d = body::map_joints(src, body::joint_map("coco"));
  ann.has_2d = (ann.keypoints2d.select(-1, 2) > 0).any(1);
  return detail::finish(std::move(ann), options);
}

void write_coco(const Annotations& ann, const std::string& path, const std::vector<int>& image_sizes_wh) {
  json images = json::array(), annotations = json::array();
  std::unordered_map<std::string, int64_t> ids;
  const auto& map = body::joint_map("coco");
  at::Tensor kp = ann.keypoints2d.contiguous();
  auto a = kp.accessor<float, 3>();
  for (int64_t i = 0; i < ann.size(); ++i) {
    const std::string& name = ann.image_paths[static_cast<size_t>(i)];
    auto it = ids.find(name);
    if (it == ids.end()) {
      int64_t id = static_cast<int64_t>(ids.size()) + 1;
      it = ids.emplace(name, id).first;
      json im = {{"id", id}, {"file_name", name}};
      if (image_sizes_wh.size() >= 2 * static_cast<size_t>(i) + 2) {
        im["width"] = image_sizes_wh[2 * i];
        im["height"] = image_sizes_wh[2 * i + 1];
      }
      images.push_back(im);
    }
    std::vector<float> k17(51, 0.f);
    int num = 0;
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    for (int k = 0; k < body::kNumKeypoints; ++k) {
      int q = map.index[k];
      if (q < 0 || a[i][k][2] <= 0) continue;
      k17[3 * q] = a[i][k][0], k17[3 * q + 1] = a[i][k][1], k17[3 * q + 2] = 2;
      ++num;
      x0 = std::min(x0, a[i][k][0]), x1 = std::max(x1, a[i][k][0]);
      y0 = std::min(y0, a[i][k][1]), y1 = std::max(y1, a[i][k][1]);
    }
    json bbox = num ? json::array({x0, y0, x1 - x0, y1 - y0}) : json::array({0, 0, 0, 0});
    annotations.push_back({{"id", i + 1}, {"image_id", it->second}, {"category_id", 1}, {"iscrowd", 0},
                           {"num_keypoints", num}, {"keypoints", k17}, {"bbox", bbox},
                           {"area", num ? (x1 - x0) * (y1 - y0) : 0.f}});
  }
  json cat = {{"id", 1}, {"name", "person"}, {"supercategory", "person"},
              {"keypoints", {"nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder",
                             "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip",
                             "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle"}},
              {"skeleton", {{16, 14}, {14, 12}, {17, 15}, {15, 13}, {12, 13}, {6, 12}, {7, 13}, {6, 7}, {6, 8}, {7, 9},
                            {8, 10}, {9, 11}, {2, 3}, {1, 2}, {1, 3}, {2, 4}, {3, 5}, {4, 6}, {5, 7}}}};
  json out = {{"info", {{"description", "smplcap synthetic data"}}}, {"licenses", json::array()},
              {"images", images}, {"annotations", annotations}, {"categories", json::array({cat})}};
  write_file_atomically(path, out.dump());
}

}  // namespace smplcap::data
