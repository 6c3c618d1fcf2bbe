// SPDX-License-Identifier: BSD-3-Clause
// The capture result (io/capture_result.h): the one in-memory type, its HDF5 reader and writer.
#include "smplcap/io/capture_result.h"

#include <torch/types.h>

#include <algorithm>
#include <cstdlib>
#include <type_traits>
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
      {"detection_flags", &CaptureResult::detection_flags, {}},
      {"contacts", &CaptureResult::contacts, {2}},
  };
  return f;
}

// The integer per-frame fields: stored, read and converted as int64, never as floats.
bool is_integer_field(const std::string& name) {
  return name == "frame_index" || name == "detection_flags" || name == "contacts";
}

// The two parameter sets: theta and its split (cameras | poses | betas).
struct ParameterSet {
  at::Tensor CaptureResult::*theta, CaptureResult::*cameras, CaptureResult::*poses, CaptureResult::*betas;
  const char* suffix;
};
constexpr ParameterSet kParameterSets[2] = {
    {&CaptureResult::theta, &CaptureResult::cameras, &CaptureResult::poses, &CaptureResult::betas, ""},
    {&CaptureResult::theta_init, &CaptureResult::cameras_init, &CaptureResult::poses_init, &CaptureResult::betas_init,
     "_init"},
};

// The SMPL parameters (theta, cameras, poses, betas and their _init) must be finite: a NaN or an
// infinity in one frame otherwise reaches the BVH export, the fused result or the overlay unnamed.
bool is_parameter(const std::string& name) {
  for (const char* p : {"theta", "cameras", "poses", "betas"})
    if (name == p || name == std::string(p) + "_init") return true;
  return false;
}

// FormatError naming the file, the dataset and the first frame (row) of `t` [N, ...] that holds a
// non-finite value.
void check_finite(const at::Tensor& t, const std::string& path, const std::string& name) {
  if (t.numel() == 0) return;
  const at::Tensor rows = t.reshape({t.size(0), -1});
  const at::Tensor bad = torch::isfinite(rows).logical_not();
  if (!bad.any().item<bool>()) return;
  const at::Tensor first = bad.nonzero()[0];  // row-major order: the first bad frame, then column
  const int64_t row = first[0].item<int64_t>(), col = first[1].item<int64_t>();
  throw FormatError(str(path, ": dataset '", name, "' holds a non-finite value (", rows[row][col].item<double>(),
                        ") at frame ", row, ", column ", col, " (", bad.any(1).sum().item<int64_t>(), " of ",
                        t.size(0), " frames); expected finite SMPL parameters"));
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

// A metadata value of `f`: the root attribute `name`, else the scalar dataset meta/<name>.
// False when neither exists; FormatError naming the file and the entry for the wrong type.
template <typename T>
bool read_meta(const H5File& f, const std::string& name, T& out) {
  constexpr bool text = std::is_same_v<T, std::string>;
  if (f.has_attribute("/", name)) {
    H5Attribute a = f.read_attribute("/", name);
    if constexpr (text) {
      if (auto* s = std::get_if<std::string>(&a)) return out = *s, true;
    } else {
      if (auto* d = std::get_if<double>(&a)) return out = static_cast<T>(*d), true;
      if (auto* i = std::get_if<int64_t>(&a)) return out = static_cast<T>(*i), true;
    }
    throw FormatError(str(f.path(), ": attribute '", name, "' must be ", text ? "a string" : "a number"));
  }
  const std::string ds = "meta/" + name;
  if (!f.has(ds)) return false;
  if constexpr (text) {
    SMPLCAP_CHECK(f.is_string(ds), FormatError, f.path(), ": dataset '", ds, "' must hold one string");
    auto v = f.read_strings(ds);
    SMPLCAP_CHECK(v.size() == 1, FormatError, f.path(), ": dataset '", ds, "' must hold one string, has ", v.size());
    out = v[0];
  } else {
    SMPLCAP_CHECK(!f.is_string(ds), FormatError, f.path(), ": dataset '", ds, "' must be a number");
    at::Tensor t = f.read(ds);
    SMPLCAP_CHECK(t.numel() == 1, FormatError, f.path(), ": dataset '", ds, "' must be a scalar, has shape ",
                  t.sizes());
    out = static_cast<T>(t.to(torch::kDouble).item<double>());
  }
  return true;
}

}  // namespace

