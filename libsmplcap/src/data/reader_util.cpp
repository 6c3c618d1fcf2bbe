// SPDX-License-Identifier: BSD-3-Clause
#include "reader_util.h"

#include <torch/types.h>

#include <filesystem>

#include "smplcap/core/error.h"
#include "smplcap/core/log.h"

namespace fs = std::filesystem;

namespace smplcap::data::detail {

std::string resolve_file(const std::string& path, const std::vector<std::string>& candidates, const char* what) {
  if (fs::is_regular_file(path)) return path;
  SMPLCAP_CHECK(fs::exists(path), IoError, what, ": no such file or folder: ", path);
  std::string tried;
  for (const auto& c : candidates) {
    fs::path p = fs::path(path) / c;
    if (fs::is_regular_file(p)) return p.string();
    tried += " " + c;
  }
  throw IoError(str(what, ": none of", tried, " found in ", path));
}

Annotations finish(Annotations ann, const ReaderOptions& options) {
  const int64_t n = ann.size();
  if (!ann.has_2d.defined()) ann.has_2d = torch::ones({n}, torch::kBool);
  if (!options.image_root().empty()) ann.image_root = options.image_root();
  ann.validate();
  // Box from labelled keypoints where the file gave no centre/scale.
  {
    auto kp = ann.keypoints2d.accessor<float, 3>();
    auto c = ann.center.accessor<float, 2>();
    auto s = ann.scale.accessor<float, 1>();
    for (int64_t i = 0; i < n; ++i) {
      if (s[i] > 0) continue;
      float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
      for (int k = 0; k < kp.size(1); ++k) {
        if (kp[i][k][2] <= 0) continue;
        x0 = std::min(x0, kp[i][k][0]), x1 = std::max(x1, kp[i][k][0]);
        y0 = std::min(y0, kp[i][k][1]), y1 = std::max(y1, kp[i][k][1]);
      }
      if (x1 < x0) continue;
      c[i][0] = 0.5f * (x0 + x1), c[i][1] = 0.5f * (y0 + y1);
      s[i] = 1.2f * std::max(x1 - x0, y1 - y0) / 200.f;
    }
  }
  std::vector<int64_t> keep;
  keep.reserve(static_cast<size_t>(n));
  at::Tensor finite = torch::isfinite(ann.keypoints2d).flatten(1).all(1) & torch::isfinite(ann.keypoints3d).flatten(1).all(1) &
                      torch::isfinite(ann.pose).all(1) & torch::isfinite(ann.betas).all(1);
  auto fin = finite.accessor<bool, 1>();
  for (int64_t i = 0; i < n; ++i) {
    if (!fin[i]) {
      SMPLCAP_CHECK(options.skip_bad(), FormatError, ann.source, ": sample ", i, " (", ann.image_paths[i],
                    ") has non-finite labels");
      continue;
    }
    if (options.check_images()) {
      std::string img = ann.image_path(i);
      if (!fs::is_regular_file(img)) {
        SMPLCAP_CHECK(options.skip_bad(), IoError, ann.source, ": sample ", i, ": image not found: ", img);
        continue;
      }
    }
    keep.push_back(i);
  }
  if (static_cast<int64_t>(keep.size()) == n) return ann;
  int64_t dropped = n - static_cast<int64_t>(keep.size());
  Annotations out = ann.select(torch::tensor(keep, torch::kLong));
  out.skipped += dropped;
  log_warning(ann.source, ": skipped ", dropped, " of ", n, " samples (bad labels or missing images)");
  return out;
}

}  // namespace smplcap::data::detail
