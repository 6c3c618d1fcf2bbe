// SPDX-License-Identifier: BSD-3-Clause
// The capture folder (mocap/capture_folder.h).
#include "smplcap/mocap/capture_folder.h"

#include <filesystem>

#include "smplcap/core/log.h"
#include "smplcap/video/plots.h"

namespace smplcap::mocap {

namespace fs = std::filesystem;

CaptureFolder write_capture_folder(const io::CaptureResult& result, const std::string& video_or_frames,
                                   const std::string& dir, const CaptureFolderOptions& o) {
  fs::create_directories(dir);
  CaptureFolder w;
  w.result = (fs::path(dir) / "result.h5").string();
  io::write_capture_result(w.result, result);
  bool has_loss = false;
  for (const auto& [name, t] : result.loss) has_loss = has_loss || (t.defined() && t.numel() > 0);
  if (o.write_loss_plot() && has_loss) {
    w.loss_plot = (fs::path(dir) / "loss_curves.png").string();
    video::write_loss_plot(w.loss_plot, result.loss);
  }
  log_info("wrote ", w.result, " (", result.num_frames(), " frames, 2D keypoints from ",
           result.keypoints_source.empty() ? std::string("-") : result.keypoints_source, ")",
           w.loss_plot.empty() ? std::string() : " and " + w.loss_plot);
  // The motion outputs from the result in memory (not read back from result.h5).
  w.outputs = write_motion_outputs(result, video_or_frames, dir, o.outputs());
  log_info("wrote ", w.outputs.bvh, w.outputs.overlay.empty() ? std::string() : " and " + w.outputs.overlay, " and ",
           w.outputs.plots.size(), " plots");
  return w;
}

}  // namespace smplcap::mocap