int64_t CaptureResult::num_frames() const {
  for (const at::Tensor* t : {&theta, &poses, &theta_init, &poses_init})
    if (t->defined() && t->dim() >= 1) return t->size(0);
  return 0;
}

double CaptureResult::frame_rate() const { return std::isfinite(fps) && fps > 0 ? fps : kDefaultFps; }

CaptureResult& CaptureResult::derive_parameters() {
  const int64_t n = num_frames();
  for (const auto& p : kParameterSets) {
    at::Tensor &th = this->*p.theta, &cam = this->*p.cameras, &pose = this->*p.poses, &beta = this->*p.betas;
    if (beta.defined() && beta.dim() == 2 && beta.size(0) == 1 && n > 1) beta = beta.expand({n, beta.size(1)}).contiguous();
    const bool split = cam.defined() && pose.defined() && beta.defined();
    if (!th.defined() && split && cam.dim() == 2 && pose.dim() == 2 && beta.dim() == 2 && cam.size(0) == pose.size(0) &&
        beta.size(0) == pose.size(0)) {
      auto dt = at::promote_types(at::promote_types(cam.scalar_type(), pose.scalar_type()), beta.scalar_type());
      th = torch::cat({cam.to(dt), pose.to(dt), beta.to(dt)}, 1);
    } else if (th.defined() && th.dim() == 2 && th.size(1) == 85) {
      if (!cam.defined()) cam = th.narrow(1, 0, 3).contiguous();
      if (!pose.defined()) pose = th.narrow(1, 3, 72).contiguous();
      if (!beta.defined()) beta = th.narrow(1, 75, 10).contiguous();
    }
  }
  return *this;
}

void CaptureResult::validate(const std::string& what) const {
  SMPLCAP_CHECK(theta.defined() || (cameras.defined() && poses.defined() && betas.defined()), ConfigError, what,
                ": a capture result needs 'theta' [N, 85] or all of 'cameras' [N, 3], 'poses' [N, 72] and "
                "'betas' [N, 10]");
  const int64_t n = num_frames();
  SMPLCAP_CHECK(n >= 1, ConfigError, what, ": a capture result needs at least one frame");
  for (const auto& f : fields()) {
    const at::Tensor& t = this->*(f.member);
    if (!t.defined()) continue;
    SMPLCAP_CHECK(shape_ok(t, f.tail) && t.size(0) == n, ConfigError, what, ": '", f.name, "' must be ",
                  shape_text(f.tail), " with N = ", n, ", got ", t.sizes());
  }
  for (const auto& p : kParameterSets) {
    const at::Tensor &th = this->*p.theta, &cam = this->*p.cameras, &pose = this->*p.poses, &beta = this->*p.betas;
    if (!th.defined()) continue;
    const std::pair<const at::Tensor*, std::pair<int64_t, const char*>> parts[3] = {
        {&cam, {0, "cameras"}}, {&pose, {3, "poses"}}, {&beta, {75, "betas"}}};
    for (const auto& [t, part] : parts) {
      if (!t->defined()) continue;
      const at::Tensor a = th.narrow(1, part.first, t->size(1)).to(torch::kDouble);
      SMPLCAP_CHECK(torch::allclose(a, t->to(torch::kDouble), 1e-4, 1e-5, /*equal_nan=*/true), ConfigError, what, ": '",
                    part.second, p.suffix, "' differs from its columns of 'theta", p.suffix, "' (", part.first, "..",
                    part.first + t->size(1) - 1, ")");
    }
  }
  SMPLCAP_CHECK(std::isfinite(fps) && fps >= 0, ConfigError, what, ": 'fps' must be finite and >= 0 (0 = unknown), got ",
                fps);
  SMPLCAP_CHECK(projection == "paper" || projection == "hmr", ConfigError, what,
                ": 'projection' must be \"paper\" (Eq. 3) or \"hmr\", got \"", projection, "\"");
}

CaptureResult CaptureResult::to(at::ScalarType dtype) const {
  CaptureResult r = *this;
  for (const auto& f : fields()) {
    at::Tensor& t = r.*(f.member);
    if (!t.defined()) continue;
    const std::string name = f.name;
    if (is_integer_field(name)) t = t.to(torch::kCPU, torch::kLong);
    else if (name == "crop_to_image") t = t.to(torch::kCPU, torch::kDouble);
    else t = t.to(torch::kCPU, dtype);
  }
  for (auto& [k, t] : r.loss)
    if (t.defined()) t = t.to(torch::kCPU, dtype);
  r.derive_parameters();
  if (!r.frame_index.defined()) r.frame_index = torch::arange(r.num_frames(), torch::kLong);
  return r;
}

