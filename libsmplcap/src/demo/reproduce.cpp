// SPDX-License-Identifier: BSD-3-Clause
// The paper's experiments on rendered clips (demo/reproduce.h).
#include "smplcap/demo/reproduce.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pipeline.h"
#include "smplcap/body/model_data.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/demo/demo.h"
#include "smplcap/io/capture_result.h"

namespace fs = std::filesystem;

namespace smplcap::demo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Task {
  const char* group;
  const char* name;
  const char* motion;
  double x, z, yaw;   // subject offset (m: its left, towards camera 0) and turn (degrees)
  double paper_mean;  // the paper's mean wrist-height deviation (cm) where its text gives one
  const char* paper_note = "";  // what the paper's text says of the task otherwise
};

// Section 3.3: speeds, positions (50 cm), orientations (90°). The paper's text gives the extremes
// of the position and orientation tasks only (3.3.2: front 2.55 cm smallest, right 5.17 largest;
// 3.3.3: right 2.53 smallest, back 4.97 largest); its other values are in its figures.
const Task kTasks[] = {
    {"speed", "slow", "arm_raise", 0, 0, 0, kNaN},
    {"speed", "fast", "arm_raise_fast", 0, 0, 0, kNaN},
    {"position", "left", "arm_raise", 0.5, 0, 0, kNaN},
    {"position", "right", "arm_raise", -0.5, 0, 0, 5.17},
    {"position", "front", "arm_raise", 0, 0.5, 0, 2.55},
    {"position", "rear", "arm_raise", 0, -0.5, 0, kNaN},
    {"orientation", "turned_left", "arm_raise", 0, 0, 90, kNaN},
    {"orientation", "turned_right", "arm_raise", 0, 0, -90, 2.53},
    {"orientation", "back", "arm_raise", 0, 0, 180, 4.97},
    // 3.3.4: "the mean distance deviation between the right wrist and the ground ... does not exceed
    // 5 cm, and the mean angular deviation of the knee joint does not exceed 5°"; walking's maximum
    // knee deviation 21.52°. Walking is measured by the right knee's angle.
    {"complex", "crossing_arms", "crossing_arms", 0, 0, 0, kNaN, "wrist mean <= 5 cm"},
    {"complex", "kneel", "kneel", 0, 0, 0, kNaN, "wrist mean <= 5 cm"},
    {"complex", "jump", "jump", 0, 0, 0, kNaN, "wrist mean <= 5 cm"},
    {"complex", "walk", "walk", 0, 0, 0, kNaN, "knee mean <= 5 deg, max 21.52 deg"},
};

// Section 2.3.1: the mean error rose by these when one term was removed.
struct Ablated {
  const char* removed;
  double paper_pct;
};
// "height_m2" keeps the height term at the paper's weight but on (Δh in m)² instead of cm²: the units
// decision of losses::height measured on the video side (docs/training.md).
const Ablated kAblation[] = {{"2d", 24.3}, {"3d_init", 3.6}, {"smooth", 8.9}, {"height", 10.5}, {"height_m2", kNaN}};
// Section 2.3.2: video versus single frame, left and right camera.
constexpr double kPaperVideoPct[2] = {-22.7, -41.7};

const mocap::MeasureComparison* height_of(const mocap::Comparison& c) {
  for (const auto& m : c.measures)
    if (m.name == "height") return &m;
  return nullptr;
}

ReproduceRow row_of(const Task& t, const std::string& fit, const mocap::Comparison& c) {
  ReproduceRow r;
  r.group = t.group;
  r.task = t.name;
  r.fit = fit;
  if (const auto* h = height_of(c)) r.wrist_max_cm = h->max, r.wrist_mean_cm = h->mean, r.wrist_var_cm2 = h->variance;
  for (const auto& m : c.measures)
    if (m.name == "knee_angle") r.knee_max_deg = m.max, r.knee_mean_deg = m.mean, r.knee_var_deg2 = m.variance;
  if (fit == "fused") r.paper_note = t.paper_note;
  r.mpjpe_mm = c.mpjpe_mm;
  r.pa_mpjpe_mm = c.pa_mpjpe_mm;
  r.accel_error = c.accel_error_mm;
  r.foot_skating = c.foot_skating_mm;
  if (fit == "fused") r.paper_mean_cm = t.paper_mean;
  return r;
}

double pct(double now, double before) { return 100.0 * (now - before) / before; }

