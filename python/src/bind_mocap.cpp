// SPDX-License-Identifier: BSD-3-Clause
// smplcap.mocap (+ eval comparison): motion outputs (mocap/motion.h, fuse.h, outputs.h,
// mocap/compare.h) of smplcap.io.CaptureResult (bound in bind_io.cpp; every `result`
// argument also takes a path or a dict, as_capture_result). The friendly wrappers smplcap.bvh /
// smplcap.fuse live in Python.
#include <torch/types.h>

#include "bind.h"
#include "smplcap/core/error.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/mocap/capture_folder.h"
#include "smplcap/mocap/compare.h"
#include "smplcap/mocap/export.h"
#include "smplcap/io/bvh.h"
#include "smplcap/mocap/fuse.h"
#include "smplcap/mocap/motion.h"
#include "smplcap/mocap/outputs.h"
#include "smplcap/mocap/world.h"
#include "smplcap/view/page.h"

namespace smplcap::python {

namespace {
at::Tensor opt_tensor(const py::object& o, const char* name) { return o.is_none() ? at::Tensor() : to_tensor(o, name); }

/// The motion-output options of write_motion_outputs and write_capture_folder.
mocap::MotionOutputOptions motion_output_options(const std::string& model, const std::string& order,
                                                 const std::string& unit, bool overlay, int64_t max_frames) {
  mocap::MotionOutputOptions o;
  o.model(model).write_overlay(overlay).bvh(mocap::BvhExportOptions().order(order).unit(unit));
  o.overlay(mocap::OverlayOptions().max_frames(max_frames));
  return o;
}
void motion_outputs_to_dict(const mocap::MotionOutputs& w, py::dict& d) {
  d["bvh"] = w.bvh;
  d["overlay"] = w.overlay;
  d["plots"] = w.plots;
}

/// Synthetic captures and the world motion (mocap/motion.h).
void bind_motion(py::module_& m) {
  m.def(
      "synthetic_result",
      [](const body::SMPL& model, py::object poses, py::object betas, py::object transl, double focal, int64_t width,
         int64_t height, double yaw_deg, double distance, double camera_height, double fps, double pitch_deg) {
        return mocap::synthetic_capture_result(
            model, to_tensor(poses, "poses").to(torch::kDouble), to_tensor(betas, "betas").to(torch::kDouble),
            to_tensor(transl, "transl").to(torch::kDouble),
            mocap::SyntheticCameraOptions().focal(focal).width(width).height(height).yaw_deg(yaw_deg).distance(distance)
                .camera_height(camera_height).fps(fps).pitch_deg(pitch_deg));
      },
      py::arg("body"), py::arg("poses"), py::arg("betas"), py::arg("transl"), py::arg("focal") = 1000.0,
      py::arg("width") = 640, py::arg("height") = 480, py::arg("yaw_deg") = 0.0, py::arg("distance") = 4.0,
      py::arg("camera_height") = 1.0, py::arg("fps") = 30.0, py::arg("pitch_deg") = 0.0,
      "The capture result (smplcap.io.CaptureResult, float64) a perfect weak-perspective fit of a world motion\n"
      "(poses [T,72], betas [1|T,10], transl [T,3], y up) gives in a camera yaw_deg around the vertical,\n"
      "tilted down by pitch_deg.");
  m.def("synthetic_camera_rotation",
        [](double yaw_deg, double pitch_deg) {
          return mocap::synthetic_camera_rotation(mocap::SyntheticCameraOptions().yaw_deg(yaw_deg).pitch_deg(pitch_deg));
        },
        py::arg("yaw_deg") = 0.0, py::arg("pitch_deg") = 0.0, "World→camera rotation [3, 3] of synthetic_result's camera.");
  m.def(
      "world_motion",
      [](const body::SMPL& model, const py::object& r, double focal, bool ground, bool center, const std::string& up) {
        mocap::WorldMotion w = mocap::world_motion(
            model, as_capture_result(r), mocap::RootMotionOptions().focal(focal).ground(ground).center(center).up(up));
        py::dict d;
        d["poses"] = w.poses;
        d["betas"] = w.betas;
        d["transl"] = w.transl;
        d["joints"] = w.joints;
        d["keypoints"] = w.keypoints;
        d["camera_translation"] = w.camera_translation;
        d["focal"] = w.focal;
        d["floor"] = w.floor;
        d["metric"] = w.metric;
        d["fps"] = w.fps;
        d["up"] = w.up;
        d["tilt_deg"] = w.tilt_deg;
        d["up_frames"] = w.up_frames;
        d["shape_frame"] = w.shape_frame;
        return d;
      },
      py::arg("body"), py::arg("result"), py::arg("focal") = 0.0, py::arg("ground") = true, py::arg("center") = true,
      py::arg("up") = "body",
      "Root motion of a capture result in the world frame (y up, floor y = 0): dict of poses, betas, transl, joints, ...\n"
      "up: 'body' estimates the vertical from the standing subject (a tilted camera corrected: tilt_deg,\n"
      "up_frames), 'camera' takes the camera as level.");
}

/// SMPL motion → BVH (io/bvh.h, mocap/motion.h).
void bind_bvh(py::module_& m) {
  m.def(
      "smpl_motion_to_bvh_text",
      [](const body::SMPL& model, py::object betas, py::object poses, py::object transl, double fps, const std::string& order,
         const std::string& unit, int precision) {
        io::Bvh b = mocap::smpl_motion_to_bvh(model, to_tensor(betas, "betas"), to_tensor(poses, "poses"), opt_tensor(transl, "transl"),
                                              mocap::BvhExportOptions().fps(fps).order(order).unit(unit));
        return io::format_bvh(b, io::BvhWriteOptions().precision(precision));
      },
      py::arg("body"), py::arg("betas"), py::arg("poses"), py::arg("transl") = py::none(), py::arg("fps") = 30.0,
      py::arg("order") = "ZXY", py::arg("unit") = "cm", py::arg("precision") = 6, "SMPL motion → BVH text.");
  m.def(
      "write_smpl_bvh",
      [](const std::string& path, const body::SMPL& model, py::object betas, py::object poses, py::object transl, double fps,
         const std::string& order, const std::string& unit, int precision) {
        io::Bvh b = mocap::smpl_motion_to_bvh(model, to_tensor(betas, "betas"), to_tensor(poses, "poses"), opt_tensor(transl, "transl"),
                                              mocap::BvhExportOptions().fps(fps).order(order).unit(unit));
        io::write_bvh(b, path, io::BvhWriteOptions().precision(precision));
      },
      py::arg("path"), py::arg("body"), py::arg("betas"), py::arg("poses"), py::arg("transl") = py::none(),
      py::arg("fps") = 30.0, py::arg("order") = "ZXY", py::arg("unit") = "cm", py::arg("precision") = 6,
      "Writes SMPL motion (betas [1|T,10], poses [T,72], transl [T,3] m) as BVH, atomically.");
  m.def(
      "write_result_bvh",
      [](const std::string& path, const py::object& result, py::object body, const std::string& order, const std::string& unit,
         double focal, int precision, const std::string& up) {
        io::CaptureResult r = as_capture_result(result);
        body::SMPL model = body.is_none() ? mocap::load_result_model(r)
                           : py::isinstance<py::str>(body) ? mocap::load_result_model(r, body.cast<std::string>())
                                                           : body.cast<body::SMPL>();
        mocap::write_result_bvh(model, r, path, mocap::BvhExportOptions().order(order).unit(unit),
                                mocap::RootMotionOptions().focal(focal).up(up), io::BvhWriteOptions().precision(precision));
      },
      py::arg("path"), py::arg("result"), py::arg("body") = py::none(), py::arg("order") = "ZXY", py::arg("unit") = "cm",
      py::arg("focal") = 0.0, py::arg("precision") = 6, py::arg("up") = "body", "Writes a capture result's motion as BVH (root motion included).");
}

/// FuseOptions as Python keyword options (OptionField, bind.h): the one list behind fuse_results'
/// and fuse's keyword options, fuse_options() and the stubs; the defaults are FuseOptions' own.
const std::vector<OptionField<mocap::FuseOptions>>& fuse_fields() {
  using O = mocap::FuseOptions;
  static const std::vector<OptionField<O>> fields = {
      SMPLCAP_OPTION_FIELD(O, weights, "List[float]", std::vector<double>),
      SMPLCAP_OPTION_FIELD(O, reference, "int", int64_t),
      SMPLCAP_OPTION_FIELD(O, frame_offsets, "List[int]", std::vector<int64_t>),
      {"extrinsics", "Optional[torch.Tensor]",  // None = estimated (an undefined tensor in C++)
       [](O& o, py::handle v) { o.extrinsics(opt_tensor(py::reinterpret_borrow<py::object>(v), "extrinsics")); },
       [](const O& o) -> py::object { return o.extrinsics().defined() ? py::cast(o.extrinsics()) : py::none(); }},
  };
  return fields;
}

/// ExportOptions as Python keyword options (as fuse_fields; focal and up are its root motion's).
const std::vector<OptionField<mocap::ExportOptions>>& export_fields() {
  using O = mocap::ExportOptions;
  static const std::vector<OptionField<O>> fields = {
      SMPLCAP_OPTION_FIELD(O, format, "str", std::string),
      SMPLCAP_OPTION_FIELD(O, rest_pose, "str", std::string),
      SMPLCAP_OPTION_FIELD(O, naming, "str", std::string),
      SMPLCAP_OPTION_FIELD(O, unit, "str", std::string),
      SMPLCAP_OPTION_FIELD(O, fps, "float", double),
      SMPLCAP_OPTION_FIELD(O, order, "str", std::string),
      SMPLCAP_OPTION_FIELD(O, precision, "int", int),
      {"focal", "float", [](O& o, py::handle v) { o.root().focal(v.cast<double>()); },
       [](const O& o) -> py::object { return py::cast(o.root().focal()); }},
      {"up", "str", [](O& o, py::handle v) { o.root().up(v.cast<std::string>()); },
       [](const O& o) -> py::object { return py::cast(o.root().up()); }},
      {"blender", "str", [](O& o, py::handle v) { o.blender(path_arg(v, "export: blender")); },
       [](const O& o) -> py::object { return py::cast(o.blender()); }},
      SMPLCAP_OPTION_FIELD(O, pose_correctives, "bool", bool),
  };
  return fields;
}

/// Fusion of several views and comparison with ground truth (mocap/fuse.h, mocap/compare.h).
void bind_fuse_compare(py::module_& m) {
  py::class_<mocap::FuseResult>(m, "FuseResult", "What mocap::fuse_results returns (mocap/fuse.h).")
      .def_readonly("result", &mocap::FuseResult::result, "the fused CaptureResult")
      .def_readonly("relative_rotations", &mocap::FuseResult::relative_rotations, "[K, 3, 3] camera k -> reference")
      .def_readonly("weights", &mocap::FuseResult::weights, "the normalised weights")
      .def_readonly("first_frame", &mocap::FuseResult::first_frame, "first reference frame of the fused result")
      .def_readonly("num_frames", &mocap::FuseResult::num_frames, "frames of the fused result")
      .def("__repr__", [](const mocap::FuseResult& f) {
        return smplcap::str("FuseResult(", f.num_frames, " frames from reference frame ", f.first_frame, ", ",
                            f.weights.size(), " cameras)");
      });
  auto fuse_results = [](const std::vector<py::object>& results, py::object body, const py::kwargs& kw) {
    mocap::FuseOptions o;
    apply_option_fields(o, kw, fuse_fields(), "fuse");
    body = unwrap_native(body);  // a smplcap.SMPL module: its native model
    SMPLCAP_CHECK(body.is_none() || py::isinstance<py::str>(body) || py::isinstance<body::SMPL>(body), ConfigError,
                  "fuse: body should be a model path or an SMPL model, got ", py::repr(body).cast<std::string>(),
                  " (the weights and the other options are keyword arguments: weights=[...])");
    std::vector<io::CaptureResult> rs;
    for (const auto& o : results) rs.push_back(as_capture_result(o));
    SMPLCAP_CHECK(!rs.empty(), ConfigError, "fuse: no results");
    body::SMPL model = body.is_none() ? mocap::load_result_model(rs[0])
                       : py::isinstance<py::str>(body) ? mocap::load_result_model(rs[0], body.cast<std::string>())
                                                       : body.cast<body::SMPL>();
    return mocap::fuse_results(model, rs, o);
  };
  m.def(
      "fuse_options", []() { return option_rows(fuse_fields()); },
      "fuse_results' and fuse's keyword options (C++ FuseOptions) as (name, type, default) rows, the defaults\n"
      "from C++.");
  m.def("fuse_results", fuse_results, py::arg("results"), py::arg("body") = py::none(),
        "Fuses capture results (CaptureResult objects, paths or dicts) as C++ mocap::fuse_results with the\n"
        "keyword options of FuseOptions (fuse_options()): returns a FuseResult (result, relative_rotations\n"
        "[K,3,3], weights, first_frame, num_frames). The fused result keeps the reference's *_init, detections,\n"
        "loss and metadata.");
  m.def(
      "fuse",
      [fuse_results](const std::vector<py::object>& results, py::object body, const py::kwargs& kw) {
        return fuse_results(results, std::move(body), kw).result;
      },
      py::arg("results"), py::arg("body") = py::none(),
      "The short form of fuse_results: the fused CaptureResult (what smplcap.fuse returns).");
  m.def(
      "compare",
      [](const py::object& result, const std::string& reference, py::object body, const std::string& joint,
         std::vector<std::string> measures, double max_offset, double ref_unit, double focal,
         const py::object& time_offset, const std::string& align, const std::string& up, const py::object& out) {
        io::CaptureResult r = as_capture_result(result);
        body::SMPL model = body.is_none() ? mocap::load_result_model(r)
                           : py::isinstance<py::str>(body) ? mocap::load_result_model(r, body.cast<std::string>())
                                                           : body.cast<body::SMPL>();
        mocap::CompareOptions o;
        o.joint(joint).max_offset_s(max_offset).reference_unit(ref_unit).align(align);
        o.root(mocap::RootMotionOptions().focal(focal).up(up));
        if (!measures.empty()) o.measures(measures);
        if (!time_offset.is_none()) o.time_offset_s(time_offset.cast<double>());
        mocap::Comparison c = mocap::compare_to_reference(model, r, io::read_bvh(reference), o);
        py::dict d;
        if (!out.is_none()) d["files"] = fs_str_list(mocap::write_comparison(c, path_arg(out, "out")));
        d["time_offset_s"] = c.time_offset_s;
        d["correlation"] = c.correlation;
        d["floor_ours_m"] = c.floor_ours_m;
        d["floor_reference_m"] = c.floor_reference_m;
        d["reference_unit"] = c.reference_unit;
        d["frames"] = c.frames;
        d["has_lsp14"] = c.has_lsp14;
        d["mpjpe_mm"] = c.mpjpe_mm;
        d["pa_mpjpe_mm"] = c.pa_mpjpe_mm;
        d["accel_error_mm"] = c.accel_error_mm;
        d["accel_frames"] = c.accel_frames;
        d["world_mpjpe_mm"] = c.world_mpjpe_mm;
        d["foot_skating_mm"] = c.foot_skating_mm;
        d["contact_steps"] = c.contact_steps;
        d["align"] = c.align;
        d["heading_deg"] = c.heading_deg;
        d["shift_x_m"] = c.shift_x_m;
        d["shift_z_m"] = c.shift_z_m;
        d["ours_lsp14"] = c.ours_lsp14.defined() ? py::cast(c.ours_lsp14) : py::none();
        d["reference_lsp14"] = c.reference_lsp14.defined() ? py::cast(c.reference_lsp14) : py::none();
        d["frame_index"] = c.frame_index.defined() ? py::cast(c.frame_index) : py::none();
        d["text"] = c.to_text();
        d["json"] = c.to_json();
        py::dict ms;
        for (const auto& x : c.measures) {
          py::dict e;
          e["unit"] = x.unit;
          e["joint"] = x.joint;
          e["max"] = x.max;
          e["mean"] = x.mean;
          e["variance"] = x.variance;
          e["time"] = x.time;
          e["ours"] = x.ours;
          e["reference"] = x.reference;
          e["abs_diff"] = x.abs_diff;
          ms[py::str(x.name)] = e;
        }
        d["measures"] = ms;
        return d;
      },
      py::arg("result"), py::arg("reference"), py::arg("body") = py::none(), py::arg("joint") = "right_wrist",
      py::arg("measures") = std::vector<std::string>{}, py::arg("max_offset") = 5.0, py::arg("ref_unit") = 0.0,
      py::arg("focal") = 0.0, py::arg("time_offset") = py::none(), py::arg("align") = "heading", py::arg("up") = "body",
      py::arg("out") = py::none(),
      "Compares a capture result with a reference BVH (paper Section 3); returns a dict. out: a folder for\n"
      "comparison.txt, comparison.json and one figure per measure (as `smplcap compare --out`; 'files' lists them). time_offset (s): known\n"
      "offset (ours at t = reference at t + offset); None estimates it. align: 'heading' turns and shifts ours\n"
      "about the vertical onto the reference before the 3D metrics (heading_deg, shift_x_m, shift_z_m), 'none'\n"
      "does not. up: world_motion's. accel_error_mm is root-relative, mm/frame^2.");
}

/// Overlays and the motion outputs of a capture (mocap/outputs.h).
void bind_outputs(py::module_& m) {
  m.def(
      "render_overlay_frame",
      [](const body::SMPL& model, const py::object& result, int64_t k, py::object image, double alpha) {
        auto f = mocap::render_overlay_frame(model, as_capture_result(result), k, opt_tensor(image, "image"), mocap::OverlayOptions().alpha(alpha));
        return py::make_tuple(f.image, f.mask);
      },
      py::arg("body"), py::arg("result"), py::arg("frame"), py::arg("image") = py::none(), py::arg("alpha") = 0.6,
      "Mesh of one result frame over image [H, W, 3] uint8 (None: grey); returns (image, mask [H, W]).");
  m.def(
      "write_overlay_video",
      [](const body::SMPL& model, const py::object& result, const std::string& frames, const std::string& out, int64_t max_frames,
         const std::string& png_dir, bool side_view) {
        return mocap::write_overlay_video(model, as_capture_result(result), frames, out,
                                          mocap::OverlayOptions().max_frames(max_frames).png_dir(png_dir).side_view(side_view));
      },
      py::arg("body"), py::arg("result"), py::arg("frames"), py::arg("out"), py::arg("max_frames") = 0, py::arg("png_dir") = "",
      py::arg("side_view") = true, "Overlay video (.mp4; MJPG .avi fallback); returns the path written.");
  m.def(
      "write_motion_outputs",
      [](const py::object& result, const std::string& video, const std::string& out_dir, const std::string& model,
         const std::string& order, const std::string& unit, bool overlay, int64_t max_frames) {
        py::dict d;
        motion_outputs_to_dict(mocap::write_motion_outputs(as_capture_result(result), video, out_dir,
                                                           motion_output_options(model, order, unit, overlay, max_frames)),
                               d);
        return d;
      },
      py::arg("result"), py::arg("video_or_frames") = "", py::arg("out_dir") = ".", py::arg("model") = "",
      py::arg("order") = "ZXY", py::arg("unit") = "cm", py::arg("overlay") = true, py::arg("max_frames") = 0,
      "Writes motion.bvh, overlay.mp4 and plots for a capture result (CaptureResult, path or dict) into out_dir;\n"
      "returns the paths.");
  m.def(
      "write_capture_folder",
      [](const py::object& result, const std::string& video, const std::string& out_dir, const std::string& model,
         const std::string& order, const std::string& unit, bool overlay, int64_t max_frames, bool loss_plot) {
        mocap::CaptureFolderOptions o;
        o.outputs(motion_output_options(model, order, unit, overlay, max_frames)).write_loss_plot(loss_plot);
        const auto w = mocap::write_capture_folder(as_capture_result(result), video, out_dir, o);
        py::dict d;
        d["result"] = w.result;
        d["loss_plot"] = w.loss_plot;
        motion_outputs_to_dict(w.outputs, d);
        return d;
      },
      py::arg("result"), py::arg("video_or_frames") = "", py::arg("out_dir") = ".", py::arg("model") = "",
      py::arg("order") = "ZXY", py::arg("unit") = "cm", py::arg("overlay") = true, py::arg("max_frames") = 0,
      py::arg("loss_plot") = true,
      "Writes the capture folder (mocap/capture_folder.h), what `smplcap capture` writes: result.h5, loss_curves.png\n"
      "(when the result has loss curves) and the motion outputs (motion.bvh, overlay.mp4, plots) into out_dir;\n"
      "returns the paths (result, loss_plot, bvh, overlay, plots).");
}


/// Export for animation tools (mocap/export.h) and its tables (body/joint_sets.h).
void bind_export(py::module_& m) {
  m.def(
      "export_result",
      [](const py::object& result, const std::string& path, py::object body, const py::kwargs& kw) {
        mocap::ExportOptions o;
        apply_option_fields(o, kw, export_fields(), "export");
        body = unwrap_native(body);
        io::CaptureResult r = as_capture_result(result);
        SMPLCAP_CHECK(body.is_none() || py::isinstance<py::str>(body) || py::isinstance<body::SMPL>(body), ConfigError,
                      "export: body should be a model path or an SMPL model, got ", py::repr(body).cast<std::string>(),
                      " (the other options are keyword arguments)");
        body::SMPL model = body.is_none() ? mocap::load_result_model(r)
                           : py::isinstance<py::str>(body) ? body::load_body_model(body.cast<std::string>(), 10, torch::kDouble)
                                                           : body.cast<body::SMPL>();
        mocap::ExportSummary s;
        {
          py::gil_scoped_release release;
          s = mocap::export_result(model, r, path, o);
        }
        py::dict d;
        d["path"] = s.path;
        d["format"] = s.format;
        d["num_frames"] = s.num_frames;
        d["fps"] = s.fps;
        return d;
      },
      py::arg("result"), py::arg("path"), py::arg("body") = py::none(),
      "Writes a capture result's motion as glb, retargeting BVH or FBX (through Blender), atomically, with\n"
      "the keyword options of C++ ExportOptions (export_options()); returns dict(path, format, num_frames, fps).");
  m.def(
      "export_options", []() { return option_rows(export_fields()); },
      "export_result's keyword options (C++ ExportOptions; focal and up of its root motion) as (name, type,\n"
      "default) rows, the defaults from C++.");
  m.def("resample_motion",
        [](py::object poses, py::object transl, double fps_in, double fps_out) {
          auto pr = mocap::resample_motion(to_tensor(poses, "poses"), to_tensor(transl, "transl"), fps_in, fps_out);
          return py::make_tuple(pr.first, pr.second);
        },
        py::arg("poses"), py::arg("transl"), py::arg("fps_in"), py::arg("fps_out"),
        "Resamples poses [T,72] (slerp per joint) and transl [T,3] (linear) from fps_in to fps_out.");
  m.def("bone_names", &body::bone_names, py::arg("naming"), "Bone names of the 24 SMPL joints: 'smpl' or 'mixamo'.");
  m.def("smpl_tpose_rotations", [](py::object rest_joints) { return body::smpl_tpose_rotations(to_tensor(rest_joints, "rest_joints")); },
        py::arg("rest_joints"), "Local rotations [24,3,3] of the T-pose (arms level) of shaped rest joints [24,3].");
  m.def(
      "write_view_page",
      [](const py::object& result, const std::string& out, py::object body, const std::string& video,
         std::vector<std::string> plots, const std::string& npm_dir, const std::string& title, const std::string& up) {
        view::PageOptions o = view::PageOptions().video(video).plots(plots).npm_dir(npm_dir).title(title)
                                  .root(mocap::RootMotionOptions().up(up));
        if (py::isinstance<py::str>(result)) {
          const std::string model = body.is_none() ? std::string() : body.cast<std::string>();
          py::gil_scoped_release release;
          return view::write_folder_page(result.cast<std::string>(), out, model, o);
        }
        io::CaptureResult r = as_capture_result(result);
        body::SMPL model = body.is_none() ? mocap::load_result_model(r)
                           : py::isinstance<py::str>(body) ? mocap::load_result_model(r, body.cast<std::string>())
                                                           : body.cast<body::SMPL>();
        SMPLCAP_CHECK(!out.empty(), ConfigError, "view: out= is needed for a result given in memory");
        py::gil_scoped_release release;
        return view::write_page(model, r, out, o);
      },
      py::arg("result"), py::arg("out") = "", py::arg("body") = py::none(), py::arg("video") = "",
      py::arg("plots") = std::vector<std::string>{}, py::arg("npm_dir") = "", py::arg("title") = "", py::arg("up") = "body",
      "Writes the viewer page (view/page.h) of a capture folder or result file (str; out defaults to DIR/view.html)\n"
      "or of a CaptureResult (out required); returns the page's path.");
  m.def("find_blender", &mocap::find_blender, py::arg("hint") = "", "The Blender executable FBX export would run ('' = none).");
}

/// The floor and the feet (mocap/world.h).
py::dict floor_dict(const mocap::Floor& f) {
  py::dict d;
  d["found"] = f.found;
  d["normal"] = f.normal.defined() ? py::cast(f.normal) : py::none();
  d["offset"] = f.offset;
  d["tilt_deg"] = f.tilt_deg;
  d["candidates"] = f.candidates;
  d["inliers"] = f.inliers;
  d["tilt_fitted"] = f.tilt_fitted;
  d["message"] = f.message;
  return d;
}

void bind_world(py::module_& m) {
  m.def(
      "fit_floor",
      [](py::object feet, double fps, py::object visible, double still_speed, double inlier_m, int64_t min_points,
         double max_tilt_deg) {
        return floor_dict(mocap::fit_floor(to_tensor(feet, "feet"), fps,
                                           mocap::FloorOptions().still_speed(still_speed).inlier_m(inlier_m)
                                               .min_points(min_points).max_tilt_deg(max_tilt_deg),
                                           opt_tensor(visible, "visible")));
      },
      py::arg("feet"), py::arg("fps"), py::arg("visible") = py::none(), py::kw_only(),
      py::arg("still_speed") = mocap::FloorOptions().still_speed(), py::arg("inlier_m") = mocap::FloorOptions().inlier_m(),
      py::arg("min_points") = mocap::FloorOptions().min_points(),
      py::arg("max_tilt_deg") = mocap::FloorOptions().max_tilt_deg(),
      "The floor plane n.x = offset fitted robustly (RANSAC) to feet [T, F, 3] (m, y up) where they rest; dict of\n"
      "found, normal [3], offset, tilt_deg (against +y), candidates, inliers, tilt_fitted, message (why none).");
  m.def(
      "foot_contacts",
      [](py::object feet, py::object normal, double offset, double fps) {
        mocap::Floor f;
        f.found = true;
        f.normal = to_tensor(normal, "normal").to(torch::kDouble).flatten();
        SMPLCAP_CHECK(f.normal.numel() == 3, ConfigError, "foot_contacts: normal must be [3]");
        f.normal = f.normal / f.normal.norm();
        f.offset = offset;
        return mocap::foot_contacts(to_tensor(feet, "feet"), f, fps);
      },
      py::arg("feet"), py::arg("normal"), py::arg("offset"), py::arg("fps"),
      "Per-frame foot contact [T, F] bool of feet [T, F, 3] over the floor n.x = offset, with hysteresis (enter\n"
      "within 5 cm and below 0.3 m/s, leave beyond 8 cm or 0.6 m/s; docs/outputs.md).");
  m.def(
      "assess_world",
      [](const body::SMPL& model, const py::object& r, double focal) {
        io::CaptureResult c = as_capture_result(r);
        const mocap::WorldAssessment w = mocap::assess_world(model, c, mocap::WorldOptions().focal(focal));
        py::dict d = floor_dict(w.floor);
        d["contacts"] = w.contacts.defined() ? py::cast(w.contacts) : py::none();
        d["heights"] = w.heights.defined() ? py::cast(w.heights) : py::none();
        d["feet"] = w.feet;
        return py::make_tuple(c, d);
      },
      py::arg("body"), py::arg("result"), py::arg("focal") = 0.0,
      "The floor, the foot contacts and the quality of a capture result's world motion: returns (result, floor)\n"
      "with result a copy holding contacts [N, 2] and report's jitter, foot_sliding_mm, below_floor_fraction,\n"
      "floor_tilt_deg, contact_frames (or a warning why no floor), floor a dict as fit_floor's plus contacts,\n"
      "heights and feet (the ankles in the level camera's world frame).");
}

}  // namespace

void bind_mocap(py::module_& parent) {
  auto m = parent.def_submodule("mocap", "Motion outputs: capture results, SMPL → BVH, fusion, comparison, overlays.");
  bind_motion(m);
  bind_bvh(m);
  bind_fuse_compare(m);
  bind_outputs(m);
  bind_export(m);
  bind_world(m);
  // The C++ names, for the functions whose Python name is a short form (docs/python.md "One name each").
  m.attr("compare_to_reference") = m.attr("compare");
  m.attr("synthetic_capture_result") = m.attr("synthetic_result");
}

}  // namespace smplcap::python
