// SPDX-License-Identifier: BSD-3-Clause
// The end-to-end demo (demo/demo.h).
#include "smplcap/demo/demo.h"

#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "demo_config.h"
#include "pipeline.h"
#include "smplcap/body/model_data.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/data/synthetic.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/io/image.h"
#include "smplcap/io/npy.h"
#include "smplcap/keypoints/movenet.h"
#include "smplcap/mocap/compare.h"
#include "smplcap/mocap/fuse.h"
#include "smplcap/mocap/capture_folder.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/render/plot.h"
#include "smplcap/train/config.h"
#include "smplcap/train/trainer.h"
#include "smplcap/video/capture.h"
#include "smplcap/video/tpose.h"

namespace fs = std::filesystem;

namespace smplcap::demo {

namespace {

constexpr int64_t kFullFrames = 264, kQuickFrames = 90, kQuickSteps = 60;
// Part of the cached generator's name: what it was trained with. Bump it when the training data or
// the crop framing changes, so a cache from before is retrained, never used with crops it did not
// see. 2: the box diagonal is 150/224 of the input size (85.7 px at 128; was 150 px, issue 27);
// 3: the renders' face cue (render/body_colors.h).
constexpr int kGeneratorVersion = 3;
using detail::kFps;

DemoRow to_row(const std::string& name, const mocap::Comparison& c) {
  DemoRow row;
  row.name = name;
  row.mpjpe_mm = c.mpjpe_mm;
  row.pa_mpjpe_mm = c.pa_mpjpe_mm;
  row.world_mpjpe_mm = c.world_mpjpe_mm;
  row.heading_deg = c.heading_deg;
  row.accel_error = c.accel_error_mm;
  for (const auto& m : c.measures) {
    if (m.name == "height") row.wrist_max_cm = m.max, row.wrist_mean_cm = m.mean, row.wrist_var_cm2 = m.variance;
    if (m.name == "knee_angle") row.knee_mean_deg = m.mean, row.knee_max_deg = m.max;
  }
  return row;
}

const mocap::MeasureComparison* measure(const mocap::Comparison& c, const std::string& name) {
  for (const auto& m : c.measures)
    if (m.name == name) return &m;
  return nullptr;
}

std::string stage(int k, int n, const std::string& what) { return smplcap::str("demo [", k, "/", n, "] ", what); }

}  // namespace

std::string cache_dir() {
  if (const char* env = std::getenv("SMPLCAP_CACHE"); env && *env) return (fs::path(env) / "demo").string();
  const char* home = std::getenv("HOME");
  return (fs::path(home && *home ? home : ".") / ".cache" / "smplcap" / "demo").string();
}

GeneratorCheckpoint demo_generator(const PipelineOptions& o, bool quick) {
  if (!o.checkpoint().empty()) {
    SMPLCAP_CHECK(fs::exists(o.checkpoint()), IoError, o.checkpoint(), ": no such checkpoint (demo --checkpoint)");
    return {o.checkpoint(), false};
  }
  const int64_t steps = o.train_steps() > 0 ? o.train_steps() : (quick ? kQuickSteps : 0);
  const fs::path dir = o.cache_dir().empty() ? fs::path(cache_dir()) : fs::path(o.cache_dir());
  const fs::path ckpt = dir / (steps > 0 ? smplcap::str("generator_v", kGeneratorVersion, "_", steps, "steps.pt")
                                         : smplcap::str("generator_v", kGeneratorVersion, ".pt"));
  if (fs::exists(ckpt)) {
    log_info("demo: using the cached generator ", ckpt.string());
    return {ckpt.string(), false};
  }
  log_info("demo: no cached generator at ", ckpt.string(), "; training one with ", kGeneratorConfigSource,
           " on synthetic renders (once; later runs reuse it)");
  // The synthetic sets of the config (training/synthetic_small.sh writes the same into data/synthetic).
  const fs::path data_dir = dir / "data";
  const body::SMPL model(body::make_synthetic_model());
  auto make_set = [&](const std::string& format, int64_t count, uint64_t seed, const std::string& name) {
    const fs::path d = data_dir / name;
    if (fs::exists(d / ".done")) return;
    fs::remove_all(d);
    data::SyntheticDataOptions so;
    so.format(format);
    so.count(count);
    so.seed(seed);
    so.width(256).height(256);
    so.focal(480);
    data::make_synthetic_data(model, d.string(), so);
    write_file_atomically((d / ".done").string(), "");
  };
  make_set("h36m", 600, 1, "h36m_train");
  make_set("h36m", 100, 2, "h36m_val");
  make_set("lsp", 200, 3, "lsp");
  make_set("mocap", 2000, 4, "mocap");
  const fs::path run = dir / (ckpt.stem().string() + "_run");
  fs::remove_all(run);  // a run killed before it finished: start it again
  auto quoted = [](const fs::path& p) {
    try {
      return nlohmann::json(p.string()).dump();
    } catch (const nlohmann::json::type_error&) {
      throw ConfigError(smplcap::str("demo: the cache folder ", p.string(),
                                     " is not valid UTF-8; give another with --cache (SMPLCAP_CACHE)"));
    }
  };
  std::vector<std::string> overrides = {
      "run.dir=" + quoted(run),
      "run.threads=0",
      smplcap::str("data.train=[{path: ", quoted(data_dir / "h36m_train" / "h36m_train.h5"),
                   ", format: h36m, weight: 3}, {path: ", quoted(data_dir / "lsp" / "joints.mat"),
                   ", format: lsp, weight: 1}]"),
      smplcap::str("data.mocap=[{path: ", quoted(data_dir / "mocap" / "mocap.npz"), "}]"),
      smplcap::str("data.val=[{path: ", quoted(data_dir / "h36m_val" / "h36m_train.h5"), ", format: h36m}]"),
  };
  if (steps > 0) {
    // The config's 4 Adam + 1 SGD epochs, shortened to `steps` in all.
    overrides.push_back(smplcap::str("optim.steps_per_epoch=", std::max<int64_t>(1, steps / 5)));
    overrides.push_back(smplcap::str("run.validate_every=", std::max<int64_t>(1, steps / 5)));
  }
  auto config = train::parse_config(kGeneratorConfigYaml, overrides, kGeneratorConfigSource);
  auto summary = train::train(config);
  const fs::path best = run / "checkpoints" / "best.pt";
  const fs::path from = fs::exists(best) ? best : run / "checkpoints" / "latest.pt";
  SMPLCAP_CHECK(fs::exists(from), IoError, run.string(), ": training wrote no checkpoint");
  write_atomically(ckpt.string(), [&](const std::string& tmp) { fs::copy_file(from, tmp, fs::copy_options::overwrite_existing); });
  log_info("demo: trained the generator in ", summary.steps, " steps (validation MPJPE ",
           summary.last_val.count("val/mpjpe") ? summary.last_val.at("val/mpjpe") : std::nan(""), " mm; mean pose ",
           summary.baseline_val.count("val/mpjpe") ? summary.baseline_val.at("val/mpjpe") : std::nan(""),
           " mm), cached as ", ckpt.string());
  fs::remove_all(run);
  return {ckpt.string(), true};
}

DemoReport run_demo(const DemoOptions& o) {
  const int64_t T = o.frames() > 0 ? o.frames() : (o.quick() ? kQuickFrames : kFullFrames);
  SMPLCAP_CHECK(T >= 60, ConfigError, "demo: frames must be at least 60, got ", T);
  SMPLCAP_CHECK(o.pipeline().detector() == "lightning" || o.pipeline().detector() == "thunder", ConfigError,
                "demo: detector must be lightning or thunder, got ", o.pipeline().detector());
  const int64_t iterations = o.pipeline().iterations() > 0 ? o.pipeline().iterations() : 100;  // the paper's
  const fs::path out = o.out();
  fs::create_directories(out);
  constexpr int kStages = 5;
  DemoReport report;
  report.out = out.string();
  report.frames = T;

  // 1. The model and the clip.
  log_info(stage(1, kStages, "the synthetic body model and a rendered two-camera clip of the arm-raise task"));
  const body::SMPL model(body::make_synthetic_model());
  const std::string model_path = (out / "synthetic_smpl.h5").string();
  body::save_model_data(body::make_synthetic_model(), model_path);
  const fs::path clip = out / "clip";
  fs::remove_all(clip);
  data::make_synthetic_data(model, clip.string(), detail::clip_options(T));
  // 2. The generator.
  log_info(stage(2, kStages, "the generator (single-frame prediction)"));
  const auto generator = demo_generator(o.pipeline(), o.quick());
  report.checkpoint = generator.path;
  report.trained = generator.trained;
  nets::Hmr hmr(nets::HmrImpl::load(generator.path));

  // 3.-4. Each camera: detection, encoding, refinement, outputs; then the fusion.
  keypoints::MoveNet detector(keypoints::MoveNetOptions().variant(o.pipeline().detector()).models_dir(o.pipeline().models_dir()));
  detail::ClipOptions co;
  co.model_path = model_path;
  co.iterations = iterations;
  co.lr = o.pipeline().lr();
  co.check_detections = o.pipeline().check_detections();
  co.detector = o.pipeline().detector();
  co.progress = o.progress();
  co.overlay = o.overlay();
  co.stage = [](const std::string& what) {
    log_info(stage(what.rfind("fusing", 0) == 0 ? 4 : 3, kStages, what));
  };
  detail::ClipRun run = detail::run_clip(clip.string(), out.string(), model, hmr, detector, co);
  report.tpose_frames = run.tpose_frames;
  report.tpose_sources = run.tpose_sources;
  const auto& single_cmp = run.single;
  const auto& refined_cmp = run.refined;
  const auto& fused_cmp = run.fused_cmp;
  fs::copy_file(out / "fused" / "motion.bvh", out / "motion.bvh", fs::copy_options::overwrite_existing);

  // 5. Errors against the rendered ground truth, and the wrist-height figure.
  log_info(stage(5, kStages, "errors against the rendered ground truth"));
  for (int c = 0; c < 2; ++c) {
    report.rows.push_back(to_row(smplcap::str("cam", c, " single frame"), single_cmp[size_t(c)]));
    report.rows.push_back(to_row(smplcap::str("cam", c, " refined"), refined_cmp[size_t(c)]));
  }
  report.rows.push_back(to_row("fused (refined)", fused_cmp));
  detail::write_wrist_height_figure(run, (out / "wrist_height.png").string(), "right wrist height above the floor");
  write_file_atomically((out / "errors.txt").string(), report.to_text());
  write_file_atomically((out / "errors.json").string(), report.to_json() + "\n");
  return report;
}

std::string DemoReport::to_text() const {
  std::ostringstream s;
  char line[256];
  s << "smplcap demo: " << frames << " frames per camera, generator " << checkpoint
    << (trained ? " (trained by this run)" : "") << "\n";
  s << "T-pose frame per camera (found in):";
  for (size_t c = 0; c < tpose_frames.size(); ++c)
    s << " cam" << c << " " << tpose_frames[c] << " (" << (c < tpose_sources.size() ? tpose_sources[c] : "?") << ")";
  s << "\nErrors against the rendered ground truth (right wrist height and right knee angle: |ours - truth|)\n";
  std::snprintf(line, sizeof line, "%-20s %9s %9s %9s %11s %9s %9s %10s %9s %9s\n", "fit", "MPJPE", "PA-MPJPE",
                "W-MPJPE", "accel", "wrist max", "wrist mean", "wrist var", "knee mean", "knee max");
  s << line;
  std::snprintf(line, sizeof line, "%-20s %9s %9s %9s %11s %9s %9s %10s %9s %9s\n", "", "mm", "mm", "mm", "mm/frame^2",
                "cm", "cm", "cm^2", "deg", "deg");
  s << line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%-20s %9.1f %9.1f %9.1f %11.2f %9.1f %9.2f %10.2f %9.1f %9.1f\n", r.name.c_str(),
                  r.mpjpe_mm, r.pa_mpjpe_mm, r.world_mpjpe_mm, r.accel_error, r.wrist_max_cm, r.wrist_mean_cm,
                  r.wrist_var_cm2, r.knee_mean_deg, r.knee_max_deg);
    s << line;
  }
  return s.str();
}

