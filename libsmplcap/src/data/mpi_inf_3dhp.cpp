// SPDX-License-Identifier: BSD-3-Clause
// MPI-INF-3DHP training `annot.mat` (FORMATS.md §5): per camera cells of (N, 56) 2D and (N, 84)
// 3D values (28 joints, mm), read through io/mat.h (libmatio); intrinsics from `camera.calibration`.
#include <torch/types.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "reader_util.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/readers.h"
#include "smplcap/io/mat.h"

namespace fs = std::filesystem;

namespace smplcap::data {

namespace {
// An (N, C) real matrix as a float64 [N, C] tensor (MATLAB stores it column-major).
at::Tensor mat_matrix(const io::MatValue& v, const std::string& file, const std::string& what) {
  SMPLCAP_CHECK(v.is_numeric() && v.dims().size() == 2, FormatError, file, ": ", what, " is not a real matrix");
  return v.array().t().contiguous();  // array() is [C, N]
}

bool parse_number(const std::string& token, double* v) {
  const char* b = token.data() + (!token.empty() && token[0] == '+');
  const char* e = token.data() + token.size();
  auto [p, ec] = std::from_chars(b, e, *v);
  return b != e && ec == std::errc() && p == e;
}
}  // namespace

std::vector<CameraCalibration> read_mpi_inf_3dhp_calibration(const std::string& path) {
  std::istringstream in(read_file(path));
  std::vector<CameraCalibration> cams;
  std::vector<int> first_line;  // line of each camera's `name`, for messages
  std::vector<std::array<bool, 2>> seen;  // intrinsic, extrinsic
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    std::vector<std::string> tok;
    for (std::string t; ls >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    const std::string& key = tok[0];
    if (key == "name") {
      cams.emplace_back();
      cams.back().name = tok.size() > 1 ? tok[1] : std::to_string(cams.size() - 1);
      first_line.push_back(lineno);
      seen.push_back({false, false});
      continue;
    }
    if (cams.empty()) continue;  // the header line ("Skeletool Camera Calibration File V1.0")
    auto numbers = [&](size_t n) {
      SMPLCAP_CHECK(tok.size() == n + 1, FormatError, path, ":", lineno, ": '", key, "' of camera ", cams.back().name,
                    " has ", tok.size() - 1, " values, expected ", n);
      std::vector<double> v(n);
      for (size_t i = 0; i < n; ++i)
        SMPLCAP_CHECK(parse_number(tok[i + 1], &v[i]), FormatError, path, ":", lineno, ": '", key, "' of camera ",
                      cams.back().name, ": value ", i, " is not a number: '", tok[i + 1], "'");
      return v;
    };
    if (key == "intrinsic" || key == "extrinsic") {
      std::vector<double> v = numbers(16);
      auto& dst = key == "intrinsic" ? cams.back().intrinsic : cams.back().extrinsic;
      std::copy(v.begin(), v.end(), dst.begin());
      seen.back()[key == "intrinsic" ? 0 : 1] = true;
    } else if (key == "size") {
      std::vector<double> v = numbers(2);
      cams.back().width = static_cast<int>(v[0]);
      cams.back().height = static_cast<int>(v[1]);
    }
  }
  SMPLCAP_CHECK(!cams.empty(), FormatError, path, ": no camera ('name <id>' line) in the calibration file");
  for (size_t c = 0; c < cams.size(); ++c) {
    SMPLCAP_CHECK(seen[c][0], FormatError, path, ":", first_line[c], ": camera ", cams[c].name,
                  " has no 'intrinsic' line");
    SMPLCAP_CHECK(seen[c][1], FormatError, path, ":", first_line[c], ": camera ", cams[c].name,
                  " has no 'extrinsic' line");
  }
  return cams;
}

Annotations read_mpi_inf_3dhp(const std::string& path, const ReaderOptions& options, int frame_step,
                              bool require_calibration) {
  const std::string file = detail::resolve_file(path, {"annot.mat"}, "MPI-INF-3DHP");
  SMPLCAP_CHECK(frame_step >= 1, ConfigError, "frame_step must be >= 1, got ", frame_step);
  const io::MatVariable v2 = io::read_mat_variable(file, "annot2"), v3 = io::read_mat_variable(file, "annot3");
  const io::MatValue a2 = v2.value(), a3 = v3.value();
  SMPLCAP_CHECK(a2.is_cell(), FormatError, file, ": 'annot2' is not a cell array");
  SMPLCAP_CHECK(a3.is_cell(), FormatError, file, ": 'annot3' is not a cell array");
  const int ncam = static_cast<int>(a2.numel());
  std::vector<at::Tensor> kp2, kp3;
  std::vector<std::string> names;
  const fs::path root = fs::path(file).parent_path();
  // Camera c of annot.mat ↔ the calibration block named c, else the c-th block.
  const fs::path calib_file = root / "camera.calibration";
  std::vector<std::array<double, 4>> intrinsics(static_cast<size_t>(ncam), {0, 0, 0, 0});
  if (fs::exists(calib_file)) {
    const std::vector<CameraCalibration> calib = read_mpi_inf_3dhp_calibration(calib_file.string());
    for (int cam = 0; cam < ncam; ++cam) {
      const CameraCalibration* c = nullptr;
      for (const auto& k : calib)
        if (k.name == std::to_string(cam)) c = &k;
      if (!c && cam < static_cast<int>(calib.size())) c = &calib[static_cast<size_t>(cam)];
      SMPLCAP_CHECK(c, FormatError, calib_file.string(), ": no calibration for camera ", cam, " (", file, " has ", ncam,
                    " cameras, the calibration ", calib.size(), ")");
      intrinsics[static_cast<size_t>(cam)] = {c->fx(), c->fy(), c->cx(), c->cy()};
    }
  } else {
    SMPLCAP_CHECK(!require_calibration, IoError, "MPI-INF-3DHP: camera calibration not found: ", calib_file.string(),
                  " (needed for the intrinsics of ", file, ")");
  }
  std::vector<int> sample_camera;
  for (int cam = 0; cam < ncam; ++cam) {
    at::Tensor p2 = mat_matrix(a2.cell(cam), file, str("annot2{", cam + 1, "}"));
    at::Tensor p3 = mat_matrix(a3.cell(cam), file, str("annot3{", cam + 1, "}"));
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
      sample_camera.push_back(cam);
    }
  }
  const int64_t n = static_cast<int64_t>(names.size());
  Annotations ann = Annotations::zeros(n);
  ann.dataset = "mpi_inf_3dhp";
  ann.source = file;
  ann.image_root = root.string();
  ann.image_paths = names;
  if (n > 0) {
    ann.keypoints2d = body::map_joints(torch::cat(kp2).to(torch::kFloat), body::joint_map("3dhp28"));
    ann.keypoints3d = body::map_joints(torch::cat(kp3).to(torch::kFloat), body::joint_map("3dhp28"));
  }
  {
    auto K = ann.intrinsics.accessor<float, 2>();
    for (int64_t i = 0; i < n; ++i) {
      const auto& row = intrinsics[static_cast<size_t>(sample_camera[static_cast<size_t>(i)])];
      for (int k = 0; k < 4; ++k) K[i][k] = static_cast<float>(row[static_cast<size_t>(k)]);
    }
  }
  ann.has_2d.fill_(true);
  ann.has_3d.fill_(true);
  return detail::finish(std::move(ann), options);
}

}  // namespace smplcap::data
