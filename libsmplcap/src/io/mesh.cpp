// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/mesh.h"

#include <torch/types.h>

#include <cstdio>
#include <fstream>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

void write_obj(const std::string& path, const at::Tensor& vertices, const at::Tensor& faces) {
  SMPLCAP_CHECK(vertices.dim() == 2 && vertices.size(1) == 3, ConfigError, path, ": vertices must be [N, 3], got ",
                vertices.sizes());
  SMPLCAP_CHECK(faces.dim() == 2 && faces.size(1) == 3, ConfigError, path, ": faces must be [F, 3], got ",
                faces.sizes());
  auto v = vertices.detach().to(torch::kCPU, torch::kDouble).contiguous();
  auto f = faces.to(torch::kCPU, torch::kLong).contiguous();
  std::string text;
  text.reserve(static_cast<size_t>(v.size(0) * 40 + f.size(0) * 24));
  char buf[128];
  const double* pv = v.data_ptr<double>();
  for (int64_t i = 0; i < v.size(0); ++i) {
    std::snprintf(buf, sizeof(buf), "v %.6f %.6f %.6f\n", pv[3 * i], pv[3 * i + 1], pv[3 * i + 2]);
    text += buf;
  }
  const int64_t* pf = f.data_ptr<int64_t>();
  for (int64_t i = 0; i < f.size(0); ++i) {
    std::snprintf(buf, sizeof(buf), "f %lld %lld %lld\n", static_cast<long long>(pf[3 * i] + 1),
                  static_cast<long long>(pf[3 * i + 1] + 1), static_cast<long long>(pf[3 * i + 2] + 1));
    text += buf;
  }
  write_file_atomically(path, text);
}

}  // namespace smplcap::io
