// SPDX-License-Identifier: BSD-3-Clause
// Python bindings of smplcap::video (the latent-space video refinement, SPEC.md §6) and of the io
// pieces it brings: OpenPose folders, person tracking, crop transforms (the capture result type
// and its file are bound in bind_io.cpp).
#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "bind.h"
#include "smplcap/body/smpl.h"
#include "smplcap/camera/crop.h"
#include "smplcap/camera/projection.h"
#include "smplcap/core/error.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/io/openpose.h"
#include "smplcap/mocap/corpus.h"
#include "smplcap/nets/hmr.h"
#include "smplcap/video/capture.h"
#include "smplcap/video/live.h"
#include "smplcap/video/refiner.h"
#include "smplcap/video/track.h"

namespace smplcap::python {

namespace {

c10::Device device_of(const py::handle& obj) {
  if (py::isinstance<py::str>(obj)) return c10::Device(obj.cast<std::string>());
  return c10::Device(py::str(obj).cast<std::string>());
}

// OptionField, option_rows: bind.h.
using RefineField = OptionField<video::RefineOptions>;
using CaptureField = OptionField<video::CaptureOptions>;

/// RefineOptions as Python keyword options, one row each (OptionField): the one list behind
/// VideoRefiner(**options), set_options, capture's keyword options, .options and refine_options();
/// the defaults are RefineOptions' own (C++), never repeated here.
#define SMPLCAP_REFINE_FIELD(NAME, PYTYPE, CPPTYPE)                                                     \
  RefineField {                                                                                     \
    #NAME, PYTYPE, [](video::RefineOptions& o, py::handle v) { o.NAME(v.cast<CPPTYPE>()); },          \
        [](const video::RefineOptions& o) -> py::object { return py::cast(o.NAME()); }               \
  }
const std::vector<RefineField>& refine_fields() {
  static const std::vector<RefineField> fields = {
      SMPLCAP_REFINE_FIELD(weight_2d, "float", double),
      SMPLCAP_REFINE_FIELD(weight_init, "float", double),
      SMPLCAP_REFINE_FIELD(weight_smooth, "float", double),
      SMPLCAP_REFINE_FIELD(weight_height, "float", double),
      SMPLCAP_REFINE_FIELD(lr, "float", double),
      SMPLCAP_REFINE_FIELD(momentum, "float", double),
      SMPLCAP_REFINE_FIELD(iterations, "int", int64_t),
      SMPLCAP_REFINE_FIELD(window, "int", int64_t),
      SMPLCAP_REFINE_FIELD(overlap, "int", int64_t),
      SMPLCAP_REFINE_FIELD(recompute_weights, "bool", bool),
      {"height", "Optional[float]",  // None = unknown (NaN in C++)
       [](video::RefineOptions& o, py::handle v) {
         o.height(v.is_none() ? std::numeric_limits<double>::quiet_NaN() : v.cast<double>());
       },
       [](const video::RefineOptions& o) { return std::isfinite(o.height()) ? py::cast(o.height()) : py::none(); }},
      {"tpose_frame", "Optional[int]",  // None = found in the keypoints (-1 in C++)
       [](video::RefineOptions& o, py::handle v) { o.tpose_frame(v.is_none() ? -1 : v.cast<int64_t>()); },
       [](const video::RefineOptions& o) { return o.tpose_frame() >= 0 ? py::cast(o.tpose_frame()) : py::none(); }},
      {"projection", "str",
       [](video::RefineOptions& o, py::handle v) {
         o.projection(camera::projection_from_name(v.cast<std::string>(), "VideoRefiner: projection"));
       },
       [](const video::RefineOptions& o) -> py::object { return py::cast(camera::projection_name(o.projection())); }},
      {"device", "str", [](video::RefineOptions& o, py::handle v) { o.device(device_of(v)); },
       [](const video::RefineOptions& o) -> py::object { return py::cast(o.device().str()); }},
      SMPLCAP_REFINE_FIELD(threads, "int", int64_t),
      SMPLCAP_REFINE_FIELD(encode_batch, "int", int64_t),
      SMPLCAP_REFINE_FIELD(vertices, "bool", bool),
      SMPLCAP_REFINE_FIELD(shared_first_layer, "bool", bool),
      SMPLCAP_REFINE_FIELD(progress, "bool", bool),
  };
  return fields;
}
#undef SMPLCAP_REFINE_FIELD

/// capture's own keyword options (beside the refinement's), as refine_fields() does for RefineOptions.
const std::vector<CaptureField>& capture_fields() {
  static const std::vector<CaptureField> fields = {
      {"fix_left_right", "bool", [](video::CaptureOptions& o, py::handle v) { o.fix_left_right(v.cast<bool>()); },
       [](const video::CaptureOptions& o) -> py::object { return py::cast(o.fix_left_right()); }},
      {"fps", "float", [](video::CaptureOptions& o, py::handle v) { o.fps(v.cast<double>()); },
       [](const video::CaptureOptions& o) -> py::object { return py::cast(o.fps()); }},
      {"strict", "bool", [](video::CaptureOptions& o, py::handle v) { o.strict(v.cast<bool>()); },
       [](const video::CaptureOptions& o) -> py::object { return py::cast(o.strict()); }},
      {"check_detections", "bool", [](video::CaptureOptions& o, py::handle v) { o.check().enabled(v.cast<bool>()); },
       [](const video::CaptureOptions& o) -> py::object { return py::cast(o.check().enabled()); }},
      {"person", "Optional[List[float]]",  // None = the largest person (an empty box in C++)
       [](video::CaptureOptions& o, py::handle v) {
         o.track().person(v.is_none() ? std::vector<double>{} : v.cast<std::vector<double>>());
       },
       [](const video::CaptureOptions& o) -> py::object {
         return o.track().person().empty() ? py::none() : py::cast(o.track().person());
       }},
  };
  return fields;
}

/// Applies keyword options to RefineOptions; ConfigError naming an unknown one.
void apply_options(video::RefineOptions& o, const py::dict& kw) { apply_option_fields(o, kw, refine_fields(), "VideoRefiner"); }

py::dict options_dict(const video::RefineOptions& o) {
  py::dict d;
  for (const auto& f : refine_fields()) d[f.name] = f.get(o);
  return d;
}

py::object opt(const at::Tensor& t) { return t.defined() ? py::cast(t) : py::none(); }

}  // namespace

void bind_video(py::module_& m) {
  py::module_ v = m.def_submodule("video", "Latent-space video refinement (SPEC.md §6, paper Section 2.2)");

  py::class_<video::RefineResult>(v, "RefineResult", R"doc(What VideoRefiner.refine returns (CPU float tensors).
theta/theta_init [N,85], poses/_init [N,72], betas/_init [N,10], cameras/_init [N,3], joints/_init [N,24,3],
keypoints/_init [N,19,3], keypoints_2d/_init [N,19,2] (normalised crop frame), vertices [N,V,3] or None,
z/z_init [N,F], frame_weights [N] (w_t), losses: dict of [windows, iterations] per term, windows: list of
(start, end), height_init/height_refined (f_h at the T-pose frame, NaN without one).)doc")
      .def_property_readonly("theta", [](const video::RefineResult& r) { return opt(r.theta); })
      .def_property_readonly("theta_init", [](const video::RefineResult& r) { return opt(r.theta_init); })
      .def_property_readonly("poses", [](const video::RefineResult& r) { return opt(r.poses); })
      .def_property_readonly("poses_init", [](const video::RefineResult& r) { return opt(r.poses_init); })
      .def_property_readonly("betas", [](const video::RefineResult& r) { return opt(r.betas); })
      .def_property_readonly("betas_init", [](const video::RefineResult& r) { return opt(r.betas_init); })
      .def_property_readonly("cameras", [](const video::RefineResult& r) { return opt(r.cameras); })
      .def_property_readonly("cameras_init", [](const video::RefineResult& r) { return opt(r.cameras_init); })
      .def_property_readonly("joints", [](const video::RefineResult& r) { return opt(r.joints); })
      .def_property_readonly("joints_init", [](const video::RefineResult& r) { return opt(r.joints_init); })
      .def_property_readonly("keypoints", [](const video::RefineResult& r) { return opt(r.keypoints); })
      .def_property_readonly("keypoints_init", [](const video::RefineResult& r) { return opt(r.keypoints_init); })
      .def_property_readonly("keypoints_2d", [](const video::RefineResult& r) { return opt(r.keypoints_2d); })
      .def_property_readonly("keypoints_2d_init", [](const video::RefineResult& r) { return opt(r.keypoints_2d_init); })
      .def_property_readonly("vertices", [](const video::RefineResult& r) { return opt(r.vertices); })
      .def_property_readonly("z", [](const video::RefineResult& r) { return opt(r.z); })
      .def_property_readonly("z_init", [](const video::RefineResult& r) { return opt(r.z_init); })
      .def_property_readonly("frame_weights", [](const video::RefineResult& r) { return opt(r.frame_weights); })
      .def_property_readonly("losses",
                             [](const video::RefineResult& r) {
                               py::dict d;
                               d["2d"] = opt(r.losses.loss_2d);
                               d["3d_init"] = opt(r.losses.loss_3d_init);
                               d["smooth"] = opt(r.losses.loss_smooth);
                               d["height"] = opt(r.losses.loss_height);
                               d["total"] = opt(r.losses.total);
                               return d;
                             })
      .def_readonly("windows", &video::RefineResult::windows)
      .def_readonly("height_init", &video::RefineResult::height_init)
      .def_readonly("height_refined", &video::RefineResult::height_refined);

  py::class_<video::VideoRefiner>(v, "VideoRefiner", R"doc(The latent-space refiner (weights frozen; only Z is optimised).

VideoRefiner(hmr, body, **options); options: smplcap.video.refine_options() lists them with their
defaults (C++ RefineOptions: the paper's), the stubs show their types; projection is 'paper' or 'hmr',
height and tpose_frame None when unknown.
refine(features [N,F], keypoints [N,19,2] (normalised crop frame), confidences [N,19]) -> RefineResult
encode(frames [N,3,S,S]) -> Z [N,F];  refine_frames(frames, keypoints, confidences);  decode(z) -> Θ.)doc")
      .def(py::init([](std::shared_ptr<nets::HmrImpl> hmr, const body::SMPL& body, const py::kwargs& kw) {
             SMPLCAP_CHECK(hmr, ConfigError, "VideoRefiner: hmr is None");
             video::RefineOptions o;
             apply_options(o, kw);
             return video::VideoRefiner(nets::Hmr(hmr), body, o);
           }),
           py::arg("hmr"), py::arg("body"))
      .def_property_readonly("options", [](const video::VideoRefiner& r) { return options_dict(r.options()); })
      .def("set_options", [](video::VideoRefiner& r, const py::kwargs& kw) { apply_options(r.options(), kw); })
      .def(
          "refine",
          [](const video::VideoRefiner& r, const py::object& z, const py::object& x, const py::object& c) {
            auto zt = to_tensor(z, "features"), xt = to_tensor(x, "keypoints"), ct = to_tensor(c, "confidences");
            py::gil_scoped_release rel;
            return r.refine(zt, xt, ct);
          },
          py::arg("features"), py::arg("keypoints"), py::arg("confidences"))
      .def(
          "refine_frames",
          [](const video::VideoRefiner& r, const py::object& f, const py::object& x, const py::object& c) {
            auto ft = to_tensor(f, "frames"), xt = to_tensor(x, "keypoints"), ct = to_tensor(c, "confidences");
            py::gil_scoped_release rel;
            return r.refine_frames(ft, xt, ct);
          },
          py::arg("frames"), py::arg("keypoints"), py::arg("confidences"))
      .def(
          "encode",
          [](const video::VideoRefiner& r, const py::object& f) {
            auto ft = to_tensor(f, "frames");
            py::gil_scoped_release rel;
            return r.encode(ft);
          },
          py::arg("frames"))
      .def(
          "decode", [](const video::VideoRefiner& r, const py::object& z) { return r.decode(to_tensor(z, "z")); },
          py::arg("z"), "Z [B, F] → Θ [B, 85] on the refiner's fast path (differentiable in z only).");
  v.def(
      "refine_options", []() { return option_rows(refine_fields()); },
      "The refinement's keyword options (VideoRefiner, set_options, capture, refine_video) as (name, type,\n"
      "default) rows, the defaults from C++ RefineOptions.");
  v.def(
      "capture_options", []() { return option_rows(capture_fields()); },
      "capture's own keyword options (beside refine_options()) as (name, type, default) rows, the defaults\n"
      "from C++ CaptureOptions.");
  v.def("make_windows", &video::make_windows, py::arg("n"), py::arg("window"), py::arg("overlap"));
  v.def(
      "capture",
      [](const std::string& video, const py::object& openpose, std::shared_ptr<nets::HmrImpl> hmr,
         const body::SMPL& body, int64_t max_frames, const std::string& model_path, const std::string& detector,
         const std::string& models_dir, const py::object& keypoints, const py::kwargs& kw) {
        SMPLCAP_CHECK(hmr, ConfigError, "capture: hmr is None");
        SMPLCAP_CHECK(openpose.is_none() || keypoints.is_none(), ConfigError,
                      "capture: give openpose= (a folder) or keypoints= (a [N, 19, 3] array), not both");
        video::CaptureOptions o;
        py::dict refine_kw;
        for (const auto& item : kw) {
          const auto k = item.first.cast<std::string>();
          const auto& fields = capture_fields();
          auto it = std::find_if(fields.begin(), fields.end(), [&](const CaptureField& f) { return k == f.name; });
          if (it != fields.end())
            it->set(o, item.second);
          else
            refine_kw[item.first] = item.second;
        }
        apply_options(o.refine(), refine_kw);
        o.max_frames(max_frames).model_path(model_path).detector(detector).models_dir(models_dir);
        const std::string folder = openpose.is_none() ? std::string() : py::str(openpose).cast<std::string>();
        const at::Tensor kp = keypoints.is_none() ? at::Tensor() : to_tensor(keypoints, "keypoints");
        // Only C++ inside the released scope; the result becomes a Python object after the GIL is
        // back (a py::dict built here crashed the interpreter).
        io::CaptureResult result;
        {
          py::gil_scoped_release rel;
          result = kp.defined() ? video::capture_from_keypoints(video, kp, nets::Hmr(hmr), body, o)
                                : video::capture(video, folder, nets::Hmr(hmr), body, o);
        }
        return result;
      },
      py::arg("video"), py::arg("openpose").none(true), py::arg("hmr"), py::arg("body"), py::arg("max_frames") = 0,
      py::arg("model_path") = "", py::arg("detector") = "lightning", py::arg("models_dir") = "",
      py::arg("keypoints") = py::none(),
      R"doc(The whole pipeline in one call: video + OpenPose keypoints -> smplcap.io.CaptureResult.

video: a video file or a folder of frame images (sorted by name). The 2D keypoints come from one of:
openpose: the folder of OpenPose *_keypoints.json files (BODY_25 or COCO-18; frame i of the video
pairs with the i-th file by name order, the shorter one sets N); keypoints= one person's [N, 19, 3]
array (x px, y px, confidence) with openpose=None; openpose=None alone: the built-in MoveNet detector (detector='lightning' or
'thunder', files from ./dev.sh deps in models_dir or $SMPLCAP_MODELS). result.keypoints_source says
which was used. With height= and no tpose_frame=, the T-pose is found in the 2D keypoints.
fix_left_right=True (default): frames whose detections fit the single-frame prediction better with
left and right swapped are swapped first (detectors confuse them). fps=: the input's frame rate, in place
of the video's (an image folder has none). hmr: an smplcap.Hmr (e.g. smplcap.Hmr.load("generator.pt")); body: an
smplcap.SMPL. One person is followed through the frames, cropped (the network's input size), encoded
once, and the latent codes refined (Eq. 11-17). max_frames: at most this many frames (0 = all);
model_path: stored in the result's `model` (default: body.source, the model's file or '<synthetic>'); the
result's model_hash is always body.hash, and bvh.write, write_motion_outputs, fuse and compare refuse another
model's. person=(x, y, w, h): a box around the person to follow in the first frame (pixels, top-left
corner and size); default: the largest person (docs/video.md "Which person"). strict=True: a video whose declared frames cannot all be decoded is an IoError (default: the decoded
frames are captured and result.report says how many are missing). check_detections=True (default): a
frame whose detection is partial, off-size or jumps against its neighbours is interpolated from them
(result.detection_flags; docs/video.md). result.report: the plausibility report
(detector confidence, weak frames, root speeds, warnings; docs/video.md). Keyword options are VideoRefiner's (iterations=100,
height=None (m), tpose_frame=None, window=1000, overlap=100, projection='paper', progress=True, ...).
Returns a CaptureResult: theta/poses/betas/cameras (refined) and their *_init (single-frame),
joints, keypoints, keypoints_2d in image pixels, detections, crop_to_image, frame_index, loss, fps
(fps=, else the video's; 0 for an image folder). Write it with smplcap.io.write_capture_result(path, result),
export it with smplcap.bvh.write(path, result). The GIL is released while it runs.)doc");

  // video/track.h: following one person.
  py::class_<video::TrackResult>(v, "TrackResult", "The followed person: keypoints [N, 19, 3], chosen [N] (-1 = none).")
      .def_readonly("keypoints", &video::TrackResult::keypoints)
      .def_readonly("chosen", &video::TrackResult::chosen)
      .def("__iter__", [](const video::TrackResult& r) { return py::iter(py::make_tuple(r.keypoints, r.chosen)); },
           "Unpacks as keypoints, chosen.")
      .def("__repr__", [](const video::TrackResult& r) {
        return smplcap::str("TrackResult(frames=", r.chosen.size(), ")");
      });
  v.def(
      "track_person",
      [](const py::object& people, double min_confidence, double min_iou, int64_t reacquire_after,
         const std::optional<std::vector<double>>& person) {
        std::vector<at::Tensor> p;
        if (THPVariable_Check(people.ptr())) {
          auto t = THPVariable_Unpack(people.ptr());
          SMPLCAP_CHECK(t.dim() == 4, ConfigError, "track_person: people must be [N, P, 19, 3] or a list of [P_t, 19, 3], got ",
                        t.sizes());
          for (int64_t i = 0; i < t.size(0); ++i) p.push_back(t[i]);
        } else {
          for (const auto& item : people) p.push_back(to_tensor(item, "people"));
        }
        return video::track_person(
            p, video::TrackOptions().min_confidence(min_confidence).min_iou(min_iou).reacquire_after(reacquire_after).person(
                   person.value_or(std::vector<double>{})));
      },
      py::arg("people"), py::arg("min_confidence") = 0.05, py::arg("min_iou") = 0.1, py::arg("reacquire_after") = 5,
      py::arg("person") = py::none(),
      "Follows one person: [N, P, 19, 3] or a list of [P_t, 19, 3] → TrackResult (keypoints [N, 19, 3], chosen [N];\n"
      "unpacks as `keypoints, chosen = track_person(people)`). Default: the largest person first; person=(x, y, w, h):\n"
      "the one whose box overlaps that box (first frame's pixels) most.");
  v.def(
      "check_detections",
      [](py::object keypoints, bool enabled, int64_t window, double max_size_ratio, double max_jump,
         int64_t min_confident_keypoints, double repaired_weight, bool repair_partial) {
        const auto c = video::check_detections(
            to_tensor(keypoints, "keypoints"),
            video::DetectionCheckOptions().enabled(enabled).window(window).max_size_ratio(max_size_ratio).max_jump(max_jump)
                .min_confident_keypoints(min_confident_keypoints).repaired_weight(repaired_weight).repair_partial(repair_partial));
        py::dict d;
        d["keypoints"] = c.keypoints;
        d["flags"] = c.flags;
        d["flagged"] = c.flagged;
        d["repaired"] = c.repaired;
        return d;
      },
      py::arg("keypoints"), py::kw_only(), py::arg("enabled") = true, py::arg("window") = video::DetectionCheckOptions().window(),
      py::arg("max_size_ratio") = video::DetectionCheckOptions().max_size_ratio(),
      py::arg("max_jump") = video::DetectionCheckOptions().max_jump(),
      py::arg("min_confident_keypoints") = video::DetectionCheckOptions().min_confident_keypoints(),
      py::arg("repaired_weight") = video::DetectionCheckOptions().repaired_weight(),
      py::arg("repair_partial") = video::DetectionCheckOptions().repair_partial(),
      "Each frame's detection (keypoints [N, 19, 3] px, px, confidence) against its neighbours: dict of keypoints\n"
      "(flagged frames interpolated from the good ones at a lower confidence), flags [N] int64 (1 partial, 2 size,\n"
      "4 jump, 8 missing; 0 = held), flagged (count), repaired (False when no frame held). docs/video.md.");

  // video/live.h: live capture, one frame at a time (smplcap.video.live wraps it as a generator).
  py::class_<video::LiveCapture>(v, "LiveCapture",
                                 "Live capture (video/live.h): next() returns the next final frame as a dict, None at "
                                 "the end; stats() the counts, latency and rate. smplcap.video.live is the generator.")
      .def(py::init([](const std::string& source, std::shared_ptr<nets::HmrImpl> hmr, const body::SMPL& body,
                       int64_t window, int64_t overlap, int64_t iterations, double rate, int64_t queue,
                       int64_t max_frames, const std::string& detector, const std::string& models_dir,
                       double min_score, const py::kwargs& kw) {
             SMPLCAP_CHECK(hmr, ConfigError, "LiveCapture: hmr is None");
             video::LiveOptions o;
             py::dict refine_kw = kw;
             apply_options(o.refine(), refine_kw);
             o.refine().iterations(iterations);
             o.window(window).overlap(overlap).rate(rate).queue(queue).max_frames(max_frames).detector(detector)
                 .models_dir(models_dir).min_score(min_score);
             return std::make_unique<video::LiveCapture>(source, nets::Hmr(hmr), body, o);
           }),
           py::arg("source"), py::arg("hmr"), py::arg("body"), py::arg("window") = video::LiveOptions().window(),
           py::arg("overlap") = video::LiveOptions().overlap(),
           py::arg("iterations") = video::LiveOptions().refine().iterations(), py::arg("rate") = 0.0,
           py::arg("queue") = video::LiveOptions().queue(), py::arg("max_frames") = 0, py::arg("detector") = "lightning",
           py::arg("models_dir") = "", py::arg("min_score") = 0.2)
      .def("next",
           [](video::LiveCapture& live) -> py::object {
             video::LiveFrame f;
             bool ok = false;
             {
               py::gil_scoped_release rel;
               ok = live.next(f);
             }
             if (!ok) return py::none();
             py::dict d;
             d["index"] = f.index, d["theta"] = f.theta, d["poses"] = f.poses, d["betas"] = f.betas;
             d["cameras"] = f.cameras, d["joints"] = f.joints, d["keypoints_2d"] = f.keypoints_2d;
             d["detection"] = f.detection, d["crop_to_image"] = f.crop_to_image, d["latency_s"] = f.latency_s;
             return d;
           })
      .def("stats", [](const video::LiveCapture& live) {
        const auto s = live.stats();
        py::dict d;
        d["arrived"] = s.arrived, d["dropped"] = s.dropped, d["returned"] = s.returned;
        d["latency_mean_s"] = s.latency_mean_s, d["latency_max_s"] = s.latency_max_s, d["seconds"] = s.seconds;
        d["rate"] = s.rate(), d["source_fps"] = s.source_fps;
        return d;
      });

  // mocap/corpus.h, bound here beside capture (it takes capture's keyword options); a name of
  // smplcap.mocap as the C++ function is mocap::capture_manifest.
  py::module_ mm = m.attr("mocap").cast<py::module_>();
  mm.def(
      "capture_manifest",
      [](const std::string& manifest, const std::string& out_dir, std::shared_ptr<nets::HmrImpl> hmr,
         const body::SMPL& body, const std::string& shard, const std::string& model, bool overlay,
         const std::string& detector, const std::string& models_dir, int64_t max_frames, double fps,
         const py::kwargs& kw) {
        SMPLCAP_CHECK(hmr, ConfigError, "capture_manifest: hmr is None");
        mocap::CorpusOptions o;
        o.shard(shard);
        o.capture().detector(detector).models_dir(models_dir).max_frames(max_frames).fps(fps).model_path(model);
        py::dict refine_kw = kw;
        apply_options(o.capture().refine(), refine_kw);
        o.folder().outputs().model(model).write_overlay(overlay);
        mocap::CorpusSummary s;
        {
          py::gil_scoped_release rel;
          s = mocap::capture_manifest(manifest, out_dir, nets::Hmr(hmr), body, o);
        }
        py::list rows;
        for (const auto& e : s.entries) {
          py::dict r;
          r["video"] = e.video, r["folder"] = e.folder, r["status"] = e.status, r["frames"] = e.frames;
          r["seconds"] = e.seconds, r["error"] = e.error;
          rows.append(r);
        }
        py::dict d;
        d["shard"] = py::make_tuple(s.shard.index, s.shard.count);
        d["shard_source"] = s.shard.source;
        d["manifest_videos"] = s.manifest_videos;
        d["entries"] = rows;
        d["summary_file"] = s.summary_file;
        d["text"] = s.to_text();
        return d;
      },
      py::arg("manifest"), py::arg("out_dir"), py::arg("hmr"), py::arg("body"), py::arg("shard") = "",
      py::arg("model") = "", py::arg("overlay") = true, py::arg("detector") = "lightning", py::arg("models_dir") = "",
      py::arg("max_frames") = 0, py::arg("fps") = 0.0,
      R"doc(Captures the videos of a manifest (one path per line, '#' comments, relative to its folder) into
out_dir/<stem>/ capture folders, as `smplcap capture --manifest` (mocap/corpus.h, docs/video.md "A corpus"):
folders holding result.h5 are skipped, a failing video is recorded and the others go on. shard='I/N' takes
videos i with i mod N = I; '' reads SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT, else RANK/WORLD_SIZE, else 0/1.
model: the body model's path recorded in the results and used by the outputs (default: body's). Keyword
options are capture's refinement options (iterations=, window=, ...). Returns a dict: shard (I, N),
shard_source, manifest_videos, entries (dicts: video, folder, status 'done'/'skipped'/'failed', frames,
seconds, error), summary_file (out_dir/summary_<I>of<N>.tsv, also written) and text (the table). The GIL
is released while it runs.)doc");
}

}  // namespace smplcap::python
