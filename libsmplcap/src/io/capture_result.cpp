// SPDX-License-Identifier: BSD-3-Clause
// The capture result file (docs/video.md): HDF5 datasets with the names of INTERFACES.md.
#include "smplcap/io/capture_result.h"

#include <torch/torch.h>

#include <utility>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/core/version.h"
#include "smplcap/io/hdf5.h"

namespace smplcap::io {

namespace {

struct Field {
  const char* name;
  at::Tensor CaptureResult::*member;
  std::vector<int64_t> tail;  // trailing shape after N
};

const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      {"theta", &CaptureResult::theta, {85}},
      {"theta_init", &CaptureResult::theta_init, {85}},
      {"poses", &CaptureResult::poses, {72}},
      {"poses_init", &CaptureResult::poses_init, {72}},
      {"betas", &CaptureResult::betas, {10}},
      {"betas_init", &CaptureResult::betas_init, {10}},
      {"cameras", &CaptureResult::cameras, {3}},
      {"cameras_init", &CaptureResult::cameras_init, {3}},
      {"joints", &CaptureResult::joints, {24, 3}},
      {"joints_init", &CaptureResult::joints_init, {24, 3}},
      {"keypoints", &CaptureResult::keypoints, {19, 3}},
      {"keypoints_init", &CaptureResult::keypoints_init, {19, 3}},
      {"keypoints_2d", &CaptureResult::keypoints_2d, {19, 2}},
      {"keypoints_2d_init", &CaptureResult::keypoints_2d_init, {19, 2}},
      {"detections", &CaptureResult::detections, {19, 3}},
      {"crop_to_image", &CaptureResult::crop_to_image, {2, 3}},
      {"frame_index", &CaptureResult::frame_index, {}},
  };
  return f;
}

at::ScalarType dtype_of(const std::string& name) {
  if (name == "crop_to_image") return torch::kDouble;
  if (name == "frame_index") return torch::kLong;
  return torch::kFloat;
}

bool shape_ok(const at::Tensor& t, const std::vector<int64_t>& tail) {
  if (t.dim() != int64_t(tail.size()) + 1) return false;
  for (size_t i = 0; i < tail.size(); ++i)
    if (t.size(int64_t(i) + 1) != tail[i]) return false;
  return true;
}

std::string shape_text(const std::vector<int64_t>& tail) {
  std::string s = "[N";
  for (auto v : tail) s += ", " + std::to_string(v);
  return s + "]";
}


}  // namespace

int64_t CaptureResult::num_frames() const {
  if (theta.defined()) return theta.size(0);
  if (theta_init.defined()) return theta_init.size(0);
  return 0;
}

void write_capture_result(const std::string& path, const CaptureResult& r) {
  const int64_t N = r.num_frames();
  SMPLCAP_CHECK(N > 0, ConfigError, path, ": a capture result needs theta or theta_init [N, 85]");
  for (const auto& f : fields()) {
    const at::Tensor& t = r.*(f.member);
    if (!t.defined()) continue;
    SMPLCAP_CHECK(shape_ok(t, f.tail) && t.size(0) == N, ConfigError, path, ": '", f.name, "' must be ",
                  shape_text(f.tail), " with N = ", N, ", got ", t.sizes());
  }
  H5File::create_atomic(path, [&](H5File& h) {
    for (const auto& f : fields()) {
      const at::Tensor& t = r.*(f.member);
      if (t.defined()) h.write(f.name, t.detach().to(torch::kCPU, dtype_of(f.name)).contiguous());
    }
    for (const auto& [name, t] : r.loss)
      if (t.defined()) h.write("loss/" + name, t.detach().to(torch::kCPU, torch::kFloat).contiguous());
    h.write_attribute("/", "fps", r.fps);
    h.write_attribute("/", "image_width", r.image_width);
    h.write_attribute("/", "image_height", r.image_height);
    h.write_attribute("/", "height", r.height);
    h.write_attribute("/", "tpose_frame", r.tpose_frame);
    h.write_attribute("/", "projection", r.projection);
    h.write_attribute("/", "model", r.model);
    h.write_attribute("/", "smplcap_version", r.smplcap_version.empty() ? std::string(version()) : r.smplcap_version);
  });
}

