// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/mocap/compare.h"

#include <nlohmann/json.hpp>
#include <torch/types.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/body/bvh_keypoints.h"
#include "smplcap/eval/metrics.h"
#include "smplcap/geometry/procrustes.h"
#include "smplcap/io/image.h"
#include "smplcap/render/overlay.h"
#include "smplcap/render/plot.h"

namespace smplcap::mocap {

namespace {
int lsp_index(const std::string& joint) {
  const auto& names = body::keypoint_names();
  for (int k = 0; k < body::kNumLsp; ++k)
    if (names[static_cast<size_t>(k)] == joint) return k;
  std::string all;
  for (int k = 0; k < body::kNumLsp; ++k) all += (k ? ", " : "") + names[static_cast<size_t>(k)];
  throw ConfigError(smplcap::str("compare: unknown joint \"", joint, "\" (expected one of ", all, ")"));
}

// Linear interpolation of rows of `v` [M, D] sampled at increasing times `t` [M] at `q` [Q];
// `valid` [Q] marks queries inside [t0, t_{M-1}].
at::Tensor interp(const at::Tensor& t, const at::Tensor& v, const at::Tensor& q, at::Tensor* valid) {
  const int64_t M = t.size(0), Q = q.size(0), D = v.size(1);
  at::Tensor out = torch::zeros({Q, D}, torch::kDouble), ok = torch::zeros({Q}, torch::kBool);
  auto ta = t.accessor<double, 1>();
  auto qa = q.accessor<double, 1>();
  auto va = v.accessor<double, 2>();
  auto oa = out.accessor<double, 2>();
  auto ka = ok.accessor<bool, 1>();
  int64_t j = 0;
  const double eps = 1e-9;
  for (int64_t i = 0; i < Q; ++i) {
    const double x = qa[i];
    if (M < 2 || x < ta[0] - eps || x > ta[M - 1] + eps) continue;
    while (j > 0 && ta[j] > x) --j;
    while (j + 2 < M && ta[j + 1] <= x) ++j;
    const double w = std::clamp((x - ta[j]) / (ta[j + 1] - ta[j]), 0.0, 1.0);
    for (int64_t d = 0; d < D; ++d) oa[i][d] = (1 - w) * va[j][d] + w * va[j + 1][d];
    ka[i] = true;
  }
  if (valid) *valid = ok;
  return out;
}

double pearson(const at::Tensor& a, const at::Tensor& b) {
  at::Tensor x = a - a.mean(), y = b - b.mean();
  const double den = std::sqrt((x * x).sum().item<double>() * (y * y).sum().item<double>());
  return den > 0 ? (x * y).sum().item<double>() / den : 0.0;
}

at::Tensor measure(const std::string& name, const at::Tensor& lsp, const std::string& joint, double floor) {
  if (name == "height") return joint_height_cm(lsp, joint, floor);
  if (name == "knee_angle") return knee_angle_deg(lsp, true);
  throw ConfigError(smplcap::str("compare: unknown measure \"", name, "\" (expected height or knee_angle)"));
}

}  // namespace

double lowest_ankle(const at::Tensor& lsp) {
  return torch::minimum(lsp.select(1, body::keypoint::kRightAnkle).select(1, 1),
                        lsp.select(1, body::keypoint::kLeftAnkle).select(1, 1))
      .min()
      .item<double>();
}

at::Tensor joint_height_cm(const at::Tensor& lsp, const std::string& joint, double floor_m) {
  return (lsp.select(1, lsp_index(joint)).select(1, 1).to(torch::kDouble) - floor_m) * 100.0;
}

at::Tensor knee_angle_deg(const at::Tensor& lsp, bool right) {
  namespace kp = body::keypoint;
  const int hip = right ? kp::kRightHip : kp::kLeftHip, knee = right ? kp::kRightKnee : kp::kLeftKnee,
            ankle = right ? kp::kRightAnkle : kp::kLeftAnkle;
  // The flexion: 0 for a straight leg.
  return 180.0 - eval::interior_angle_deg(lsp.select(1, hip), lsp.select(1, knee), lsp.select(1, ankle));
}

std::pair<double, double> estimate_time_offset(const at::Tensor& t_ours, const at::Tensor& ours, const at::Tensor& t_ref,
                                               const at::Tensor& reference, double max_offset) {
  const int64_t N = t_ours.size(0);
  SMPLCAP_CHECK(N >= 3 && t_ref.size(0) >= 3, ConfigError, "compare: too few frames to find the time offset");
  const double dt = (t_ours[N - 1].item<double>() - t_ours[0].item<double>()) / static_cast<double>(N - 1);
  SMPLCAP_CHECK(dt > 0, ConfigError, "compare: our frame times do not increase");
  const int64_t L = static_cast<int64_t>(std::floor(max_offset / dt));
  const int64_t min_overlap = std::max<int64_t>(8, N / 3);
  at::Tensor o = ours.to(torch::kDouble), tr = t_ref.to(torch::kDouble), r = reference.to(torch::kDouble).view({-1, 1}), to = t_ours.to(torch::kDouble);
  std::vector<double> corr(static_cast<size_t>(2 * L + 1), -2.0);
  for (int64_t l = -L; l <= L; ++l) {
    at::Tensor valid;
    at::Tensor rv = interp(tr, r, to + static_cast<double>(l) * dt, &valid).squeeze(1);
    if (valid.sum().item<int64_t>() < min_overlap) continue;
    corr[static_cast<size_t>(l + L)] = pearson(o.masked_select(valid), rv.masked_select(valid));
  }
  int64_t best = 0;
  for (int64_t k = 1; k < static_cast<int64_t>(corr.size()); ++k)
    if (corr[static_cast<size_t>(k)] > corr[static_cast<size_t>(best)]) best = k;
  SMPLCAP_CHECK(corr[static_cast<size_t>(best)] > -2.0, ConfigError,
                "compare: the result and the reference overlap by fewer than ", min_overlap,
                " frames at every offset within ±", max_offset, " s");
  double frac = 0;
  if (best > 0 && best + 1 < static_cast<int64_t>(corr.size()) && corr[static_cast<size_t>(best - 1)] > -2 &&
      corr[static_cast<size_t>(best + 1)] > -2) {
    const double ym = corr[static_cast<size_t>(best - 1)], y0 = corr[static_cast<size_t>(best)],
                 yp = corr[static_cast<size_t>(best + 1)];
    const double den = ym - 2 * y0 + yp;
    if (den < 0) frac = std::clamp(0.5 * (ym - yp) / den, -0.5, 0.5);
  }
  return {(static_cast<double>(best - L) + frac) * dt, corr[static_cast<size_t>(best)]};
}

namespace {
// The steps of compare_to_reference, in order.

/// Step 1: the options name known measures, joint and alignment.
void check_compare_options(const CompareOptions& o) {
  SMPLCAP_CHECK(!o.measures().empty(), ConfigError, "compare: no measures requested");
  lsp_index(o.joint());
  SMPLCAP_CHECK(o.align() == "heading" || o.align() == "none", ConfigError, "compare: unknown align \"", o.align(),
                "\" (expected heading or none)");
  for (const auto& m : o.measures())
    SMPLCAP_CHECK(m == "height" || m == "knee_angle", ConfigError, "compare: unknown measure \"", m,
                  "\" (expected height or knee_angle)");
}

/// One side of the comparison: LSP-14 positions [F, 14, 3] (metres, world frame, y up) at times [F] s.
struct Side {
  at::Tensor lsp;
  at::Tensor time;
};

/// Step 2: ours, the world motion's SMPL kinematic joints as LSP-14, at frame_index / frame_rate.
Side our_side(const body::SMPL& model, const io::CaptureResult& result, const CompareOptions& o, at::Tensor* fidx) {
  mocap::WorldMotion w = mocap::world_motion(model, result, o.root());
  const int64_t N = w.joints.size(0);
  Side s;
  s.lsp = body::lsp14_from_smpl(w.joints, w.keypoints).to(torch::kDouble);
  *fidx = result.frame_index.defined() && result.frame_index.numel() == N ? result.frame_index.to(torch::kLong).contiguous()
                                                                          : torch::arange(N, torch::kLong);
  SMPLCAP_CHECK(N < 2 || (fidx->diff() > 0).all().item<bool>(), FormatError, result.source,
                ": 'frame_index' must increase for a comparison by time");
  s.time = fidx->to(torch::kDouble) / result.frame_rate();
  return s;
}

/// Step 3: the reference's LSP keypoints by name, in metres (the unit given, or guessed from the
/// body's size: above 3 file units tall means centimetres).
Side reference_side(const io::Bvh& reference, const std::string& ref_what, const CompareOptions& o, Comparison& c) {
  body::BvhKeypointMap map = body::resolve_bvh_keypoints(reference, ref_what);
  double unit = o.reference_unit();
  at::Tensor ref_raw = body::bvh_keypoints(reference, map, 1.0);  // [F, 19, 4] file units
  if (unit <= 0) {
    at::Tensor y = ref_raw.narrow(1, 0, body::kNumLsp).select(2, 1);
    const double size = (y.amax(1) - y.amin(1)).max().item<double>();
    unit = size > 3.0 ? 0.01 : 1.0;
  }
  c.reference_unit = unit;
  c.has_lsp14 = true;
  for (int k = 0; k < body::kNumLsp; ++k) c.has_lsp14 = c.has_lsp14 && map.has(k);
  Side s;
  s.lsp = ref_raw.narrow(1, 0, body::kNumLsp).narrow(2, 0, 3) * unit;  // [F, 14, 3] m
  s.time = torch::arange(s.lsp.size(0), torch::kDouble) * reference.frame_time;
  return s;
}

/// Step 4: the time offset τ (given, or where the sync measure correlates best).
void find_time_offset(const Side& ours, const Side& ref, const CompareOptions& o, Comparison& c) {
  const std::string sync = o.sync_measure().empty() ? o.measures()[0] : o.sync_measure();
  if (std::isnan(o.time_offset_s())) {
    auto [tau, corr] = estimate_time_offset(ours.time, measure(sync, ours.lsp, o.joint(), c.floor_ours_m), ref.time,
                                            measure(sync, ref.lsp, o.joint(), c.floor_reference_m), o.max_offset_s());
    c.time_offset_s = tau;
    c.correlation = corr;
  } else {
    c.time_offset_s = o.time_offset_s();
    c.correlation = std::numeric_limits<double>::quiet_NaN();
    c.offset_estimated = false;
  }
}

/// Step 6: one measure over the shared frames, ours against the reference.
MeasureComparison compare_measure(const std::string& name, const at::Tensor& ours, const at::Tensor& ref,
                                  const at::Tensor& time, const CompareOptions& o, const Comparison& c) {
  MeasureComparison m;
  m.name = name;
  m.unit = name == "height" ? "cm" : "deg";
  m.joint = name == "height" ? o.joint() : "right_knee";
  m.time = time;
  m.ours = measure(name, ours, o.joint(), c.floor_ours_m);
  m.reference = measure(name, ref, o.joint(), c.floor_reference_m);
  m.abs_diff = (m.ours - m.reference).abs();
  m.max = m.abs_diff.max().item<double>();
  m.mean = m.abs_diff.mean().item<double>();
  m.variance = m.abs_diff.var(/*unbiased=*/false).item<double>();
  return m;
}

/// The mid-hip of LSP-14 positions [M, 14, 3] → [M, 1, 3].
at::Tensor mid_hip(const at::Tensor& x) { return x.index_select(1, torch::tensor(eval::kLspMidHip)).mean(1, true); }

/// Step 7: ours turned about the vertical and shifted onto the reference. The turn from the
/// root-centred joints (body orientations, not the root trajectory, whose depth a monocular capture
/// knows least), then the mean horizontal offset of the roots. Returns all our frames, aligned.
at::Tensor align_heading(const at::Tensor& ours, const at::Tensor& o_sel, const at::Tensor& r_sel, Comparison& c) {
  geometry::HeadingTransform h =
      geometry::heading_align(o_sel - mid_hip(o_sel), r_sel - mid_hip(r_sel), {}, /*vertical_translation=*/false);
  at::Tensor shift_xz = (mid_hip(r_sel) - torch::matmul(mid_hip(o_sel), h.rotation.t())).mean(at::IntArrayRef{0, 1});
  shift_xz[1] = 0;
  c.heading_deg = h.angle * 180.0 / M_PI;
  c.shift_x_m = shift_xz[0].item<double>();
  c.shift_z_m = shift_xz[2].item<double>();
  return torch::matmul(ours, h.rotation.t()) + shift_xz;
}

/// Step 8: eval's joint errors over the shared frames and the acceleration error over frames one
/// frame_index apart (VIBE's, both root-relative).
void joint_errors(const at::Tensor& ours_all, const at::Tensor& ref_all, const at::Tensor& valid, const at::Tensor& fidx,
                  Comparison& c) {
  const at::Tensor& o_sel = c.ours_lsp14;
  const at::Tensor& r_sel = c.reference_lsp14;
  c.mpjpe_mm = eval::mpjpe(o_sel, r_sel, eval::MetricOptions().root_joints(eval::kLspMidHip)).mean().item<double>() * 1000.0;
  c.pa_mpjpe_mm = eval::pa_mpjpe(o_sel, r_sel).mean().item<double>() * 1000.0;
  c.world_mpjpe_mm = eval::mpjpe(o_sel, r_sel).mean().item<double>() * 1000.0;
  if (ours_all.size(0) >= 3) {
    at::Tensor err = eval::accel_error(ours_all - mid_hip(ours_all), ref_all - mid_hip(ref_all), valid, fidx);
    c.accel_frames = torch::isfinite(err).sum().item<int64_t>();
    c.accel_error_mm = eval::finite_mean(err) * 1000.0;
  }
}
}  // namespace

Comparison compare_to_reference(const body::SMPL& model, const io::CaptureResult& result, const io::Bvh& reference,
                                const CompareOptions& o) {
  const std::string ref_what = reference.source.empty() ? std::string("reference BVH") : reference.source;
  check_compare_options(o);
  Comparison c;
  c.result_source = result.source;
  c.reference_source = reference.source;
  at::Tensor fidx;
  const Side ours = our_side(model, result, o, &fidx);
  const Side ref = reference_side(reference, ref_what, o, c);
  const int64_t N = ours.lsp.size(0), F = ref.lsp.size(0);
  c.floor_ours_m = lowest_ankle(ours.lsp);
  c.floor_reference_m = lowest_ankle(ref.lsp);
  find_time_offset(ours, ref, o, c);
  // Step 5: the reference resampled at our times + τ; the frames both have.
  at::Tensor valid;
  at::Tensor ref_at = interp(ref.time, ref.lsp.reshape({F, 3 * body::kNumLsp}), ours.time + c.time_offset_s, &valid)
                          .view({N, body::kNumLsp, 3});
  at::Tensor idx = valid.nonzero().squeeze(1);
  c.frames = idx.size(0);
  SMPLCAP_CHECK(c.frames >= 2, ConfigError, "compare: ", result.source, " and ", ref_what,
                " share fewer than 2 frames at time offset ", c.time_offset_s, " s");
  at::Tensor o_sel = ours.lsp.index_select(0, idx), r_sel = ref_at.index_select(0, idx);
  for (const auto& name : o.measures())
    c.measures.push_back(compare_measure(name, o_sel, r_sel, ours.time.index_select(0, idx), o, c));
  // Step 7: the floor-aligned reference; ours turned and shifted onto it about the vertical.
  at::Tensor ref_all = ref_at.clone();
  ref_all.select(2, 1).add_(c.floor_ours_m - c.floor_reference_m);
  r_sel = ref_all.index_select(0, idx);
  at::Tensor ours_all = ours.lsp;
  c.align = o.align();
  if (o.align() == "heading") {
    ours_all = align_heading(ours.lsp, o_sel, r_sel, c);
    o_sel = ours_all.index_select(0, idx);
  }
  c.ours_lsp14 = o_sel;
  c.reference_lsp14 = r_sel;
  c.frame_index = fidx.index_select(0, idx);
  if (c.has_lsp14) joint_errors(ours_all, ref_all, valid, fidx, c);
  // Step 9: foot skating, where the reference's foot rests (eval's contact thresholds).
  const eval::FootSkating skating = eval::foot_skating(o_sel, r_sel, c.frame_index);
  c.contact_steps = skating.steps;
  c.foot_skating_mm = skating.mm_per_frame;
  return c;
}

std::string Comparison::to_text() const {
  std::ostringstream os;
  char buf[256];
  os << "result:    " << result_source << "\nreference: " << reference_source << "\n";
  std::snprintf(buf, sizeof(buf), "time offset: %+.4f s (%s%s)\n", time_offset_s,
                offset_estimated ? "cross-correlation" : "given",
                offset_estimated ? smplcap::str(", r = ", correlation).c_str() : "");
  os << buf;
  std::snprintf(buf, sizeof(buf), "floor (lowest ankle): ours %.4f m, reference %.4f m; reference unit %g m; %lld frames\n",
                floor_ours_m, floor_reference_m, reference_unit, static_cast<long long>(frames));
  os << buf;
  os << "measure            unit   max        mean       variance\n";
  for (const auto& m : measures) {
    std::snprintf(buf, sizeof(buf), "%-18s %-6s %-10.4f %-10.4f %-10.4f\n", (m.name + ":" + m.joint).c_str(), m.unit.c_str(),
                  m.max, m.mean, m.variance);
    os << buf;
  }
  if (align == "heading") {
    std::snprintf(buf, sizeof(buf), "world alignment: ours turned %+.2f deg about the vertical, shifted (%+.4f, %+.4f) m in x, z\n",
                  heading_deg, shift_x_m, shift_z_m);
    os << buf;
  } else {
    os << "world alignment: none\n";
  }
  if (has_lsp14) {
    std::snprintf(buf, sizeof(buf),
                  "MPJPE %.2f mm, PA-MPJPE %.2f mm, world MPJPE %.2f mm, acceleration error %.3f mm/frame^2 "
                  "(root-relative, %lld frames) (LSP-14)\n",
                  mpjpe_mm, pa_mpjpe_mm, world_mpjpe_mm, accel_error_mm, static_cast<long long>(accel_frames));
    os << buf;
    std::snprintf(buf, sizeof(buf), "foot skating %.2f mm/frame over %lld ankle steps in contact\n", foot_skating_mm,
                  static_cast<long long>(contact_steps));
    os << buf;
  } else {
    os << "MPJPE / PA-MPJPE: the reference lacks some LSP-14 joints\n";
  }
  return os.str();
}

std::string Comparison::to_json(bool series) const {
  nlohmann::json j;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["result"] = result_source;
  j["reference"] = reference_source;
  j["time_offset_s"] = time_offset_s;
  j["time_offset_estimated"] = offset_estimated;
  j["correlation"] = num(correlation);
  j["floor_ours_m"] = floor_ours_m;
  j["floor_reference_m"] = floor_reference_m;
  j["reference_unit_m"] = reference_unit;
  j["frames"] = frames;
  j["has_lsp14"] = has_lsp14;
  j["mpjpe_mm"] = num(mpjpe_mm);
  j["pa_mpjpe_mm"] = num(pa_mpjpe_mm);
  j["accel_error_mm"] = num(accel_error_mm);
  j["accel_error_unit"] = "mm/frame^2 (root-relative)";
  j["accel_frames"] = accel_frames;
  j["world_mpjpe_mm"] = num(world_mpjpe_mm);
  j["foot_skating_mm_per_frame"] = num(foot_skating_mm);
  j["contact_steps"] = contact_steps;
  j["align"] = align;
  j["heading_deg"] = heading_deg;
  j["shift_x_m"] = shift_x_m;
  j["shift_z_m"] = shift_z_m;
  nlohmann::json ms = nlohmann::json::array();
  for (const auto& m : measures) {
    nlohmann::json x{{"name", m.name}, {"unit", m.unit}, {"joint", m.joint}, {"max", m.max}, {"mean", m.mean},
                     {"variance", m.variance}};
    if (series) {
      auto vec = [](const at::Tensor& t) {
        at::Tensor c = t.to(torch::kDouble).contiguous();
        return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
      };
      x["time"] = vec(m.time);
      x["ours"] = vec(m.ours);
      x["reference"] = vec(m.reference);
    }
    ms.push_back(x);
  }
  j["measures"] = ms;
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);  // source paths may hold non-UTF-8 bytes
}

std::vector<std::string> write_comparison(const Comparison& c, const std::string& folder) {
  std::filesystem::create_directories(folder);
  const std::filesystem::path dir(folder);
  std::vector<std::string> written = {(dir / "comparison.txt").string(), (dir / "comparison.json").string()};
  write_file_atomically(written[0], c.to_text());
  write_file_atomically(written[1], c.to_json(true));
  for (const auto& m : c.measures) {
    const std::string title = m.name == "height" ? m.joint + " height above the floor" : m.joint + " angle";
    written.push_back((dir / (m.name + ".png")).string());
    io::write_image(written.back(), render::plot_comparison(m.time, m.ours, m.reference,
                                                                render::PlotOptions().title(title).ylabel(m.unit)));
  }
  return written;
}

}  // namespace smplcap::mocap
