// SPDX-License-Identifier: BSD-3-Clause
// MPII Human Pose: the stacked-hourglass HDF5 layout and the official release .mat (FORMATS.md §2).
#include <matio.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/data/joints.h"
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
  detail::H5Reader h5(file);
  at::Tensor part = h5.read("part");
  const int64_t n = part.size(0);
  SMPLCAP_CHECK(part.dim() == 3 && part.size(1) == 16 && part.size(2) == 2, FormatError, file,
                ": 'part' has shape ", part.sizes(), ", expected [N, 16, 2]");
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
  ann.keypoints2d = map_joints(src, joint_map("mpii"));
  if (h5.has("center")) ann.center = h5.read("center").reshape({n, 2}).to(torch::kFloat);
  if (h5.has("scale")) ann.scale = h5.read("scale").reshape({n}).to(torch::kFloat);
  ann.has_2d = annotated.squeeze(-1).sum(1) > 0;
  return detail::finish(std::move(ann), options);
}

void write_mpii_h5(const Annotations& ann, const std::string& path) {
  const int64_t n = ann.size();
  const auto& map = joint_map("mpii");
  at::Tensor part = torch::zeros({n, 16, 2}, torch::kDouble), vis = torch::zeros({n, 16}, torch::kDouble);
  at::Tensor kp = ann.keypoints2d.to(torch::kDouble);
  for (int k = 0; k < kNumKeypoints; ++k) {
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
  write_atomically(path, [&](const std::string& tmp) {
    detail::H5Writer w(tmp);
    w.write_attribute("name", "mpii");
    w.write("center", ann.center);
    w.write("scale", ann.scale);
    w.write("part", part);
    w.write("visible", vis);
    w.write_strings("imgname", names, 13);
    w.write("index", torch::arange(n, torch::kDouble));
    w.write("person", torch::zeros({n}, torch::kDouble));
    w.write("normalize", 0.6 * std::sqrt(2.0) * head);
    w.write("torsoangle", torch::atan2(d.select(-1, 0), -d.select(-1, 1)) * (180.0 / M_PI));
    w.close();
  });
}

// ---------------------------------------------------------------------------------------------
// Official release struct. The quirks (HMR mpii_to_tfrecords.py): `is_visible` may be '1', 1 or
// empty; `annorect` and `point` are scalars instead of arrays when there is only one.
namespace {
double mat_scalar(const matvar_t* v, double dflt = NAN) {
  if (!v || !v->data || v->nbytes == 0) return dflt;
  switch (v->class_type) {
    case MAT_C_DOUBLE: return *static_cast<const double*>(v->data);
    case MAT_C_SINGLE: return *static_cast<const float*>(v->data);
    case MAT_C_INT8: return *static_cast<const int8_t*>(v->data);
    case MAT_C_UINT8: return *static_cast<const uint8_t*>(v->data);
    case MAT_C_INT16: return *static_cast<const int16_t*>(v->data);
    case MAT_C_UINT16: return *static_cast<const uint16_t*>(v->data);
    case MAT_C_INT32: return *static_cast<const int32_t*>(v->data);
    case MAT_C_UINT32: return *static_cast<const uint32_t*>(v->data);
    case MAT_C_INT64: return static_cast<double>(*static_cast<const int64_t*>(v->data));
    case MAT_C_UINT64: return static_cast<double>(*static_cast<const uint64_t*>(v->data));
    case MAT_C_CHAR: {
      if (v->data_type == MAT_T_UINT8 || v->data_type == MAT_T_UTF8) return *static_cast<const char*>(v->data) - '0';
      return *static_cast<const uint16_t*>(v->data) - '0';
    }
    default: return dflt;
  }
}
std::string mat_string(const matvar_t* v) {
  if (!v || !v->data || v->class_type != MAT_C_CHAR) return "";
  size_t n = v->nbytes / std::max<size_t>(1, v->data_size);
  std::string s;
  for (size_t i = 0; i < n; ++i) {
    if (v->data_size == 1)
      s.push_back(static_cast<const char*>(v->data)[i]);
    else
      s.push_back(static_cast<char>(static_cast<const uint16_t*>(v->data)[i]));
  }
  return s;
}
size_t mat_numel(const matvar_t* v) {
  if (!v) return 0;
  size_t n = 1;
  for (int i = 0; i < v->rank; ++i) n *= v->dims[i];
  return n;
}
matvar_t* field(matvar_t* s, const char* name, size_t index = 0) {
  if (!s || s->class_type != MAT_C_STRUCT) return nullptr;
  return Mat_VarGetStructFieldByName(s, name, index);
}
}  // namespace

Annotations read_mpii_mat(const std::string& path, const ReaderOptions& options, bool include_test) {
  const std::string file = detail::resolve_file(
      path, {"mpii_human_pose_v1_u12_1.mat", "annot/mpii_human_pose_v1_u12_1.mat", "mpii_human_pose_v1_u12_2/mpii_human_pose_v1_u12_1.mat"},
      "MPII");
  mat_t* mat = Mat_Open(file.c_str(), MAT_ACC_RDONLY);
  SMPLCAP_CHECK(mat, IoError, "cannot open MAT file ", file);
  matvar_t* rel = Mat_VarRead(mat, "RELEASE");
  Mat_Close(mat);
  SMPLCAP_CHECK(rel && rel->class_type == MAT_C_STRUCT, FormatError, file, ": no struct 'RELEASE'");
  std::unique_ptr<matvar_t, void (*)(matvar_t*)> guard(rel, Mat_VarFree);
  matvar_t* annolist = field(rel, "annolist");
  matvar_t* img_train = field(rel, "img_train");
  SMPLCAP_CHECK(annolist, FormatError, file, ": RELEASE has no 'annolist'");
  const size_t nimg = mat_numel(annolist);
  std::vector<std::string> names;
  std::vector<std::array<float, 48>> parts;
  std::vector<std::array<float, 3>> boxes;  // center x, y, scale
  for (size_t im = 0; im < nimg; ++im) {
    if (!include_test && img_train && img_train->data && im < mat_numel(img_train) &&
        static_cast<const double*>(img_train->data)[im] == 0)
      continue;
    std::string name = mat_string(field(field(annolist, "image", im), "name"));
    matvar_t* rects = field(annolist, "annorect", im);
    const size_t nr = rects && rects->class_type == MAT_C_STRUCT ? mat_numel(rects) : 0;
    for (size_t r = 0; r < nr; ++r) {
      matvar_t* ap = field(rects, "annopoints", r);
      matvar_t* pts = field(ap, "point");
      const size_t np = pts && pts->class_type == MAT_C_STRUCT ? mat_numel(pts) : 0;
      if (np == 0) continue;
      std::array<float, 48> p{};
      for (size_t k = 0; k < np; ++k) {
        double id = mat_scalar(field(pts, "id", k));
        if (!(id >= 0 && id < 16)) continue;
        int q = static_cast<int>(id);
        p[3 * q] = static_cast<float>(mat_scalar(field(pts, "x", k), 0));
        p[3 * q + 1] = static_cast<float>(mat_scalar(field(pts, "y", k), 0));
        p[3 * q + 2] = 1;  // every annotated point, as HMR (is_visible only marks unoccluded ones)
      }
      matvar_t* obj = field(rects, "objpos", r);
      boxes.push_back({static_cast<float>(mat_scalar(field(obj, "x"), 0)), static_cast<float>(mat_scalar(field(obj, "y"), 0)),
                       static_cast<float>(mat_scalar(field(rects, "scale", r), 0))});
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
  ann.keypoints2d = map_joints(src, joint_map("mpii"));
  ann.has_2d.fill_(true);
  return detail::finish(std::move(ann), options);
}

}  // namespace smplcap::data
