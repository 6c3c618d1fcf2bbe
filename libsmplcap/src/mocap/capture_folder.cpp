// SPDX-License-Identifier: BSD-3-Clause
// The capture folder (mocap/capture_folder.h).
#include "smplcap/mocap/capture_folder.h"

#include <chrono>
#include <filesystem>

#include "smplcap/core/log.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/video/plots.h"

namespace smplcap::mocap {

namespace fs = std::filesystem;

CaptureFolder write_capture_folder(const io::CaptureResult& result, const std::string& video_or_frames,
                                   const std::string& dir, const CaptureFolderOptions& o) {
  const auto started = std::chrono::steady_clock::now();
  fs::create_directories(dir);
  CaptureFolder w;
  w.result = (fs::path(dir) / "result.h5").string();
  bool has_loss = false;
  for (const auto& [name, t] : result.loss) has_loss = has_loss || (t.defined() && t.numel() > 0);
  if (o.write_loss_plot() && has_loss) {
    w.loss_plot = (fs::path(dir) / "loss_curves.png").string();
    video::write_loss_plot(w.loss_plot, result.loss);
  }
  // The motion outputs from the result in memory (not read back from result.h5).
  w.outputs = write_motion_outputs(result, video_or_frames, dir, o.outputs());
  log_info("wrote ", w.outputs.bvh, w.outputs.overlay.empty() ? std::string() : " and " + w.outputs.overlay, " and ",
           w.outputs.plots.size(), " plots", w.loss_plot.empty() ? std::string() : " and " + w.loss_plot);
  // result.h5 last: a folder with it is complete (the corpus runner's test), and it records the
  // outputs' time. A copy shares the tensors; only the report differs.
  io::CaptureResult timed = result;
  if (o.assess_world()) {
    WorldOptions wo = o.world();
    if (wo.focal() <= 0) wo.focal(o.outputs().root().focal());
    const size_t before = timed.report.warnings.size();
    assess_world(load_result_model(result, o.outputs().model()), timed, wo);
    for (size_t i = before; i < timed.report.warnings.size(); ++i) log_warning(dir, ": ", timed.report.warnings[i]);
    w.contacts = timed.contacts;
  }
  w.report = timed.report;
  if (!w.report.stage_seconds.empty() || w.report.total_seconds > 0) {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    w.report.stage_seconds.emplace_back("world motion", w.outputs.world_seconds);
    w.report.stage_seconds.emplace_back("outputs", wall - w.outputs.world_seconds);
    w.report.total_seconds += wall;
    timed.report = w.report;
  }
  io::write_capture_result(w.result, timed);
  log_info("wrote ", w.result, " (", result.num_frames(), " frames, 2D keypoints from ",
           result.keypoints_source.empty() ? std::string("-") : result.keypoints_source, ")");
  return w;
}

}  // namespace smplcap::mocap
