// SPDX-License-Identifier: BSD-3-Clause
// Video subcommand: capture (SPEC.md §6): video + 2D keypoints (OpenPose's or the built-in detector's) → refined per-frame SMPL motion.
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <limits>

#include "commands.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/camera/projection.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/mocap/capture_folder.h"
#include "smplcap/mocap/corpus.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/capture.h"
#include "smplcap/video/live.h"

namespace fs = std::filesystem;

namespace smplcap::cli {

namespace {
/// The result's report (io::CaptureReport) on stdout: one summary line, then each warning.
void print_capture_report(std::ostream& os, const io::CaptureResult& r) {
  const io::CaptureReport& q = r.report;
  os << "report: " << r.num_frames() << " frames";
  if (q.frames_declared > 0) os << " of " << q.frames_declared << " declared";
  if (q.frames_missing > 0) os << ", " << q.frames_missing << " missing from frame " << q.first_missing_frame;
  os << "; detector confidence median " << q.confidence_median << " (max " << q.confidence_max << "), "
     << q.weak_frames << " weak frames; root speed up to " << q.root_speed_max << " m/s ("
     << q.fast_root_steps << " steps too fast); body model " << r.model << " (SHA-256 " << r.model_hash.substr(0, 16)
     << "...)\n";
  // The world quality (mocap::assess_world: mocap/world.h, eval/quality.h), no ground truth needed.
  os << "quality: " << q.detections_flagged << " detections repaired; jitter " << q.jitter << " m/s^3; ";
  if (std::isnan(q.floor_tilt_deg))
    os << "no floor found, no foot contacts\n";
  else
    os << "floor tilt " << q.floor_tilt_deg << " deg, feet in contact in " << q.contact_frames << " frames, sliding "
       << q.foot_sliding_mm << " mm/frame, " << 100.0 * q.below_floor_fraction << " % of frames below the floor\n";
  for (const auto& w : q.warnings) os << "warning: " << w << "\n";
  os << std::flush;
}

/// The report's stage times (io::CaptureReport::stage_seconds) as a table: seconds and frames/s.
void print_stage_times(std::ostream& os, const io::CaptureReport& q, int64_t frames) {
  if (q.stage_seconds.empty()) return;
  double sum = 0;
  os << "time: stage            seconds   frames/s\n";
  auto row = [&](const std::string& name, double sec) {
    os << "time: " << std::left << std::setw(16) << name << std::right << std::fixed << std::setprecision(3)
       << std::setw(9) << sec << std::setprecision(1) << std::setw(11) << (sec > 0 ? double(frames) / sec : 0.0)
       << "\n";
  };
  for (const auto& [name, sec] : q.stage_seconds) row(name, sec), sum += sec;
  row("outside stages", q.total_seconds - sum);
  row("total", q.total_seconds);
  os << std::defaultfloat << std::setprecision(6) << std::flush;
}

/// `smplcap capture --live`: each frame as it is returned (a progress line every 30), then the
/// counts, the latency and the rate; the per-frame latencies and cameras in <out>/live.tsv.
void run_live(const std::string& source, const std::string& out, nets::Hmr hmr, const body::SMPL& body,
              const video::LiveOptions& lo, bool quiet) {
  video::LiveCapture live(source, std::move(hmr), body, lo);
  fs::create_directories(out);
  std::ostringstream table;
  table << "frame\tlatency_s\ts\ttx\tty\n";
  video::LiveFrame f;
  while (live.next(f)) {
    table << f.index << "\t" << f.latency_s << "\t" << f.cameras[0].item<double>() << "\t" << f.cameras[1].item<double>()
          << "\t" << f.cameras[2].item<double>() << "\n";
    const auto s = live.stats();
    if (!quiet && s.returned % 30 == 0)
      std::cerr << "live: frame " << f.index << ", " << s.returned << " returned, " << s.dropped << " dropped, latency "
                << f.latency_s << " s, " << s.rate() << " frames/s\n";
  }
  const auto s = live.stats();
  const std::string tsv = (fs::path(out) / "live.tsv").string();
  write_file_atomically(tsv, table.str());
  std::cout << "live: " << s.arrived << " frames arrived at " << s.source_fps << " frames/s, " << s.returned
            << " returned, " << s.dropped << " dropped (the machine fell behind); latency mean " << s.latency_mean_s
            << " s, max " << s.latency_max_s << " s; " << s.rate() << " frames/s kept up with (window " << lo.window()
            << ", overlap " << lo.overlap() << ", " << lo.refine().iterations() << " iterations); per frame: " << tsv
            << "\n"
            << std::flush;
}
}  // namespace

void register_video_commands(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand("capture", "Video (+ OpenPose keypoints, or the built-in MoveNet detector) → refined per-frame SMPL motion (result.h5, motion.bvh, overlay.mp4, plots)");
  struct Args {
    std::string video, keypoints, checkpoint, model, out, manifest, shard, live;
    video::LiveOptions live_options;
    bool no_overlay = false, keep_left_right = false, strict = false, no_detection_check = false;
    std::string projection = "paper";
  };
  auto a = std::make_shared<Args>();
  // The capture options' defaults live once, in video::CaptureOptions and its RefineOptions: the
  // options below bind their fields, and CLI11 shows the defaults from there.
  auto opts = std::make_shared<video::CaptureOptions>();
  video::RefineOptions& r = opts->refine();
  auto person = std::make_shared<std::vector<double>>();
  cmd->add_option("--person", *person, "the person to follow: a box around them in the first frame, pixels (top-left corner x, y, width, height); default: the largest person (docs/video.md \"Which person\")")
      ->delimiter(',')
      ->expected(4)
      ->type_name("X,Y,W,H");
  auto* video_opt = cmd->add_option("VIDEO", a->video, "video file or folder of frame images");
  auto* manifest_opt = cmd->add_option(
      "--manifest", a->manifest,
      "capture many videos: a file naming one video per line ('#' comments; relative to its folder), each into "
      "<out>/<stem>/; complete folders (result.h5) are skipped, failures reported and skipped, a summary table "
      "printed and written to <out>/summary_<I>of<N>.tsv (docs/video.md \"A corpus\")");
  video_opt->excludes(manifest_opt);
  auto* live_opt = cmd->add_option("--live", a->live,
                                   "live capture: a camera device (0, 1, ...), a stream URL or a file read at its "
                                   "own frame rate; each frame's pose within a fixed latency from a sliding-window "
                                   "refinement (docs/video.md \"Live capture\")");
  live_opt->excludes(video_opt)->excludes(manifest_opt);
  video::LiveOptions& lv = a->live_options;
  cmd->add_option("--live-window", lv.window(), "with --live: frames per refinement window")->capture_default_str();
  cmd->add_option("--live-overlap", lv.overlap(), "with --live: frames a window keeps as the next one's context")
      ->capture_default_str();
  cmd->add_option("--live-iterations", lv.refine().iterations(), "with --live: SGD iterations per window")
      ->capture_default_str();
  cmd->add_option("--live-queue", lv.queue(), "with --live: frames that may wait; one arriving to a full queue is dropped (and counted)")
      ->capture_default_str();
  cmd->add_option("--live-rate", lv.rate(),
                  "with --live: frames/s a file is fed at (0 = its own; negative = as fast as processed, nothing dropped)")
      ->capture_default_str();
  cmd->add_option("--shard", a->shard,
                  "with --manifest: capture only videos i with i mod N = I (default: SLURM_ARRAY_TASK_ID/"
                  "SLURM_ARRAY_TASK_COUNT, else RANK/WORLD_SIZE, else 0/1)")
      ->type_name("I/N")
      ->needs(manifest_opt);
  cmd->add_option("--keypoints", a->keypoints,
                  "OpenPose output folder (*_keypoints.json, BODY_25 or COCO-18); without it the built-in MoveNet "
                  "detector finds the 2D keypoints");
  cmd->add_option("--detector", opts->detector(), "built-in detector when --keypoints is not given: lightning or thunder")
      ->capture_default_str();
  cmd->add_option("--models", opts->models_dir(), "folder of the detector's movenet-*.json/.bin (default $SMPLCAP_MODELS or ~/.cache/smplcap/models)");
  cmd->add_option("--checkpoint", a->checkpoint, "generator checkpoint")->required();
  cmd->add_option("--model", a->model, "SMPL model file (.pkl, .npz, .h5) or \"synthetic\" (the built-in model)")->required();
  cmd->add_option("--out", a->out, "output folder")->required();
  cmd->add_option("--height", r.height(), "subject height in metres (enables the height term, Eq. 16)");
  cmd->add_option("--tpose-frame", r.tpose_frame(), "frame where the subject holds a T-pose (default with --height: found in the 2D keypoints)");
  cmd->add_option("--iterations", r.iterations(), "SGD iterations per window")->capture_default_str();
  cmd->add_option("--lr", r.lr(), "SGD learning rate")->capture_default_str();
  cmd->add_option("--window", r.window(), "frames per window")->capture_default_str();
  cmd->add_option("--overlap", r.overlap(), "frames shared by consecutive windows (at most --window - 1)")->capture_default_str();
  cmd->add_option("--max-frames", opts->max_frames(), "use at most this many frames (0 = all)")->capture_default_str();
  cmd->add_option("--batch", r.encode_batch(), "frames per encoder batch")->capture_default_str();
  cmd->add_option("--projection", a->projection, "weak perspective: paper (Eq. 3: s*X + t) or hmr (s*(X + t))");
  cmd->add_flag("--recompute-weights", r.recompute_weights(), "recompute w_t every iteration");
  cmd->add_option("--fps", opts->fps(), "frame rate of the input (default: the video's; an image folder's is unknown, stored as 0, and the outputs use 30)");
  cmd->add_flag("--keep-left-right", a->keep_left_right,
                "use the 2D keypoints as given (default: frames that fit the single-frame prediction better with left "
                "and right swapped are swapped)");
  cmd->add_flag("--strict", a->strict,
                "refuse a video whose declared frames cannot all be decoded (default: capture the decoded ones and "
                "report the missing)");
  cmd->add_flag("--no-detection-check", a->no_detection_check,
                "use the 2D keypoints as given (default: a frame whose detection is partial, off-size or jumps against "
                "its neighbours is interpolated from them; docs/video.md)");
  cmd->add_flag("--no-overlay", a->no_overlay, "skip overlay.mp4 (motion.bvh and the plots are still written)");
  cmd->callback([a, opts, person, &global]() {
    const auto started = std::chrono::steady_clock::now();
    SMPLCAP_CHECK(!a->video.empty() || !a->manifest.empty() || !a->live.empty(), ConfigError,
                  "capture: give a VIDEO (a file or a folder of frames), --manifest LIST or --live SOURCE");
    SMPLCAP_CHECK(a->manifest.empty() || a->keypoints.empty(), ConfigError,
                  "capture: --keypoints is for one VIDEO; with --manifest the built-in detector finds each video's keypoints");
    const auto projection = camera::projection_from_name(a->projection, "--projection");
    SMPLCAP_CHECK(opts->detector() == "lightning" || opts->detector() == "thunder", ConfigError,
                  "--detector must be lightning or thunder, got ", opts->detector());
    auto hmr = nets::HmrImpl::load(a->checkpoint);
    body::SMPL body = body::load_body_model(a->model);  // a file or "synthetic", as train and make-synthetic-data
    video::CaptureOptions o = *opts;
    o.track().person(*person);
    o.refine()
        .overlap(std::min(o.refine().overlap(), o.refine().window() - 1))
        .projection(projection)
        .progress(!global.quiet);
    o.model_path(a->model).fix_left_right(!a->keep_left_right).strict(a->strict);
    o.check().enabled(!a->no_detection_check);
    const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (!a->live.empty()) {
      video::LiveOptions lo = a->live_options;
      const int64_t iterations = lo.refine().iterations();
      lo.refine(o.refine()).detector(o.detector()).models_dir(o.models_dir()).min_score(o.min_score()).max_frames(o.max_frames());
      lo.refine().iterations(iterations);
      run_live(a->live, a->out, nets::Hmr(hmr), body, lo, global.quiet);
      return;
    }
    if (!a->manifest.empty()) {
      mocap::CorpusOptions corpus;
      corpus.capture(o).shard(a->shard);
      corpus.folder().outputs().model(a->model).write_overlay(!a->no_overlay);
      const auto summary = mocap::capture_manifest(a->manifest, a->out, nets::Hmr(hmr), body, corpus);
      std::cout << summary.to_text() << "summary: " << summary.summary_file << "\n" << std::flush;
      SMPLCAP_CHECK(summary.count("failed") == 0, IoError, summary.count("failed"), " of ", summary.entries.size(),
                    " videos failed (the others were captured): see ", summary.summary_file);
      return;
    }
    auto result = video::capture(a->video, a->keypoints, nets::Hmr(hmr), body, o);
    if (!result.report.stage_seconds.empty()) {
      result.report.stage_seconds.insert(result.report.stage_seconds.begin(), {"load", load_s});
      result.report.total_seconds += load_s;
    }
    // The capture folder: result.h5, the loss plot and the motion outputs (mocap/capture_folder.h).
    mocap::CaptureFolderOptions folder;
    folder.outputs().model(a->model).write_overlay(!a->no_overlay);
    const auto written = mocap::write_capture_folder(result, a->video, a->out, folder);
    result.report = written.report;  // with the world quality and its warnings
    print_capture_report(std::cout, result);
    print_stage_times(std::cout, written.report, result.num_frames());
  });
}

}  // namespace smplcap::cli
