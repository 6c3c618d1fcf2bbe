// SPDX-License-Identifier: BSD-3-Clause
// MPII Human Pose: the stacked-hourglass HDF5 layout and the official release .mat (FORMATS.md §2).
#include <torch/types.h>

#include <cmath>
#include <filesystem>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/mat.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/readers.h"

namespace fs = std::filesystem;

namespace smplcap::data {

namespace {
// Dataset root of an MPII annotation file: the folder above `annot/` when it is in one.
std::string mpii_root(const std::string& file) {
  fs::path p = fs::path(file).parent_path();
  if (p.filename() == "annot" || p.filename() == "annotations") return p.parent_path().string();
  return p.string();
}
}  // namespace

Annotations read_mpii_h5(const std::string& path, const ReaderOptions& options) {
  const std::string file =
      detail::resolve_file(path, {"annot/train.h5", "annot/valid.h5", "train.h5", "valid.h5"}, "MPII");
  io::H5File h5(file);
  at::Tensor part = h5.read("part").to(torch::kDouble);
  SMPLCAP_CHECK(part.dim() == 3 && part.size(1) == 16 && part.size(2) == 2, FormatError, file,
                ": 'part' has shape ", part.sizes(), ", expected [N, 16, 2]");
  const int64_t n = part.size(0);
  std::vector<std::string> names = h5.read_strings("imgname");
  SMPLCAP_CHECK(static_cast<int64_t>(names.size()) == n, FormatError, file, ": 'imgname' has ", names.size(),
                " entries, 'part' ", n);
  Annotations ann = Annotations::zeros(n);
  ann.dataset = "mpii";
  ann.source = file;
  ann.image_root = mpii_root(file);
  for (int64_t i = 0; i < n; ++i) ann.image_paths[static_cast<size_t>(i)] = "images/" + names[static_cast<size_t>(i)];
  // Visibility = "annotated" (missing joints are stored as (0,0)); HMR and SPIN use every
  // annotated point, occluded or not, and the reprojection loss wants exactly that.
  at::Tensor annotated = (part != 0).any(-1, true).to(torch::kDouble);
  at::Tensor src = torch::cat({part * annotated, annotated}, -1).to(torch::kFloat);
  ann.keypoints2d = body::map_joints(src, body::joint_map("mpii"));
  // center [N, 2] (pixels) and scale [N] (or [N, 1]): one row per row of 'part', finite.
  auto read_rows = [&](const char* key, int64_t cols, const char* expected) {
    at::Tensor t = h5.read(key).to(torch::kDouble);
    const bool shape_ok = t.dim() >= 1 && t.size(0) == n && t.numel() == n * cols &&
                          (cols == 1 ? t.dim() <= 2 : t.dim() == 2);
    SMPLCAP_CHECK(shape_ok, FormatError, file, ": '", key, "' has shape ", t.sizes(), ", expected ", expected,
                  " with N = ", n, " (the rows of 'part')");
    t = t.reshape({n, cols});
    const at::Tensor bad = torch::isfinite(t).all(1).logical_not();
    if (bad.any().item<bool>()) {
      const int64_t i = bad.nonzero()[0][0].item<int64_t>();
      std::string row = cols > 1 ? "(" : "";
      for (int64_t c = 0; c < cols; ++c) row += str(c ? ", " : "", t[i][c].item<double>());
      if (cols > 1) row += ")";
      throw FormatError(str(file, ": '", key, "' row ", i, " (", ann.image_paths[static_cast<size_t>(i)], ") is ", row,
                            "; expected finite numbers (", bad.sum().item<int64_t>(), " of ", n, " rows are not)"));
    }
    return t;
  };
  if (h5.has("center")) ann.center = read_rows("center", 2, "[N, 2]").to(torch::kFloat);
  if (h5.has("scale")) ann.scale = read_rows("scale", 1, "[N]").reshape({n}).to(torch::kFloat);
  ann.has_2d = annotated.squeeze(-1).sum(1) > 0;
  return detail::finish(std::move(ann), options);
}

void write_mpii_h5(const Annotations& ann, const std::string& path) {
  const int64_t n = ann.size();
  const auto& map = body::joint_map("mpii");
  at::Tensor part = torch::zeros({n, 16, 2}, torch::kDouble), vis = torch::zeros({n, 16}, torch::kDouble);
  at::Tensor kp = ann.keypoints2d.to(torch::kDouble);
  for (int k = 0; k < body::kNumKeypoints; ++k) {
    int q = map.index[k];
    if (q < 0) continue;
    at::Tensor v = kp.select(1, k).select(-1, 2);
    part.select(1, q).copy_(kp.select(1, k).narrow(-1, 0, 2) * v.unsqueeze(-1));
    vis.select(1, q).copy_(v);
  }
  // PCKh normaliser: 0.6 × head-box diagonal; without a head box use the neck–head segment as
  // the box side (diagonal = √2 × side).
  at::Tensor head = (part.select(1, 9) - part.select(1, 8)).norm(2, -1);
  std::vector<std::string> names;
  for (const auto& p : ann.image_paths) names.push_back(fs::path(p).filename().string());
  at::Tensor d = part.select(1, 7) - part.select(1, 6);
  // float64 arrays and 13-byte fixed-length names, as pose-hg-train's annot/*.h5 have them.
  io::H5File::create_atomic(path, [&](io::H5File& w) {
    w.write_attribute("/", "name", std::string("mpii"));
    w.write("center", ann.center.to(torch::kDouble));
    w.write("scale", ann.scale.to(torch::kDouble));
    w.write("part", part);
    w.write("visible", vis);
    w.write_strings("imgname", names, {}, 13);
    w.write("index", torch::arange(n, torch::kDouble));
    w.write("person", torch::zeros({n}, torch::kDouble));
    w.write("normalize", 0.6 * std::sqrt(2.0) * head);
    w.write("torsoangle", torch::atan2(d.select(-1, 0), -d.select(-1, 1)) * (180.0 / M_PI));
  });
}

// ---------------------------------------------------------------------------------------------
// Official release struct. The quirks (HMR mpii_to_tfrecords.py): `is_visible` may be '1', 1 or
// empty; `annorect` and `point` are scalars instead of arrays when there is only one.

Annotations read_mpii_mat(const std::string& path, const ReaderOptions& options, bool include_test) {
  const std::string file = detail::resolve_file(
      path, {"mpii_human_pose_v1_u12_1.mat", "annot/mpii_human_pose_v1_u12_1.mat", "mpii_human_pose_v1_u12_2/mpii_human_pose_v1_u12_1.mat"},
      "MPII");
  const io::MatVariable var = io::read_mat_variable(file, "RELEASE");
  const io::MatValue rel = var.value();
  SMPLCAP_CHECK(rel.is_struct(), FormatError, file, ": 'RELEASE' is not a struct");
  const io::MatValue annolist = rel.field("annolist");
  const io::MatValue img_train = rel.field("img_train");
  SMPLCAP_CHECK(annolist.valid(), FormatError, file, ": RELEASE has no 'annolist'");
  const at::Tensor train_flags = img_train.is_numeric() ? img_train.array().reshape({-1}) : at::Tensor();
  const int64_t nimg = annolist.numel();
  std::vector<std::string> names;
  std::vector<std::array<float, 48>> parts;
  std::vector<std::array<float, 3>> boxes;  // center x, y, scale
  for (int64_t im = 0; im < nimg; ++im) {
    if (!include_test && train_flags.defined() && im < train_flags.numel() && train_flags[im].item<double>() == 0)
      continue;
    std::string name = annolist.field("image", im).field("name").string();
    const io::MatValue rects = annolist.field("annorect", im);
    const int64_t nr = rects.is_struct() ? rects.numel() : 0;
    for (int64_t r = 0; r < nr; ++r) {
      const io::MatValue pts = rects.field("annopoints", r).field("point");
      const int64_t np = pts.is_struct() ? pts.numel() : 0;
      if (np == 0) continue;
      std::array<float, 48> p{};
      for (int64_t k = 0; k < np; ++k) {
        double id = pts.field("id", k).scalar();
        if (!(id >= 0 && id < 16)) continue;
        int q = static_cast<int>(id);
        p[3 * q] = static_cast<float>(pts.field("x", k).scalar(0));
        p[3 * q + 1] = static_cast<float>(pts.field("y", k).scalar(0));
        p[3 * q + 2] = 1;  // every annotated point, as HMR (is_visible only marks unoccluded ones)
      }
      const io::MatValue obj = rects.field("objpos", r);
      boxes.push_back({static_cast<float>(obj.field("x").scalar(0)), static_cast<float>(obj.field("y").scalar(0)),
                       static_cast<float>(rects.field("scale", r).scalar(0))});
      parts.push_back(p);
      names.push_back("images/" + name);
    }
  }
  const int64_t n = static_cast<int64_t>(parts.size());
  Annotations ann = Annotations::zeros(n);
  ann.dataset = "mpii";
  ann.source = file;
  ann.image_root = mpii_root(file);
  ann.image_paths = names;
  at::Tensor src = torch::zeros({n, 16, 3});
  for (int64_t i = 0; i < n; ++i) {
    src[i].copy_(torch::from_blob(parts[static_cast<size_t>(i)].data(), {16, 3}, torch::kFloat));
    ann.center[i][0] = boxes[static_cast<size_t>(i)][0];
    ann.center[i][1] = boxes[static_cast<size_t>(i)][1];
    ann.scale[i] = boxes[static_cast<size_t>(i)][2];
  }
  ann.keypoints2d = body::map_joints(src, body::joint_map("mpii"));
  ann.has_2d.fill_(true);
  return detail::finish(std::move(ann), options);
}

}  // namespace smplcap::data
