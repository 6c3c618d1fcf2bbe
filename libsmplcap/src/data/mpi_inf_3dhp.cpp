// SPDX-License-Identifier: BSD-3-Clause
// MPI-INF-3DHP training `annot.mat` (FORMATS.md §5): per camera cells of (N, 56) 2D and (N, 84)
// 3D values (28 joints, mm), read through libmatio.
#include <matio.h>
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/data/joints.h"
#include "smplcap/data/readers.h"

namespace fs = std::filesystem;

namespace smplcap::data {

namespace {
// An (N, C) real matrix as a float64 [N, C] tensor (MATLAB stores it column-major).
at::Tensor mat_matrix(const matvar_t* v, const std::string& file, const std::string& what) {
  SMPLCAP_CHECK(v && v->rank == 2 && (v->class_type == MAT_C_DOUBLE || v->class_type == MAT_C_SINGLE), FormatError,
                file, ": ", what, " is not a real matrix");
  const int64_t r = static_cast<int64_t>(v->dims[0]), c = static_cast<int64_t>(v->dims[1]);
  at::Tensor t = v->class_type == MAT_C_DOUBLE
                     ? torch::from_blob(v->data, {c, r}, torch::kDouble).clone()
                     : torch::from_blob(v->data, {c, r}, torch::kFloat).to(torch::kDouble);
  return t.t().contiguous();
}
}  // namespace

Annotations read_mpi_inf_3dhp(const std::string& path, const ReaderOptions& options, int frame_step) {
  const std::string file = detail::resolve_file(path, {"annot.mat"}, "MPI-INF-3DHP");
  SMPLCAP_CHECK(frame_step >= 1, ConfigError, "frame_step must be >= 1, got ", frame_step);
  mat_t* mat = Mat_Open(file.c_str(), MAT_ACC_RDONLY);
  SMPLCAP_CHECK(mat, IoError, "cannot open MAT file ", file);
  matvar_t* a2 = Mat_VarRead(mat, "annot2");
  matvar_t* a3 = Mat_VarRead(mat, "annot3");
  Mat_Close(mat);
  std::unique_ptr<matvar_t, void (*)(matvar_t*)> g2(a2, Mat_VarFree), g3(a3, Mat_VarFree);
  SMPLCAP_CHECK(a2 && a2->class_type == MAT_C_CELL, FormatError, file, ": no cell array 'annot2'");
  SMPLCAP_CHECK(a3 && a3->class_type == MAT_C_CELL, FormatError, file, ": no cell array 'annot3'");
  const int ncam = static_cast<int>(a2->dims[0] * a2->dims[1]);
  std::vector<at::Tensor> kp2, kp3;
  std::vector<std::string> names;
  const fs::path root = fs::path(file).parent_path();
  for (int cam = 0; cam < ncam; ++cam) {
    at::Tensor p2 = mat_matrix(Mat_VarGetCell(a2, cam), file, str("annot2{", cam + 1, "}"));
    at::Tensor p3 = mat_matrix(Mat_VarGetCell(a3, cam), file, str("annot3{", cam + 1, "}"));
    SMPLCAP_CHECK(p2.size(1) == 56 && p3.size(1) == 84 && p2.size(0) == p3.size(0), FormatError, file,
                  ": camera ", cam, ": annot2/annot3 have shapes ", p2.sizes(), " / ", p3.sizes(),
                  ", expected [N, 56] / [N, 84]");
    at::Tensor idx = torch::arange(0, p2.size(0), frame_step, torch::kLong);
    at::Tensor s2 = p2.index_select(0, idx).reshape({-1, 28, 2});
    at::Tensor s3 = p3.index_select(0, idx).reshape({-1, 28, 3}) / 1000.0;  // mm → m
    kp2.push_back(torch::cat({s2, torch::ones({s2.size(0), 28, 1}, torch::kDouble)}, -1));
    kp3.push_back(torch::cat({s3, torch::ones({s3.size(0), 28, 1}, torch::kDouble)}, -1));
    char name[64];
    for (int64_t f = 0; f < p2.size(0); f += frame_step) {
      std::snprintf(name, sizeof(name), "imageFrames/video_%d/frame_%06lld.jpg", cam, static_cast<long long>(f + 1));
      names.push_back(name);
    }
  }
  const int64_t n = static_cast<int64_t>(names.size());
  Annotations ann = Annotations::zeros(n);
  ann.dataset = "mpi_inf_3dhp";
  ann.source = file;
  ann.image_root = root.string();
  ann.image_paths = names;
  if (n > 0) {
    ann.keypoints2d = map_joints(torch::cat(kp2).to(torch::kFloat), joint_map("3dhp28"));
    ann.keypoints3d = map_joints(torch::cat(kp3).to(torch::kFloat), joint_map("3dhp28"));
  }
  ann.has_2d.fill_(true);
  ann.has_3d.fill_(true);
  return detail::finish(std::move(ann), options);
}

}  // namespace smplcap::data