std::string fmt(double v, const char* f = "%.2f") {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

std::vector<std::string> reproduce_tasks() {
  std::vector<std::string> v;
  for (const auto& t : kTasks) v.emplace_back(t.name);
  return v;
}

ReproduceReport run_reproduce(const ReproduceOptions& o) {
  const int64_t T = o.frames() > 0 ? o.frames() : (o.quick() ? 60 : 264);
  SMPLCAP_CHECK(T >= 60, ConfigError, "reproduce: frames must be at least 60, got ", T);
  SMPLCAP_CHECK(o.pipeline().detector() == "lightning" || o.pipeline().detector() == "thunder", ConfigError,
                "reproduce: detector must be lightning or thunder, got ", o.pipeline().detector());
  std::vector<const Task*> tasks;
  for (const auto& name : o.tasks()) {
    const Task* found = nullptr;
    for (const auto& t : kTasks)
      if (name == t.name) found = &t;
    if (!found) {
      std::string all;
      for (const auto& t : kTasks) all += std::string(all.empty() ? "" : ", ") + t.name;
      throw ConfigError(smplcap::str("reproduce: unknown task \"", name, "\" (expected one of ", all, ")"));
    }
    tasks.push_back(found);
  }
  if (tasks.empty())
    for (const auto& t : kTasks) tasks.push_back(&t);
  const fs::path out = o.out();
  fs::create_directories(out);
  ReproduceReport rep;
  rep.out = out.string();
  rep.frames = T;

  const body::SMPL model(body::make_synthetic_model());
  const std::string model_path = (out / "synthetic_smpl.h5").string();
  body::save_model_data(body::make_synthetic_model(), model_path);
  const auto generator = demo_generator(o.pipeline(), o.quick());
  rep.checkpoint = generator.path;
  nets::Hmr hmr(nets::HmrImpl::load(generator.path));
  keypoints::MoveNet detector(keypoints::MoveNetOptions().variant(o.pipeline().detector()).models_dir(o.pipeline().models_dir()));
  detail::ClipOptions co;
  co.model_path = model_path;
  co.iterations = o.pipeline().iterations() > 0 ? o.pipeline().iterations() : 100;
  co.lr = o.pipeline().lr();
  co.check_detections = o.pipeline().check_detections();
  co.detector = o.pipeline().detector();
  co.progress = o.progress();
  co.write_outputs = false;
  co.overlay = false;
  // The middle of the script's T-pose hold (data::arm_raise_motion), where the detector finds none
  // (seen from behind, for one).
  co.fallback_tpose_frame = std::max<int64_t>(20, std::llround(30.0 * static_cast<double>(T) / 264.0)) / 2;

  const auto start = std::chrono::steady_clock::now();
  const size_t n = tasks.size();
  for (size_t k = 0; k < n; ++k) {
    const Task& t = *tasks[k];
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string eta = k == 0 ? std::string("?") : smplcap::str(std::lround(elapsed / k * (n - k)), " s");
    log_info("reproduce [", k + 1, "/", n, "] ", t.group, ": ", t.name, " (", std::lround(elapsed), " s elapsed, ETA ", eta, ")");
    data::SyntheticDataOptions so = detail::clip_options(T);
    so.motion(t.motion);
    so.subject_offset_x(t.x);
    so.subject_offset_z(t.z);
    so.subject_yaw_deg(t.yaw);
    const fs::path clip = out / "clips" / t.name;
    fs::remove_all(clip);
    data::make_synthetic_data(model, clip.string(), so);
    detail::ClipRun run = detail::run_clip(clip.string(), (out / t.name).string(), model, hmr, detector, co);
    fs::create_directories(out / t.name);
    fs::copy_file(clip / "subject01" / "motion.bvh", out / t.name / "truth.bvh", fs::copy_options::overwrite_existing);
    const fs::path task_out = out / t.name;
    fs::create_directories(task_out);
    for (int c = 0; c < 2; ++c)
      io::write_capture_result((task_out / smplcap::str("cam", c, ".h5")).string(), run.results[size_t(c)]);
    io::write_capture_result((task_out / "fused.h5").string(), run.fused);
    for (int c = 0; c < 2; ++c) {
      rep.rows.push_back(row_of(t, smplcap::str("cam", c, " single"), run.single[size_t(c)]));
      rep.rows.push_back(row_of(t, smplcap::str("cam", c), run.refined[size_t(c)]));
    }
    rep.rows.push_back(row_of(t, "fused", run.fused_cmp));
    rep.tpose.push_back(smplcap::str(t.name, ": cam0 frame ", run.tpose_frames[0], " (", run.tpose_sources[0], "), cam1 frame ",
                                     run.tpose_frames[1], " (", run.tpose_sources[1], ")"));
    detail::write_wrist_height_figure(run, (task_out / "wrist_height.png").string(),
                                      smplcap::str("right wrist height: ", t.group, " ", t.name));
    if (std::string(t.name) == "slow") {
      for (int c = 0; c < 2; ++c) {
        const auto* s = height_of(run.single[size_t(c)]);
        const auto* r = height_of(run.refined[size_t(c)]);
        rep.video_change_pct.push_back(s && r ? pct(r->mean, s->mean) : kNaN);
        rep.video_mpjpe_change_pct.push_back(pct(run.refined[size_t(c)].mpjpe_mm, run.single[size_t(c)].mpjpe_mm));
      }
      if (o.ablation()) {
        AblationRow full;
        if (const auto* h = height_of(run.refined[0])) full.wrist_mean_cm = h->mean;
        full.mpjpe_mm = run.refined[0].mpjpe_mm;
        rep.ablation.push_back(full);
        for (const auto& a : kAblation) {
          log_info("reproduce: ablation on the slow task, camera 0, ",
                   std::string(a.removed) == "height_m2" ? std::string("the height term in m^2")
                                                         : smplcap::str("without the ", a.removed, " term"));
          video::CaptureOptions cap = detail::capture_options(run, 0, co);
          const std::string removed = a.removed;
          if (removed == "2d") cap.refine().weight_2d(0);
          if (removed == "3d_init") cap.refine().weight_init(0);
          if (removed == "smooth") cap.refine().weight_smooth(0);
          if (removed == "height") cap.refine().weight_height(0);
          if (removed == "height_m2") cap.refine().weight_height(cap.refine().weight_height() * 1e-4);  // (Δh cm)² = 1e4 (Δh m)²
          auto r = video::capture_from_keypoints(detail::clip_frames(clip.string(), 0), run.detections[0], hmr, model, cap, {},
                                                 "movenet-" + o.pipeline().detector());
          r.fps = detail::kFps;
          const auto cmp = mocap::compare_to_reference(model, r, run.reference, detail::compare_options(run.focal));
          AblationRow row;
          row.removed = removed;
          if (const auto* h = height_of(cmp)) row.wrist_mean_cm = h->mean;
          row.mpjpe_mm = cmp.mpjpe_mm;
          row.change_pct = pct(row.wrist_mean_cm, full.wrist_mean_cm);
          row.paper_change_pct = a.paper_pct;
          rep.ablation.push_back(row);
        }
      }
    }
    if (!o.keep_clips()) fs::remove_all(clip);
  }
  if (!o.keep_clips()) fs::remove_all(out / "clips");
  write_file_atomically((out / "tables.md").string(), rep.to_markdown());
  write_file_atomically((out / "results.json").string(), rep.to_json() + "\n");
  log_info("reproduce: ", n, " tasks in ",
           std::lround(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()), " s; tables in ",
           (out / "tables.md").string());
  return rep;
}

std::string ReproduceReport::to_markdown() const {
  std::ostringstream s;
  s << "# smplcap reproduce\n\n" << frames << " frames per camera and task at 30 fps; generator `" << checkpoint
    << "`. Ground truth: the rendered motion. Wrist height: |ours − truth| of the right wrist's height above the "
       "floor (cm); knee: |ours − truth| of the right knee's angle (degrees; walking's measure in the paper); MPJPE and PA-MPJPE (mm) after compare's heading alignment; accel: root-relative, mm/frame²; foot "
       "skating: our ankle's horizontal speed while the true foot rests, mm/frame.\n\n";
  s << "T-pose frames (the view they were found in; \"script\": neither view showed one MoveNet found, the clip's "
       "hold was used):\n\n";
  for (const auto& t : tpose) s << "- " << t << "\n";
  s << "\n## Section 3.3: tasks\n\n";
  s << "| group | task | fit | wrist max | wrist mean | wrist var | paper mean | knee max | knee mean | MPJPE | PA-MPJPE | "
       "accel | foot skating |\n";
  s << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const std::string paper = !r.paper_note.empty() ? r.paper_note : fmt(r.paper_mean_cm);
    s << "| " << r.group << " | " << r.task << " | " << r.fit << " | " << fmt(r.wrist_max_cm) << " | "
      << fmt(r.wrist_mean_cm) << " | " << fmt(r.wrist_var_cm2) << " | " << paper << " | " << fmt(r.knee_max_deg, "%.1f")
      << " | " << fmt(r.knee_mean_deg, "%.1f") << " | " << fmt(r.mpjpe_mm, "%.1f") << " | " << fmt(r.pa_mpjpe_mm, "%.1f")
      << " | " << fmt(r.accel_error) << " | " << fmt(r.foot_skating) << " |\n";
  }
  if (!video_change_pct.empty()) {
    s << "\n## Section 2.3.2: video versus single frame (slow task)\n\n";
    s << "| camera | wrist mean change | paper | MPJPE change |\n|---|---|---|---|\n";
    for (size_t c = 0; c < video_change_pct.size(); ++c)
      s << "| cam" << c << (c == 0 ? " (paper: left)" : " (paper: right)") << " | " << fmt(video_change_pct[c], "%+.1f %%")
        << " | " << fmt(kPaperVideoPct[c < 2 ? c : 1], "%+.1f %%") << " | " << fmt(video_mpjpe_change_pct[c], "%+.1f %%")
        << " |\n";
  }
  if (!ablation.empty()) {
    s << "\n## Section 2.3.1: ablation (slow task, camera 0)\n\n";
    s << "| removed term | wrist mean (cm) | change | paper change | MPJPE (mm) |\n|---|---|---|---|---|\n";
    for (const auto& a : ablation)
      s << "| "
        << (a.removed.empty()              ? std::string("none (full refinement)")
            : a.removed == "height_m2"     ? std::string("none, the height term in m² (w_h 25 on (Δh in m)²)")
                                           : a.removed)
        << " | " << fmt(a.wrist_mean_cm) << " | "
        << (a.removed.empty() ? std::string("–") : fmt(a.change_pct, "%+.1f %%")) << " | "
        << fmt(a.paper_change_pct, "%+.1f %%") << " | " << fmt(a.mpjpe_mm, "%.1f") << " |\n";
  }
  return s.str();
}