CaptureResult CaptureResult::slice_frames(int64_t start, int64_t count) const {
  const int64_t n = num_frames();
  SMPLCAP_CHECK(start >= 0 && count >= 0 && start + count <= n, ConfigError, "capture result",
                source.empty() ? std::string() : " " + source, ": frames [", start, ", ", start + count,
                ") out of range for ", n, " frames");
  CaptureResult r = *this;
  for (const auto& f : fields()) {
    at::Tensor& t = r.*(f.member);
    if (t.defined()) t = t.narrow(0, start, count).clone();
  }
  return r;
}

CaptureResult CaptureResult::select_frames(const at::Tensor& rows) const {
  const int64_t n = num_frames();
  const std::string what = smplcap::str("capture result", source.empty() ? std::string() : " " + source);
  SMPLCAP_CHECK(rows.defined() && rows.dim() == 1 && !at::isFloatingType(rows.scalar_type()), ConfigError, what,
                ": select_frames expects an integer [M] tensor of rows");
  at::Tensor idx = rows.to(torch::kCPU, torch::kLong);
  SMPLCAP_CHECK(idx.numel() == 0 || (idx.min().item<int64_t>() >= 0 && idx.max().item<int64_t>() < n), ConfigError, what,
                ": select_frames rows out of range for ", n, " frames");
  CaptureResult r = *this;
  if (!r.frame_index.defined()) r.frame_index = torch::arange(n, torch::kLong);
  for (const auto& f : fields()) {
    at::Tensor& t = r.*(f.member);
    if (t.defined()) t = t.index_select(0, idx.to(t.device()));
  }
  return r;
}

