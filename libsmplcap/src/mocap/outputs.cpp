// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/mocap/outputs.h"

#include <torch/types.h>

#include <chrono>
#include <filesystem>
#include <optional>

#include "smplcap/body/joint_sets.h"
#include "smplcap/camera/crop.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/core/progress.h"
#include "smplcap/mocap/compare.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/frames.h"
#include "smplcap/io/image.h"
#include "smplcap/io/video_writer.h"
#include "smplcap/render/overlay.h"
#include "smplcap/render/plot.h"
#include "smplcap/render/rasterizer.h"

namespace fs = std::filesystem;

namespace smplcap::mocap {

namespace {
constexpr double kBigFocal = 1e5;  // px: a pinhole this long is a weak-perspective camera to < 0.01 px

// Model-frame vertices of frame k [V, 3].
at::Tensor frame_vertices(const body::SMPL& model, const io::CaptureResult& r, int64_t k) {
  body::SMPLInput in;
  in.pose = r.poses.narrow(0, k, 1).to(model.dtype());
  in.betas = (r.betas.size(0) == 1 ? r.betas : r.betas.narrow(0, k, 1)).to(model.dtype());
  body::SMPLOutputOptions what;
  what.keypoints(false);
  what.transforms(false);
  return model.forward(in, what).vertices[0].to(torch::kDouble);
}

at::Tensor uniform_colors(int64_t F, const std::vector<double>& c) {
  SMPLCAP_CHECK(c.size() == 3, ConfigError, "overlay: color should have 3 values, got ", c.size());
  return torch::tensor(c, torch::kFloat).view({1, 3}).expand({F, 3}).contiguous();
}

// Side view: world-frame vertices seen from +x (camera y down), fixed framing (2.4 m tall) about `centre`.
at::Tensor side_view(const at::Tensor& verts_world, const at::Tensor& faces, const at::Tensor& colors,
                     const at::Tensor& centre, int size) {
  at::Tensor M = torch::tensor({0.0, 0.0, -1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 0.0}, torch::kDouble).view({3, 3});
  const double f = 4.0 * size, dist = f * 2.4 / size;
  at::Tensor p = torch::matmul(verts_world - centre, M.t()) + torch::tensor({0.0, 0.0, dist}, torch::kDouble);
  render::PinholeCamera cam{f, f, size / 2.0, size / 2.0};
  at::Tensor bg = torch::full({size, size, 3}, 235, torch::kUInt8);
  return render::render_mesh(bg, p, faces, colors, cam).image;
}
}  // namespace

OverlayFrame render_overlay_frame(const body::SMPL& model, const io::CaptureResult& result, int64_t k,
                                  const at::Tensor& image_in, const OverlayOptions& o) {
  const io::CaptureResult r = result.to(torch::kDouble);
  SMPLCAP_CHECK(k >= 0 && k < r.num_frames(), ConfigError, "overlay: frame ", k, " out of range [0, ", r.num_frames(), ")");
  SMPLCAP_CHECK(o.alpha() >= 0 && o.alpha() <= 1, ConfigError, "overlay: alpha should be in [0, 1], got ", o.alpha());
  at::Tensor image = image_in;
  if (!image.defined()) {
    SMPLCAP_CHECK(r.image_width > 0 && r.image_height > 0, ConfigError,
                  "overlay: no frame given and the result has no image size");
    image = torch::full({r.image_height, r.image_width, 3}, 96, torch::kUInt8);
  }
  SMPLCAP_CHECK(image.dim() == 3 && image.size(2) == 3 && image.scalar_type() == torch::kUInt8, ConfigError,
                "overlay: image should be [H, W, 3] uint8, got ", image.sizes());
  const int64_t H = image.size(0), W = image.size(1);
  at::Tensor A;
  if (r.crop_to_image.defined()) {
    A = r.crop_to_image[k];
  } else {
    A = camera::whole_image_crop_to_image(W, H);
  }
  const double s = r.cameras[k][0].item<double>();
  at::Tensor t = r.cameras[k].narrow(0, 1, 2);
  if (r.projection == "hmr") t = t * s;
  const double a = std::sqrt(std::abs(torch::linalg_det(A.narrow(1, 0, 2)).item<double>()));
  at::Tensor p0 = torch::matmul(A.narrow(1, 0, 2), t) + A.select(1, 2);
  const double cx = 0.5 * static_cast<double>(W), cy = 0.5 * static_cast<double>(H);
  const double Z = kBigFocal / (a * s);
  at::Tensor V = frame_vertices(model, r, k);
  at::Tensor off = torch::stack({(p0[0] - cx) / (a * s), (p0[1] - cy) / (a * s), torch::tensor(Z, torch::kDouble)});
  at::Tensor faces = model.faces().to(torch::kCPU);
  at::Tensor colors = uniform_colors(faces.size(0), o.color());
  render::PinholeCamera cam{kBigFocal, kBigFocal, cx, cy};
  render::RenderOutput ro = render::render_mesh(image, V + off, faces, colors, cam);
  at::Tensor mask = ro.face_index >= 0;
  at::Tensor blend = (o.alpha() * ro.image.to(torch::kFloat) + (1 - o.alpha()) * image.to(torch::kFloat)).round().to(torch::kUInt8);
  OverlayFrame out;
  out.mask = mask;
  out.image = torch::where(mask.unsqueeze(2), blend, image);
  return out;
}

std::string write_overlay_video(const body::SMPL& model, const io::CaptureResult& result, const std::string& frames,
                                const std::string& out_path, const OverlayOptions& o) {
  const io::CaptureResult r = result.to(torch::kDouble);  // once: render_overlay_frame's conversion is then free
  r.validate(r.source.empty() ? "overlay" : r.source);
  // The frames by the result's frame numbers (io::FrameReader, random access); none: grey frames.
  std::optional<io::FrameReader> src;
  if (!frames.empty()) src.emplace(frames);
  auto frame_at = [&](int64_t index) {
    at::Tensor img;
    if (src && src->seek(index) && src->next(img)) return img;
    return at::Tensor();
  };
  const int64_t n = o.max_frames() > 0 ? std::min(o.max_frames(), r.num_frames()) : r.num_frames();
  WorldMotion w = world_motion(model, r);
  at::Tensor faces = model.faces().to(torch::kCPU);
  at::Tensor side_colors = render::part_colors(model.lbs_weights().to(torch::kCPU), faces);
  if (!o.png_dir().empty()) fs::create_directories(o.png_dir());
  io::VideoWriter writer(out_path, r.frame_rate());
  Progress progress("overlay", n, "frame");
  int64_t missing = 0, first_missing = -1;  // result frames the video or folder does not have
  for (int64_t k = 0; k < n; ++k) {
    const int64_t fi = r.frame_index[k].item<int64_t>();
    at::Tensor img = frame_at(fi);
    if (!frames.empty() && !img.defined() && missing++ == 0) first_missing = fi;
    OverlayFrame of = render_overlay_frame(model, r, k, img, o);
    at::Tensor composed = of.image;
    if (o.side_view()) {
      body::SMPLInput in;
      in.pose = w.poses.narrow(0, k, 1).to(model.dtype());
      in.betas = w.betas.to(model.dtype());
      in.transl = w.transl.narrow(0, k, 1).to(model.dtype());
      body::SMPLOutputOptions what;
      what.keypoints(false);
      what.transforms(false);
      at::Tensor vw = model.forward(in, what).vertices[0].to(torch::kDouble);
      at::Tensor centre = torch::stack({w.joints[k][0][0], torch::tensor(1.0, torch::kDouble), w.joints[k][0][2]});
      const int size = static_cast<int>(composed.size(0));
      composed = torch::cat({composed, side_view(vw, faces, side_colors, centre, size)}, 1);
    }
    // Even sizes for H.264.
    composed = composed.narrow(0, 0, composed.size(0) / 2 * 2).narrow(1, 0, composed.size(1) / 2 * 2).contiguous();
    if (!o.png_dir().empty()) {
      char name[32];
      std::snprintf(name, sizeof(name), "frame_%06lld.png", static_cast<long long>(fi));
      io::write_image((fs::path(o.png_dir()) / name).string(), composed);
    }
    writer.write(composed);
    progress.advance();
  }
  progress.finish();
  if (missing > 0)
    log_warning("overlay: ", frames, " has no frame ", first_missing, " and ", missing - 1, " more of the result's ", n,
                " frames (a shorter video?); those overlay frames are drawn on grey");
  return writer.close();  // renamed onto its final name (.avi without an MP4 encoder)
}

MotionOutputs write_motion_outputs(const io::CaptureResult& result, const std::string& video_or_frames,
                                   const std::string& out_dir, const MotionOutputOptions& o) {
  const io::CaptureResult r = result.to(torch::kDouble);
  r.validate(r.source.empty() ? "motion outputs" : r.source);
  if (!(r.fps > 0))
    log_warning("motion outputs: ", r.source.empty() ? std::string("the result") : r.source,
                " has no frame rate (fps 0); motion.bvh, the plots and the overlay use ", r.frame_rate(), " fps");
  body::SMPL model = load_result_model(r, o.model());
  fs::create_directories(out_dir);
  MotionOutputs out;
  if (o.write_bvh()) {
    out.bvh = (fs::path(out_dir) / "motion.bvh").string();
    write_result_bvh(model, r, out.bvh, o.bvh(), o.root(), o.bvh_text());
  }
  if (o.write_plots()) {
    const auto t0 = std::chrono::steady_clock::now();
    WorldMotion w = world_motion(model, r, o.root());
    out.world_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    at::Tensor t = r.frame_index.to(torch::kDouble) / r.frame_rate();
    const auto& names = body::smpl_joint_names();
    auto save = [&](const std::string& name, const at::Tensor& img) {
      const std::string p = (fs::path(out_dir) / name).string();
      io::write_image(p, img);
      out.plots.push_back(p);
    };
    save("trajectories.png", render::plot_trajectories(t, w.joints, {0, 20, 21, 7, 8}, names,
                                                       render::PlotOptions().height(900).title("joint position (m, world)")));
    const at::Tensor lsp = body::lsp14_from_smpl(w.joints, w.keypoints).to(torch::kDouble);
    const double floor = lowest_ankle(lsp);
    save("wrist_height.png",
         render::plot_curves(t, {joint_height_cm(lsp, "right_wrist", floor), joint_height_cm(lsp, "left_wrist", floor)},
                             {"right wrist", "left wrist"},
                             render::PlotOptions().title("wrist height above the lowest ankle").ylabel("cm")));
    save("knee_angle.png", render::plot_curves(t, {knee_angle_deg(lsp, true), knee_angle_deg(lsp, false)},
                                               {"right knee", "left knee"},
                                               render::PlotOptions().title("knee angle (0 = straight)").ylabel("deg")));
  }
  if (o.write_overlay()) {
    out.overlay = write_overlay_video(model, r, video_or_frames, (fs::path(out_dir) / "overlay.mp4").string(), o.overlay());
  }
  return out;
}

}  // namespace smplcap::mocap
