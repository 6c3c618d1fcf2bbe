// SPDX-License-Identifier: BSD-3-Clause
// Motion-capture output subcommands: export-bvh, fuse, compare, motion-outputs (docs/outputs.md).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/mocap/compare.h"
#include "smplcap/mocap/export.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/mocap/fuse.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/mocap/outputs.h"
#include "smplcap/render/overlay.h"
#include "smplcap/render/plot.h"
#include "smplcap/view/page.h"

namespace smplcap::cli {

namespace {
struct ExportArgs {
  std::string result, out, model, order = "ZXY", unit = "cm", up = "body";
  double focal = 0;
  int precision = 6;
};
struct AnimExportArgs {
  std::string result, out, model, format, rest_pose = "smpl", naming = "smpl", unit, order = "ZXY", up = "body", blender;
  double fps = 0, focal = 0;
  int precision = 6;
  bool no_pose_correctives = false;
};
struct ViewArgs {
  std::string dir, out, model, npm_dir, video, up = "body";
};
struct FuseArgs {
  std::vector<std::string> inputs;
  std::vector<double> weights;
  std::vector<int64_t> offsets;
  std::string out, model;
  int64_t reference = 0;
};
struct CompareArgs {
  std::string result, reference, model, out, joint = "right_wrist";
  std::vector<std::string> measures;
  double max_offset = 5, ref_unit = 0, focal = 0;
  std::optional<double> offset;  // a known time offset (s); none: searched
  std::string align = "heading", up = "body";
};
struct OutputsArgs {
  std::string result, video, out, model, order = "ZXY", unit = "cm";
  bool no_overlay = false, png = false;
  int64_t max_frames = 0;
};
}  // namespace

void register_mocap_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto a = std::make_shared<ExportArgs>();
    auto* cmd = app.add_subcommand("export-bvh", "Write a capture result's motion as BVH (SMPL skeleton, root motion)");
    cmd->add_option("RESULT", a->result, "capture result (.h5)")->required();
    cmd->add_option("OUT", a->out, "output .bvh")->required();
    cmd->add_option("--order", a->order, "Euler order of the rotation channels")->capture_default_str();
    cmd->add_option("--unit", a->unit, "cm or m")->capture_default_str();
    cmd->add_option("--model", a->model, "body model file (default: the one the result names, else synthetic)");
    cmd->add_option("--focal", a->focal, "focal length (px) for the root depth; 0 = max(image width, height)")
        ->capture_default_str();
    cmd->add_option("--precision", a->precision, "decimals")->capture_default_str();
    cmd->add_option("--up", a->up, "the vertical: body (estimated from the standing subject) or camera (level)")
        ->check(CLI::IsMember({"body", "camera"}))
        ->capture_default_str();
    cmd->callback([a]() {
      io::CaptureResult r = io::read_capture_result(a->result);
      body::SMPL model = mocap::load_result_model(r, a->model);
      const io::Bvh b = mocap::write_result_bvh(model, r, a->out, mocap::BvhExportOptions().order(a->order).unit(a->unit),
                                                mocap::RootMotionOptions().focal(a->focal).up(a->up),
                                                io::BvhWriteOptions().precision(a->precision));
      std::cout << a->out << ": " << b.joints.size() << " joints, " << b.num_frames << " frames at " << 1.0 / b.frame_time
                << " fps" << std::endl;
    });
  }
  {
    auto a = std::make_shared<AnimExportArgs>();
    auto* cmd = app.add_subcommand(
        "export", "Write a capture result's motion for animation tools: glb (mesh, skin, animation), retargeting BVH, "
                  "or FBX through Blender (docs/outputs.md)");
    cmd->add_option("RESULT", a->result, "capture result (.h5), one camera or fused")->required();
    cmd->add_option("--out", a->out, "output file (.glb, .bvh, .fbx)")->required();
    cmd->add_option("--format", a->format, "glb, bvh or fbx (default: from --out's extension)");
    cmd->add_option("--rest-pose", a->rest_pose, "BVH rest pose: smpl or tpose (arms level)")->capture_default_str();
    cmd->add_option("--naming", a->naming, "bone names: smpl or mixamo")->capture_default_str();
    cmd->add_option("--unit", a->unit, "cm or m (default: cm for BVH, m for glb/fbx)");
    cmd->add_option("--fps", a->fps, "frame rate of the file, resampled with slerp (0 = the clip's)")->capture_default_str();
    cmd->add_option("--order", a->order, "BVH Euler order of the rotation channels")->capture_default_str();
    cmd->add_option("--precision", a->precision, "BVH decimals")->capture_default_str();
    cmd->add_option("--model", a->model, "body model file (default: the one the result names, else synthetic)");
    cmd->add_option("--focal", a->focal, "focal length (px) for the root depth; 0 = max(image width, height)")
        ->capture_default_str();
    cmd->add_option("--up", a->up, "the vertical: body or camera")->capture_default_str();
    cmd->add_option("--blender", a->blender, "FBX: the Blender executable (default: $SMPLCAP_BLENDER, else blender on PATH)");
    cmd->add_flag("--no-pose-correctives", a->no_pose_correctives,
                  "glb/FBX: leave out SMPL's pose-corrective blend shapes (207 morph targets; ~17 MB for SMPL's mesh)");
    cmd->callback([a]() {
      io::CaptureResult r = io::read_capture_result(a->result);
      body::SMPL model = a->model.empty() ? mocap::load_result_model(r)  // the result's own, or a clear error
                                           : body::load_body_model(a->model, 10, c10::kDouble);  // checked by export_result
      const mocap::ExportSummary s = mocap::export_result(
          model, r, a->out,
          mocap::ExportOptions().format(a->format).rest_pose(a->rest_pose).naming(a->naming).unit(a->unit).fps(a->fps)
              .order(a->order).precision(a->precision).root(mocap::RootMotionOptions().focal(a->focal).up(a->up))
              .blender(a->blender).pose_correctives(!a->no_pose_correctives));
      std::cout << s.path << ": " << s.format << ", " << s.num_frames << " frames at " << s.fps << " fps" << std::endl;
    });
  }
  {
    auto a = std::make_shared<ViewArgs>();
    auto* cmd = app.add_subcommand("view", "Write one self-contained HTML page to look at a capture: the mesh in 3D over the "
                                           "floor with the root's path, the overlay video, a time slider, the plots");
    cmd->add_option("DIR", a->dir, "capture folder (result.h5, overlay.mp4, *.png) or a result .h5")->required();
    cmd->add_option("--out", a->out, "the page (default: DIR/view.html)");
    cmd->add_option("--model", a->model, "body model file (default: the one the result names, else synthetic)");
    cmd->add_option("--video", a->video, "video shown beside the mesh (default: the folder's overlay.mp4/.avi)");
    cmd->add_option("--npm-dir", a->npm_dir, "folder holding node_modules/three (default: $SMPLCAP_NPM_DIR, else ~/.cache/smplcap/npm)");
    cmd->add_option("--up", a->up, "the vertical: body or camera")->capture_default_str();
    cmd->callback([a]() {
      const std::string p = view::write_folder_page(
          a->dir, a->out, a->model,
          view::PageOptions().npm_dir(a->npm_dir).video(a->video).root(mocap::RootMotionOptions().up(a->up)));
      std::cout << p << std::endl;
    });
  }
  {
    auto a = std::make_shared<FuseArgs>();
    auto* cmd = app.add_subcommand("fuse", "Fuse capture results of several cameras (rotation averaging)");
    cmd->add_option("RESULTS", a->inputs, "capture results (.h5), two or more")->required()->expected(2, 64);
    cmd->add_option("--weights", a->weights, "one weight per result (default: equal)")->delimiter(',');
    cmd->add_option("--offsets", a->offsets, "per result: its frame matching the reference's frame 0 minus 0")->delimiter(',');
    cmd->add_option("--reference", a->reference, "index of the reference camera")->capture_default_str();
    cmd->add_option("--out", a->out, "fused result (.h5)")->required();
    cmd->add_option("--model", a->model, "body model file (default: the one the first result names, else synthetic)");
    cmd->callback([a]() {
      std::vector<io::CaptureResult> rs;
      for (const auto& p : a->inputs) rs.push_back(io::read_capture_result(p));
      body::SMPL model = mocap::load_result_model(rs[0], a->model);
      const mocap::FuseResult f = mocap::fuse_results(
          model, rs, mocap::FuseOptions().weights(a->weights).frame_offsets(a->offsets).reference(a->reference));
      io::write_capture_result(a->out, f.result);
      std::cout << a->out << ": " << f.num_frames << " frames fused from " << rs.size() << " results" << std::endl;
    });
  }
  {
    auto a = std::make_shared<CompareArgs>();
    auto* cmd = app.add_subcommand("compare", "Compare a capture result with a reference mocap BVH (paper Section 3)");
    cmd->add_option("RESULT", a->result, "capture result (.h5)")->required();
    cmd->add_option("REFERENCE", a->reference, "reference motion (.bvh)")->required();
    cmd->add_option("--joint", a->joint, "joint whose height is measured")->capture_default_str();
    cmd->add_option("--measure", a->measures, "height and/or knee_angle (default both)");
    cmd->add_option("--max-offset", a->max_offset, "largest time offset searched (s)")->capture_default_str();
    cmd->add_option("--offset", a->offset,
                    "a known time offset in seconds (ours at t is the reference at t + S), used instead of the "
                    "search; e.g. 0 for clips that start together")
        ->type_name("S");
    cmd->add_option("--ref-unit", a->ref_unit, "metres per reference unit (0 = guess cm/m)")->capture_default_str();
    cmd->add_option("--focal", a->focal, "focal length (px) for our root depth; 0 = max(W, H)")->capture_default_str();
    cmd->add_option("--model", a->model, "body model file");
    cmd->add_option("--align", a->align, "world alignment before the 3D metrics: heading (turn about the vertical + "
                                         "horizontal shift, least squares) or none")
        ->check(CLI::IsMember({"heading", "none"}))
        ->capture_default_str();
    cmd->add_option("--up", a->up, "our vertical: body (estimated from the standing subject) or camera (level)")
        ->check(CLI::IsMember({"body", "camera"}))
        ->capture_default_str();
    cmd->add_option("--out", a->out, "folder for comparison.txt, comparison.json and one figure per measure");
    cmd->callback([a]() {
      io::CaptureResult r = io::read_capture_result(a->result);
      body::SMPL model = mocap::load_result_model(r, a->model);
      io::Bvh ref = io::read_bvh(a->reference);
      mocap::CompareOptions o;
      o.joint(a->joint).max_offset_s(a->max_offset).reference_unit(a->ref_unit).align(a->align);
      o.root(mocap::RootMotionOptions().focal(a->focal).up(a->up));
      if (!a->measures.empty()) o.measures(a->measures);
      if (a->offset) {
        SMPLCAP_CHECK(std::isfinite(*a->offset), ConfigError, "--offset must be a finite number of seconds, got ", *a->offset);
        o.time_offset_s(*a->offset);
      }
      mocap::Comparison c = mocap::compare_to_reference(model, r, ref, o);
      std::cout << c.to_text();
      if (!a->out.empty()) {
        mocap::write_comparison(c, a->out);
        std::cout << "written to " << a->out << std::endl;
      }
    });
  }
  {
    auto a = std::make_shared<OutputsArgs>();
    auto* cmd = app.add_subcommand("motion-outputs", "Write motion.bvh, overlay.mp4 and plots for a capture result");
    cmd->add_option("RESULT", a->result, "capture result (.h5)")->required();
    cmd->add_option("--video", a->video, "the video or frame folder the result came from (default: grey frames)");
    cmd->add_option("--out", a->out, "output folder")->required();
    cmd->add_option("--model", a->model, "body model file");
    cmd->add_option("--order", a->order, "BVH Euler order")->capture_default_str();
    cmd->add_option("--unit", a->unit, "BVH unit: cm or m")->capture_default_str();
    cmd->add_flag("--no-overlay", a->no_overlay, "skip the overlay video");
    cmd->add_flag("--png", a->png, "also write the overlay frames as PNG (OUT/overlay_frames)");
    cmd->add_option("--max-frames", a->max_frames, "overlay at most this many frames (0 = all)")->capture_default_str();
    cmd->callback([a]() {
      mocap::MotionOutputOptions o;
      o.model(a->model).write_overlay(!a->no_overlay);
      o.bvh(mocap::BvhExportOptions().order(a->order).unit(a->unit));
      o.overlay(mocap::OverlayOptions().max_frames(a->max_frames).png_dir(a->png ? a->out + "/overlay_frames" : ""));
      mocap::MotionOutputs w = mocap::write_motion_outputs(io::read_capture_result(a->result), a->video, a->out, o);
      if (!w.bvh.empty()) std::cout << w.bvh << "\n";
      if (!w.overlay.empty()) std::cout << w.overlay << "\n";
      for (const auto& p : w.plots) std::cout << p << "\n";
    });
  }
}

}  // namespace smplcap::cli