void write_capture_result(const std::string& path, const CaptureResult& in) {
  CaptureResult r = in;
  r.derive_parameters();
  r.validate(path);
  const int64_t n = r.num_frames();
  H5File::create_atomic(path, [&](H5File& h) {
    for (const auto& f : fields()) {
      const at::Tensor& t = r.*(f.member);
      const std::string name = f.name;
      if (name == "frame_index")
        h.write(f.name, t.defined() ? t.detach().to(torch::kCPU, torch::kLong).contiguous() : torch::arange(n, torch::kLong));
      else if (t.defined() && is_integer_field(name))
        h.write(f.name, t.detach().to(torch::kCPU, torch::kLong).contiguous());
      else if (t.defined())
        h.write(f.name, t.detach().to(torch::kCPU, name == "crop_to_image" ? torch::kDouble : torch::kFloat).contiguous());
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
    h.write_attribute("/", "model_hash", r.model_hash);
    const CaptureReport& q = r.report;
    h.write_attribute("/", "report_frames_declared", q.frames_declared);
    h.write_attribute("/", "report_frames_missing", q.frames_missing);
    h.write_attribute("/", "report_first_missing_frame", q.first_missing_frame);
    h.write_attribute("/", "report_confidence_median", q.confidence_median);
    h.write_attribute("/", "report_confidence_max", q.confidence_max);
    h.write_attribute("/", "report_weak_frames", q.weak_frames);
    h.write_attribute("/", "report_root_speed_max", q.root_speed_max);
    h.write_attribute("/", "report_fast_root_steps", q.fast_root_steps);
    h.write_attribute("/", "report_detections_flagged", q.detections_flagged);
    h.write_attribute("/", "report_jitter", q.jitter);
    h.write_attribute("/", "report_foot_sliding_mm", q.foot_sliding_mm);
    h.write_attribute("/", "report_below_floor_fraction", q.below_floor_fraction);
    h.write_attribute("/", "report_floor_tilt_deg", q.floor_tilt_deg);
    h.write_attribute("/", "report_contact_frames", q.contact_frames);
    std::string warnings;
    for (const auto& w : q.warnings) warnings += (warnings.empty() ? "" : "\n") + w;
    h.write_attribute("/", "report_warnings", warnings);
    if (!q.stage_seconds.empty() || q.total_seconds > 0) {
      std::string stages;
      for (const auto& [name, sec] : q.stage_seconds) stages += smplcap::str(stages.empty() ? "" : "\n", name, "=", sec);
      h.write_attribute("/", "report_stage_seconds", stages);
      h.write_attribute("/", "report_total_seconds", q.total_seconds);
    }
    h.write_attribute("/", "keypoints_source", r.keypoints_source);
    h.write_attribute("/", "smplcap_version", r.smplcap_version.empty() ? std::string(version()) : r.smplcap_version);
  });
}

CaptureResult read_capture_result(const std::string& path) {
  H5File h(path);
  CaptureResult r;
  r.source = path;
  for (const auto& f : fields()) {
    if (!h.has(f.name)) continue;
    const std::string name = f.name;
    auto t = h.read(f.name).to(is_integer_field(name) ? torch::kLong : torch::kDouble);
    // betas may hold one row for the whole sequence (derive_parameters expands it).
    const bool one_row = (name == "betas" || name == "betas_init") && t.dim() == 2 && t.size(0) == 1;
    SMPLCAP_CHECK(shape_ok(t, f.tail) || one_row, FormatError, path, ": dataset '", f.name, "' must be ",
                  shape_text(f.tail), ", has ", t.sizes());
    if (is_parameter(name)) check_finite(t, path, name);
    r.*(f.member) = t;
  }
  SMPLCAP_CHECK(h.has("theta") || (h.has("poses") && h.has("betas") && h.has("cameras")), FormatError, path,
                ": a capture result needs the dataset 'theta' [N, 85] or all of 'poses' [N, 72], 'betas' [N, 10] and "
                "'cameras' [N, 3]");
  if (h.has("loss") && h.is_group("loss"))
    for (const auto& k : h.keys("loss")) r.loss[k] = h.read("loss/" + k).to(torch::kDouble);
  read_meta(h, "fps", r.fps);
  read_meta(h, "image_width", r.image_width);
  read_meta(h, "image_height", r.image_height);
  read_meta(h, "height", r.height);
  read_meta(h, "tpose_frame", r.tpose_frame);
  read_meta(h, "projection", r.projection);
  if (r.projection.empty()) r.projection = "paper";
  read_meta(h, "model", r.model);
  read_meta(h, "model_hash", r.model_hash);
  {
    CaptureReport& q = r.report;
    read_meta(h, "report_frames_declared", q.frames_declared);
    read_meta(h, "report_frames_missing", q.frames_missing);
    read_meta(h, "report_first_missing_frame", q.first_missing_frame);
    read_meta(h, "report_confidence_median", q.confidence_median);
    read_meta(h, "report_confidence_max", q.confidence_max);
    read_meta(h, "report_weak_frames", q.weak_frames);
    read_meta(h, "report_root_speed_max", q.root_speed_max);
    read_meta(h, "report_fast_root_steps", q.fast_root_steps);
    read_meta(h, "report_detections_flagged", q.detections_flagged);
    read_meta(h, "report_jitter", q.jitter);
    read_meta(h, "report_foot_sliding_mm", q.foot_sliding_mm);
    read_meta(h, "report_below_floor_fraction", q.below_floor_fraction);
    read_meta(h, "report_floor_tilt_deg", q.floor_tilt_deg);
    read_meta(h, "report_contact_frames", q.contact_frames);
    std::string warnings;
    read_meta(h, "report_warnings", warnings);
    for (size_t a = 0; !warnings.empty() && a <= warnings.size();) {
      const size_t b = std::min(warnings.find('\n', a), warnings.size());
      q.warnings.push_back(warnings.substr(a, b - a));
      a = b + 1;
    }
    std::string stages;
    read_meta(h, "report_stage_seconds", stages);
    for (size_t a = 0; !stages.empty() && a <= stages.size();) {
      const size_t b = std::min(stages.find('\n', a), stages.size());
      const std::string line = stages.substr(a, b - a);
      const size_t eq = line.rfind('=');
      SMPLCAP_CHECK(eq != std::string::npos, FormatError, path, ": attribute report_stage_seconds: line '", line,
                    "' is not name=seconds");
      q.stage_seconds.emplace_back(line.substr(0, eq), std::strtod(line.c_str() + eq + 1, nullptr));
      a = b + 1;
    }
    read_meta(h, "report_total_seconds", q.total_seconds);
  }
  read_meta(h, "keypoints_source", r.keypoints_source);
  read_meta(h, "smplcap_version", r.smplcap_version);
  r.derive_parameters();
  try {
    r.validate(path);
  } catch (const ConfigError& e) {
    throw FormatError(e.what());
  }
  if (!r.frame_index.defined()) r.frame_index = torch::arange(r.num_frames(), torch::kLong);
  return r;
}

}  // namespace smplcap::io