CaptureResult read_capture_result(const std::string& path) {
  H5File h(path);
  CaptureResult r;
  for (const auto& f : fields()) {
    if (!h.has(f.name)) continue;
    auto t = h.read(f.name).to(dtype_of(f.name));
    SMPLCAP_CHECK(shape_ok(t, f.tail), FormatError, path, ": dataset '", f.name, "' must be ", shape_text(f.tail),
                  ", has ", t.sizes());
    r.*(f.member) = t;
  }
  SMPLCAP_CHECK(r.num_frames() > 0, FormatError, path, ": no 'theta' or 'theta_init' dataset [N, 85]");
  const int64_t N = r.num_frames();
  for (const auto& f : fields()) {
    const at::Tensor& t = r.*(f.member);
    SMPLCAP_CHECK(!t.defined() || t.size(0) == N, FormatError, path, ": dataset '", f.name, "' has ", t.size(0),
                  " frames, 'theta' has ", N);
  }
  if (h.has("loss") && h.is_group("loss"))
    for (const auto& k : h.keys("loss")) r.loss[k] = h.read("loss/" + k).to(torch::kFloat);
  auto num = [&](const char* name, double fallback) -> double {
    if (!h.has_attribute("/", name)) return fallback;
    auto a = h.read_attribute("/", name);
    if (auto* d = std::get_if<double>(&a)) return *d;
    if (auto* i = std::get_if<int64_t>(&a)) return double(*i);
    throw FormatError(str(path, ": attribute '", name, "' must be a number"));
  };
  auto text = [&](const char* name) -> std::string {
    if (!h.has_attribute("/", name)) return "";
    auto a = h.read_attribute("/", name);
    if (auto* s = std::get_if<std::string>(&a)) return *s;
    throw FormatError(str(path, ": attribute '", name, "' must be a string"));
  };
  r.fps = num("fps", 0.0);
  r.image_width = int64_t(num("image_width", 0));
  r.image_height = int64_t(num("image_height", 0));
  r.height = num("height", std::numeric_limits<double>::quiet_NaN());
  r.tpose_frame = int64_t(num("tpose_frame", -1));
  r.projection = text("projection");
  if (r.projection.empty()) r.projection = "eq3";
  r.model = text("model");
  r.smplcap_version = text("smplcap_version");
  return r;
}

at::Tensor crop_to_image_points(const at::Tensor& points, const at::Tensor& A) {
  SMPLCAP_CHECK(points.dim() == 3 && points.size(-1) == 2 && A.dim() == 3 && A.size(0) == points.size(0) &&
                    A.size(1) == 2 && A.size(2) == 3,
                ConfigError, "crop_to_image_points: points [N, P, 2] and transforms [N, 2, 3], got ", points.sizes(),
                " and ", A.sizes());
  auto Ad = A.to(torch::kDouble);
  auto p = points.to(torch::kDouble);
  auto out = torch::matmul(p, Ad.narrow(2, 0, 2).transpose(1, 2)) + Ad.select(2, 2).unsqueeze(1);
  return out.to(points.scalar_type());
}

at::Tensor image_to_crop_points(const at::Tensor& points, const at::Tensor& A) {
  SMPLCAP_CHECK(points.dim() == 3 && points.size(-1) == 2 && A.dim() == 3 && A.size(0) == points.size(0) &&
                    A.size(1) == 2 && A.size(2) == 3,
                ConfigError, "image_to_crop_points: points [N, P, 2] and transforms [N, 2, 3], got ", points.sizes(),
                " and ", A.sizes());
  auto Ad = A.to(torch::kDouble);
  auto M = Ad.narrow(2, 0, 2);
  auto p = points.to(torch::kDouble) - Ad.select(2, 2).unsqueeze(1);
  auto out = torch::matmul(p, torch::inverse(M).transpose(1, 2));
  return out.to(points.scalar_type());
}

}  // namespace smplcap::io