std::string DemoReport::to_json() const {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"out", out}, {"checkpoint", checkpoint}, {"trained", trained}, {"frames", frames},
                      {"tpose_frames", tpose_frames}, {"tpose_found_in", tpose_sources}};
  nlohmann::json rs = nlohmann::json::array();
  for (const auto& r : rows)
    rs.push_back({{"name", r.name},
                  {"mpjpe_mm", num(r.mpjpe_mm)},
                  {"pa_mpjpe_mm", num(r.pa_mpjpe_mm)},
                  {"world_mpjpe_mm", num(r.world_mpjpe_mm)},
                  {"heading_deg", num(r.heading_deg)},
                  {"accel_error_mm_per_frame2", num(r.accel_error)},
                  {"wrist_height_max_cm", num(r.wrist_max_cm)},
                  {"wrist_height_mean_cm", num(r.wrist_mean_cm)},
                  {"wrist_height_var_cm2", num(r.wrist_var_cm2)},
                  {"knee_angle_mean_deg", num(r.knee_mean_deg)},
                  {"knee_angle_max_deg", num(r.knee_max_deg)}});
  j["rows"] = rs;
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

namespace detail {

data::SyntheticDataOptions clip_options(int64_t frames) {
  data::SyntheticDataOptions o;
  o.format("ipi");
  o.count(frames);
  o.sequences(1);
  o.seed(7);
  o.width(640);
  o.height(480);
  o.focal(650);
  o.distance_min(3.6).distance_max(3.6);
  o.motion("arm_raise");
  o.camera_separation_deg(75);
  o.camera_tilt_deg(5);
  o.floor(true);
  return o;
}

io::CaptureResult single_frame(const io::CaptureResult& r) {
  io::CaptureResult s = r;
  s.theta = r.theta_init;
  s.poses = r.poses_init;
  s.betas = r.betas_init;
  s.cameras = r.cameras_init;
  s.joints = r.joints_init;
  s.keypoints = r.keypoints_init;
  s.keypoints_2d = r.keypoints_2d_init;
  return s;
}

mocap::CompareOptions compare_options(double focal) {
  mocap::CompareOptions cmp;
  cmp.time_offset_s(0);  // the clip's frames and its motion.bvh start together
  cmp.root().focal(focal);
  return cmp;
}

std::string clip_frames(const std::string& clip, int c) {
  return (fs::path(clip) / "subject01" / "frames" / ("cam" + std::to_string(c))).string();
}

video::CaptureOptions capture_options(const ClipRun& run, int c, const ClipOptions& o) {
  video::CaptureOptions co;
  co.refine().height(run.height).tpose_frame(run.tpose_frames[static_cast<size_t>(c)]).iterations(o.iterations).lr(o.lr)
      .progress(o.progress);
  co.model_path(o.model_path);
  co.check().enabled(o.check_detections);
  return co;
}

ClipRun run_clip(const std::string& clip_dir, const std::string& out_dir, const body::SMPL& model, const nets::Hmr& hmr,
                 keypoints::MoveNet& detector, const ClipOptions& o) {
  auto stage = [&](const std::string& what) {
    if (o.stage) o.stage(what);
  };
  const fs::path clip = clip_dir, out = out_dir;
  const fs::path subject = clip / "subject01";
  ClipRun run;
  auto gt = io::read_npz((clip / "ground_truth.npz").string());
  run.height = gt.at("height").tensor.to(torch::kDouble)[0].item<double>();
  run.extrinsics = gt.at("R").tensor.to(torch::kDouble)[0];  // [2, 3, 3] world → camera
  // Both cameras render with one K (make_synthetic_ipi): its focal length, not max(W, H), for the root.
  run.focal = gt.at("K").tensor.to(torch::kDouble)[0][0][0].item<double>();
  run.reference = io::read_bvh((subject / "motion.bvh").string());
  const mocap::CompareOptions cmp = compare_options(run.focal);
  // 2D keypoints of both cameras first: the cameras are synchronised, so a T-pose found in one view
  // serves the other when its own view does not show it clearly (e.g. seen from the side).
  std::vector<video::TPoseFrames> tposes;
  for (int c = 0; c < 2; ++c) {
    stage(smplcap::str("camera ", c, ": MoveNet 2D keypoints"));
    run.detections.push_back(
        keypoints::detect_video(detector, clip_frames(clip_dir, c), keypoints::DetectVideoOptions().progress(o.progress))
            .keypoints);
    tposes.push_back(video::find_tpose(run.detections.back(), kFps));
    if (tposes.back().found())
      log_info("demo: camera ", c, ": T-pose in frames [", tposes.back().start, ", ", tposes.back().end, ")");
    else
      log_info("demo: camera ", c, ": no T-pose found in this view");
  }
  const bool any = tposes[0].found() || tposes[1].found();
  const int64_t shared_tpose = tposes[0].found() ? tposes[0].frame : tposes[1].found() ? tposes[1].frame : o.fallback_tpose_frame;
  SMPLCAP_CHECK(shared_tpose >= 0, Error, "demo: no T-pose found in either camera's 2D keypoints (", clip_dir, ")");
  if (!any)
    log_warning("demo: no T-pose found in either camera's 2D keypoints (", clip_dir, "); using the script's frame ",
                shared_tpose);
  for (int c = 0; c < 2; ++c) {
    run.tpose_frames.push_back(tposes[size_t(c)].found() ? tposes[size_t(c)].frame : shared_tpose);
    run.tpose_sources.push_back(tposes[size_t(c)].found() ? smplcap::str("cam", c)
                                : any                     ? smplcap::str("cam", 1 - c)
                                                          : std::string("script"));
  }
  for (int c = 0; c < 2; ++c) {
    stage(smplcap::str("camera ", c, ": encoding and refinement"));
    auto r = video::capture_from_keypoints(clip_frames(clip_dir, c), run.detections[size_t(c)], hmr, model,
                                           capture_options(run, c, o), {}, "movenet-" + o.detector);
    r.fps = kFps;  // an image folder does not know its rate; the clip is rendered at 30 fps
    if (o.write_outputs) {
      mocap::CaptureFolderOptions folder;
      folder.outputs().model(o.model_path).write_overlay(o.overlay).root().focal(run.focal);
      mocap::write_capture_folder(r, clip_frames(clip_dir, c), (out / ("cam" + std::to_string(c))).string(), folder);
    }
    run.single.push_back(mocap::compare_to_reference(model, single_frame(r), run.reference, cmp));
    run.refined.push_back(mocap::compare_to_reference(model, r, run.reference, cmp));
    run.results.push_back(std::move(r));
  }
  // The fusion of the two cameras (the paper's 0.5 / 0.5, the rendered extrinsics).
  stage("fusing the two cameras");
  run.fused = mocap::fuse_results(model, run.results, mocap::FuseOptions().weights({0.5, 0.5}).extrinsics(run.extrinsics)).result;
  run.fused.fps = kFps;
  if (o.write_outputs) {
    mocap::CaptureFolderOptions folder;
    folder.outputs().model(o.model_path).write_overlay(false).root().focal(run.focal);
    mocap::write_capture_folder(run.fused, "", (out / "fused").string(), folder);
  }
  run.fused_cmp = mocap::compare_to_reference(model, run.fused, run.reference, cmp);
  return run;
}

void write_wrist_height_figure(const ClipRun& run, const std::string& path, const std::string& title) {
  const auto* gt_h = measure(run.refined[0], "height");
  const auto* s_h = measure(run.single[0], "height");
  const auto* f_h = measure(run.fused_cmp, "height");
  if (gt_h && s_h && f_h && s_h->ours.numel() == gt_h->ours.numel() && f_h->ours.numel() == gt_h->ours.numel()) {
    auto img = render::plot_curves(gt_h->time, {gt_h->reference, s_h->ours, gt_h->ours, f_h->ours},
                                   {"ground truth", "single frame (cam0)", "refined (cam0)", "fused"},
                                   render::PlotOptions().title(title).ylabel("cm"));
    io::write_image(path, img);
  } else {
    log_warning("demo: the fits cover different frames; ", path, " not drawn");
  }
}

}  // namespace detail

}  // namespace smplcap::demo
