// SPDX-License-Identifier: BSD-3-Clause
// LSP / LSP-extended `joints.mat` through io/mat.h (FORMATS.md §1).
#include <torch/types.h>

#include <cstdio>
#include <filesystem>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/readers.h"
#include "smplcap/io/mat.h"

namespace fs = std::filesystem;

namespace smplcap::data {

Annotations read_lsp(const std::string& path, const ReaderOptions& options) {
  const std::string file = detail::resolve_file(path, {"joints.mat"}, "LSP");
  const io::MatVariable var = io::read_mat_variable(file, "joints");
  const io::MatValue joints = var.value();
  const std::vector<int64_t> d = joints.dims();
  SMPLCAP_CHECK(joints.is_numeric() && (d.size() == 3 || d.size() == 2), FormatError, file,
                ": 'joints' must be a 3-D numeric array");
  const int64_t d0 = d[0], d1 = d[1], n = d.size() == 3 ? d[2] : 1;
  // LSP is 3x14xN with flag 0 = visible; LSP-extended is 14x3xN with flag 1 = visible (HMR
  // lsp_to_tfrecords.py). The layout tells the two apart, not the sample count.
  const bool extended = (d0 == 14 && d1 == 3);
  SMPLCAP_CHECK(extended || (d0 == 3 && d1 == 14), FormatError, file, ": 'joints' is ", d0, "x", d1, "x", n,
                ", expected 3x14xN (LSP) or 14x3xN (LSP-extended)");
  // array() reverses MATLAB's dims: [N, 14, 3] for LSP, [N, 3, 14] for LSP-extended.
  at::Tensor a = joints.array().reshape({n, d1, d0});
  if (extended) a = a.transpose(1, 2);
  at::Tensor vis = a.select(2, 2) > 0.5;
  if (!extended) vis = vis.logical_not();  // LSP: 1 = occluded
  Annotations ann = Annotations::zeros(n);
  ann.dataset = extended ? "lsp_ext" : "lsp";
  ann.source = file;
  ann.image_root = fs::path(file).parent_path().string();
  ann.keypoints2d.narrow(1, 0, 14).copy_(torch::cat({a.narrow(2, 0, 2), vis.unsqueeze(-1).to(torch::kDouble)}, 2));
  char name[32];
  for (int64_t i = 0; i < n; ++i) {
    std::snprintf(name, sizeof(name), extended ? "images/im%05lld.jpg" : "images/im%04lld.jpg",
                  static_cast<long long>(i + 1));
    ann.image_paths[static_cast<size_t>(i)] = name;
  }
  ann.has_2d.fill_(true);
  return detail::finish(std::move(ann), options);
}

void write_lsp(const Annotations& ann, const std::string& path, bool extended) {
  at::Tensor kp = ann.keypoints2d.narrow(1, 0, 14).to(torch::kDouble);  // [N, 14, 3]
  at::Tensor flag = kp.select(2, 2) > 0.5;
  if (!extended) flag = flag.logical_not();
  at::Tensor a = torch::cat({kp.narrow(2, 0, 2), flag.unsqueeze(-1).to(torch::kDouble)}, 2);
  // [N, 14, 3] is written as 3x14xN (LSP); LSP-extended's 14x3xN is [N, 3, 14].
  io::write_mat_array(path, "joints", extended ? a.transpose(1, 2) : a);
}

}  // namespace smplcap::data