std::string ReproduceReport::to_json() const {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"out", out}, {"checkpoint", checkpoint}, {"frames", frames}};
  nlohmann::json rs = nlohmann::json::array();
  for (const auto& r : rows)
    rs.push_back({{"group", r.group}, {"task", r.task}, {"fit", r.fit}, {"wrist_height_max_cm", num(r.wrist_max_cm)},
                  {"wrist_height_mean_cm", num(r.wrist_mean_cm)}, {"wrist_height_var_cm2", num(r.wrist_var_cm2)},
                  {"paper_mean_cm", num(r.paper_mean_cm)}, {"paper_note", r.paper_note},
                  {"knee_angle_max_deg", num(r.knee_max_deg)}, {"knee_angle_mean_deg", num(r.knee_mean_deg)},
                  {"knee_angle_var_deg2", num(r.knee_var_deg2)}, {"mpjpe_mm", num(r.mpjpe_mm)}, {"pa_mpjpe_mm", num(r.pa_mpjpe_mm)},
                  {"accel_error_mm_per_frame2", num(r.accel_error)}, {"foot_skating_mm_per_frame", num(r.foot_skating)}});
  j["rows"] = rs;
  nlohmann::json ab = nlohmann::json::array();
  for (const auto& a : ablation)
    ab.push_back({{"removed", a.removed}, {"wrist_height_mean_cm", num(a.wrist_mean_cm)}, {"mpjpe_mm", num(a.mpjpe_mm)},
                  {"change_pct", num(a.removed.empty() ? kNaN : a.change_pct)}, {"paper_change_pct", num(a.paper_change_pct)}});
  j["ablation"] = ab;
  j["tpose"] = tpose;
  nlohmann::json v = nlohmann::json::array();
  for (size_t c = 0; c < video_change_pct.size(); ++c)
    v.push_back({{"camera", c}, {"wrist_mean_change_pct", num(video_change_pct[c])},
                 {"paper_change_pct", kPaperVideoPct[c < 2 ? c : 1]}, {"mpjpe_change_pct", num(video_mpjpe_change_pct[c])}});
  j["video_vs_single"] = v;
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace smplcap::demo
