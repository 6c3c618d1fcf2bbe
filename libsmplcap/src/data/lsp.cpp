// SPDX-License-Identifier: BSD-3-Clause
// LSP / LSP-extended `joints.mat` through libmatio (FORMATS.md §1).
#include <matio.h>
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/data/joints.h"
#include "smplcap/data/readers.h"

namespace fs = std::filesystem;

namespace smplcap::data {

Annotations read_lsp(const std::string& path, const ReaderOptions& options) {
  const std::string file = detail::resolve_file(path, {"joints.mat"}, "LSP");
  mat_t* mat = Mat_Open(file.c_str(), MAT_ACC_RDONLY);
  SMPLCAP_CHECK(mat, IoError, "cannot open MAT file ", file);
  matvar_t* var = Mat_VarRead(mat, "joints");
  Mat_Close(mat);
  SMPLCAP_CHECK(var, FormatError, file, ": no variable 'joints'");
  std::unique_ptr<matvar_t, void (*)(matvar_t*)> guard(var, Mat_VarFree);
  SMPLCAP_CHECK(var->rank == 3 || var->rank == 2, FormatError, file, ": 'joints' must be 3-D, has rank ", var->rank);
  SMPLCAP_CHECK(var->class_type == MAT_C_DOUBLE || var->class_type == MAT_C_SINGLE, FormatError, file,
                ": 'joints' must be a double or single matrix");
  const size_t d0 = var->dims[0], d1 = var->dims[1], n = var->rank == 3 ? var->dims[2] : 1;
  // LSP is 3x14xN with flag 0 = visible; LSP-extended is 14x3xN with flag 1 = visible (HMR
  // lsp_to_tfrecords.py). The layout tells the two apart, not the sample count.
  const bool extended = (d0 == 14 && d1 == 3);
  SMPLCAP_CHECK(extended || (d0 == 3 && d1 == 14), FormatError, file, ": 'joints' is ", d0, "x", d1, "x", n,
                ", expected 3x14xN (LSP) or 14x3xN (LSP-extended)");
  auto value = [&](size_t idx) -> double {
    return var->class_type == MAT_C_DOUBLE ? static_cast<const double*>(var->data)[idx]
                                           : static_cast<const float*>(var->data)[idx];
  };
  Annotations ann = Annotations::zeros(static_cast<int64_t>(n));
  ann.dataset = extended ? "lsp_ext" : "lsp";
  ann.source = file;
  ann.image_root = fs::path(file).parent_path().string();
  auto kp = ann.keypoints2d.accessor<float, 3>();
  char name[32];
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < 14; ++j) {
      for (size_t c = 0; c < 3; ++c) {
        // Column-major: element (a,b,k) sits at a + d0*(b + d1*k).
        size_t idx = extended ? j + d0 * (c + d1 * i) : c + d0 * (j + d1 * i);
        double v = value(idx);
        if (c == 2) v = extended ? (v > 0.5 ? 1 : 0) : (v > 0.5 ? 0 : 1);
        kp[static_cast<int64_t>(i)][static_cast<int64_t>(j)][static_cast<int64_t>(c)] = static_cast<float>(v);
      }
    }
    std::snprintf(name, sizeof(name), extended ? "images/im%05zu.jpg" : "images/im%04zu.jpg", i + 1);
    ann.image_paths[i] = name;
  }
  ann.has_2d.fill_(true);
  return detail::finish(std::move(ann), options);
}

void write_lsp(const Annotations& ann, const std::string& path, bool extended) {
  const int64_t n = ann.size();
  at::Tensor kp = ann.keypoints2d.to(torch::kDouble).contiguous();
  auto a = kp.accessor<double, 3>();
  std::vector<double> data(static_cast<size_t>(n) * 14 * 3);
  size_t d0 = extended ? 14 : 3, d1 = extended ? 3 : 14;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < 14; ++j)
      for (int64_t c = 0; c < 3; ++c) {
        double v = a[i][j][c];
        if (c == 2) v = extended ? (v > 0.5 ? 1 : 0) : (v > 0.5 ? 0 : 1);
        size_t idx = extended ? j + d0 * (c + d1 * i) : c + d0 * (j + d1 * i);
        data[idx] = v;
      }
  write_atomically(path, [&](const std::string& tmp) {
    mat_t* mat = Mat_CreateVer(tmp.c_str(), nullptr, MAT_FT_MAT5);
    SMPLCAP_CHECK(mat, IoError, "cannot create MAT file ", tmp);
    size_t dims[3] = {d0, d1, static_cast<size_t>(n)};
    matvar_t* var = Mat_VarCreate("joints", MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims, data.data(), MAT_F_DONT_COPY_DATA);
    int rc = var ? Mat_VarWrite(mat, var, MAT_COMPRESSION_ZLIB) : 1;
    if (var) Mat_VarFree(var);
    Mat_Close(mat);
    SMPLCAP_CHECK(rc == 0, IoError, "cannot write 'joints' to ", path);
  });
}

}  // namespace smplcap::data
