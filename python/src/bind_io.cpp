// SPDX-License-Identifier: BSD-3-Clause
// smplcap.io: model files (.pkl via the restricted unpickler, .npz, .h5), npz/pickle helpers, BVH,
// the capture result (io::CaptureResult as smplcap.io.CaptureResult, with its reader and writer).
#include <torch/types.h>

#include <torch/csrc/autograd/python_variable.h>

#include <set>

#include "bind.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/core/error.h"
#include "smplcap/io/array_dict.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/capture_result.h"
#include "smplcap/io/frames.h"
#include "smplcap/io/image.h"
#include "smplcap/io/video_writer.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/openpose.h"
#include "smplcap/io/pickle.h"

namespace smplcap::python {

namespace {

/// PyValue → plain Python objects (ndarrays as torch tensors or lists of str, chumpy/sparse as dicts).
py::object to_python(const io::PyValuePtr& v, int depth) {
  if (!v) return py::none();
  if (depth > 200) throw FormatError("unpickle_file: value nested too deeply to convert");
  switch (v->kind) {
    case io::PyKind::None: return py::none();
    case io::PyKind::Bool: return py::bool_(v->boolean);
    case io::PyKind::Int:
      if (v->big_int) {
        if (v->text.find_first_not_of("-+0123456789") == std::string::npos)
          return py::reinterpret_steal<py::object>(PyLong_FromString(v->text.c_str(), nullptr, 10));
        return py::reinterpret_steal<py::object>(_PyLong_FromByteArray(
            reinterpret_cast<const unsigned char*>(v->text.data()), v->text.size(), 1, 1));
      }
      return py::int_(v->integer);
    case io::PyKind::Float: return py::float_(v->real);
    case io::PyKind::String: return py::str(v->str());
    case io::PyKind::Bytes: return py::bytes(v->text);
    case io::PyKind::List:
    case io::PyKind::Set: {
      py::list l;
      for (const auto& it : v->items) l.append(to_python(it, depth + 1));
      return std::move(l);
    }
    case io::PyKind::Tuple: {
      py::tuple t(v->items.size());
      for (size_t i = 0; i < v->items.size(); ++i) t[i] = to_python(v->items[i], depth + 1);
      return std::move(t);
    }
    case io::PyKind::Dict: {
      py::dict d;
      for (const auto& [k, val] : v->entries) {
        py::object key = to_python(k, depth + 1);
        if (py::isinstance<py::list>(key)) key = py::tuple(key);
        d[key] = to_python(val, depth + 1);
      }
      return std::move(d);
    }
    case io::PyKind::Array:
      if (v->tensor.defined()) return py::cast(v->tensor);
      return py::cast(v->strings);
    case io::PyKind::Object: {
      py::dict d;
      d["__class__"] = v->qualified_name();
      if (io::is_sparse_matrix(v)) d["dense"] = py::cast(io::sparse_to_dense(v, "sparse matrix"));
      if (v->args) d["args"] = to_python(v->args, depth + 1);
      if (v->state) d["state"] = to_python(v->state, depth + 1);
      return std::move(d);
    }
    case io::PyKind::Global: return py::str(v->qualified_name());
  }
  return py::none();
}

py::object numpy_of(const at::Tensor& t) {
  py::object torch_t = py::reinterpret_steal<py::object>(THPVariable_Wrap(t.contiguous().clone()));
  return torch_t.attr("numpy")();
}

/// Bvh → dict of plain Python values and numpy arrays (the layout documented on read_bvh).
py::dict bvh_to_dict(const io::Bvh& b) {
  const int64_t J = static_cast<int64_t>(b.joints.size()), E = static_cast<int64_t>(b.end_sites.size());
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> channels;
  at::Tensor parents = torch::empty({J}, torch::kLong), offsets = torch::empty({J, 3}, torch::kDouble);
  for (int64_t j = 0; j < J; ++j) {
    const auto& x = b.joints[static_cast<size_t>(j)];
    names.push_back(x.name);
    channels.push_back(x.channels);
    parents[j] = x.parent;
    for (int k = 0; k < 3; ++k) offsets[j][k] = x.offset[static_cast<size_t>(k)];
  }
  at::Tensor ep = torch::empty({E}, torch::kLong), eo = torch::empty({E, 3}, torch::kDouble);
  for (int64_t e = 0; e < E; ++e) {
    ep[e] = b.end_sites[static_cast<size_t>(e)].parent;
    for (int k = 0; k < 3; ++k) eo[e][k] = b.end_sites[static_cast<size_t>(e)].offset[static_cast<size_t>(k)];
  }
  py::dict d;
  d["names"] = names;
  d["parents"] = numpy_of(parents);
  d["offsets"] = numpy_of(offsets);
  d["channels"] = channels;
  d["end_site_parents"] = numpy_of(ep);
  d["end_site_offsets"] = numpy_of(eo);
  d["num_frames"] = b.num_frames;
  d["frame_time"] = b.frame_time;
  d["motion"] =
      numpy_of(b.motion.defined() ? b.motion : torch::zeros({b.num_frames, b.num_channels()}, torch::kDouble));
  d["source"] = fs_str(b.source);
  return d;
}



// The capture result's tensor fields, by the C++ (and file, and Python) names.
struct ResultTensor {
  const char* name;
  at::Tensor io::CaptureResult::*member;
};
constexpr ResultTensor kResultTensors[] = {
    {"theta", &io::CaptureResult::theta},
    {"theta_init", &io::CaptureResult::theta_init},
    {"poses", &io::CaptureResult::poses},
    {"poses_init", &io::CaptureResult::poses_init},
    {"betas", &io::CaptureResult::betas},
    {"betas_init", &io::CaptureResult::betas_init},
    {"cameras", &io::CaptureResult::cameras},
    {"cameras_init", &io::CaptureResult::cameras_init},
    {"joints", &io::CaptureResult::joints},
    {"joints_init", &io::CaptureResult::joints_init},
    {"keypoints", &io::CaptureResult::keypoints},
    {"keypoints_init", &io::CaptureResult::keypoints_init},
    {"keypoints_2d", &io::CaptureResult::keypoints_2d},
    {"keypoints_2d_init", &io::CaptureResult::keypoints_2d_init},
    {"detections", &io::CaptureResult::detections},
    {"crop_to_image", &io::CaptureResult::crop_to_image},
    {"frame_index", &io::CaptureResult::frame_index},
    {"detection_flags", &io::CaptureResult::detection_flags},
    {"contacts", &io::CaptureResult::contacts},
};
constexpr const char* kResultScalars[] = {"fps",        "image_width", "image_height",    "height",
                                          "tpose_frame", "projection",  "smplcap_version", "model", "source",
                                          "keypoints_source", "model_hash", "report"};

py::object tensor_or_none(const at::Tensor& t) { return t.defined() ? py::cast(t) : py::none(); }

py::dict loss_dict(const io::CaptureResult& r) {
  py::dict loss;
  for (const auto& [k, v] : r.loss) loss[py::str(k)] = tensor_or_none(v);
  return loss;
}

py::dict report_to_dict(const io::CaptureReport& q) {
  py::dict d;
  d["frames_declared"] = q.frames_declared;
  d["frames_missing"] = q.frames_missing;
  d["first_missing_frame"] = q.first_missing_frame;
  d["confidence_median"] = q.confidence_median;
  d["confidence_max"] = q.confidence_max;
  d["weak_frames"] = q.weak_frames;
  d["root_speed_max"] = q.root_speed_max;
  d["fast_root_steps"] = q.fast_root_steps;
  d["detections_flagged"] = q.detections_flagged;
  d["jitter"] = q.jitter;
  d["foot_sliding_mm"] = q.foot_sliding_mm;
  d["below_floor_fraction"] = q.below_floor_fraction;
  d["floor_tilt_deg"] = q.floor_tilt_deg;
  d["contact_frames"] = q.contact_frames;
  d["warnings"] = q.warnings;
  d["stage_seconds"] = q.stage_seconds;  // [(name, seconds)] in the order run
  d["total_seconds"] = q.total_seconds;
  return d;
}

io::CaptureReport report_from_dict(const py::dict& d) {
  io::CaptureReport q;
  const std::set<std::string> known{"frames_declared", "frames_missing", "first_missing_frame", "confidence_median",
                                    "confidence_max", "weak_frames", "root_speed_max", "fast_root_steps", "warnings",
                                    "detections_flagged", "jitter", "foot_sliding_mm", "below_floor_fraction",
                                    "floor_tilt_deg", "contact_frames"};
  for (const auto& item : d) {
    const auto k = py::str(item.first).cast<std::string>();
    SMPLCAP_CHECK(known.count(k) || k == "stage_seconds" || k == "total_seconds", ConfigError,
                  "CaptureResult.report: unknown field '", k,
                  "' (fields: frames_declared, frames_missing, first_missing_frame, confidence_median, confidence_max, "
                  "weak_frames, root_speed_max, fast_root_steps, detections_flagged, jitter, foot_sliding_mm, "
                  "below_floor_fraction, floor_tilt_deg, contact_frames, warnings)");
  }
  auto get = [&](const char* k) -> py::object { return d.contains(k) ? py::object(d[k]) : py::object(py::none()); };
  if (!get("frames_declared").is_none()) q.frames_declared = get("frames_declared").cast<int64_t>();
  if (!get("frames_missing").is_none()) q.frames_missing = get("frames_missing").cast<int64_t>();
  if (!get("first_missing_frame").is_none()) q.first_missing_frame = get("first_missing_frame").cast<int64_t>();
  if (!get("confidence_median").is_none()) q.confidence_median = get("confidence_median").cast<double>();
  if (!get("confidence_max").is_none()) q.confidence_max = get("confidence_max").cast<double>();
  if (!get("weak_frames").is_none()) q.weak_frames = get("weak_frames").cast<int64_t>();
  if (!get("root_speed_max").is_none()) q.root_speed_max = get("root_speed_max").cast<double>();
  if (!get("fast_root_steps").is_none()) q.fast_root_steps = get("fast_root_steps").cast<int64_t>();
  if (!get("detections_flagged").is_none()) q.detections_flagged = get("detections_flagged").cast<int64_t>();
  if (!get("jitter").is_none()) q.jitter = get("jitter").cast<double>();
  if (!get("foot_sliding_mm").is_none()) q.foot_sliding_mm = get("foot_sliding_mm").cast<double>();
  if (!get("below_floor_fraction").is_none()) q.below_floor_fraction = get("below_floor_fraction").cast<double>();
  if (!get("floor_tilt_deg").is_none()) q.floor_tilt_deg = get("floor_tilt_deg").cast<double>();
  if (!get("contact_frames").is_none()) q.contact_frames = get("contact_frames").cast<int64_t>();
  if (!get("warnings").is_none()) q.warnings = get("warnings").cast<std::vector<std::string>>();
  if (!get("stage_seconds").is_none())
    q.stage_seconds = get("stage_seconds").cast<std::vector<std::pair<std::string, double>>>();
  if (!get("total_seconds").is_none()) q.total_seconds = get("total_seconds").cast<double>();
  return q;
}

py::dict result_to_dict(const io::CaptureResult& r) {
  py::dict d;
  for (const auto& f : kResultTensors) d[f.name] = tensor_or_none(r.*(f.member));
  d["loss"] = loss_dict(r);
  d["fps"] = r.fps;
  d["image_width"] = r.image_width;
  d["image_height"] = r.image_height;
  d["height"] = r.height;
  d["tpose_frame"] = r.tpose_frame;
  d["projection"] = r.projection;
  d["model"] = fs_str(r.model);
  d["model_hash"] = r.model_hash;
  d["report"] = report_to_dict(r.report);
  d["keypoints_source"] = r.keypoints_source;
  d["smplcap_version"] = r.smplcap_version;
  d["source"] = fs_str(r.source);
  return d;
}

io::CaptureResult result_from_dict(const py::dict& d) {
  io::CaptureResult r;
  std::set<std::string> known{"loss"};
  for (const auto& f : kResultTensors) known.insert(f.name);
  for (const char* k : kResultScalars) known.insert(k);
  for (const auto& item : d) {
    const auto k = py::str(item.first).cast<std::string>();
    SMPLCAP_CHECK(known.count(k), ConfigError, "CaptureResult: unknown field '", k,
                  "' in the dict (fields: theta, poses, betas, cameras and their _init, joints, keypoints, "
                  "keypoints_2d, detections, crop_to_image, frame_index, detection_flags, contacts, loss, fps, image_width, image_height, "
                  "height, tpose_frame, projection, model, model_hash, report, keypoints_source, smplcap_version, source)");
  }
  for (const auto& f : kResultTensors)
    if (d.contains(f.name)) r.*(f.member) = to_tensor(d[f.name], f.name);
  if (d.contains("loss") && !d["loss"].is_none())
    for (const auto& item : d["loss"].cast<py::dict>())
      r.loss[py::str(item.first).cast<std::string>()] = to_tensor(item.second, "loss");
  auto get = [&](const char* k) -> py::object { return d.contains(k) ? py::object(d[k]) : py::object(py::none()); };
  if (!get("fps").is_none()) r.fps = get("fps").cast<double>();
  if (!get("image_width").is_none()) r.image_width = get("image_width").cast<int64_t>();
  if (!get("image_height").is_none()) r.image_height = get("image_height").cast<int64_t>();
  if (!get("height").is_none()) r.height = get("height").cast<double>();
  if (!get("tpose_frame").is_none()) r.tpose_frame = get("tpose_frame").cast<int64_t>();
  if (!get("projection").is_none()) r.projection = get("projection").cast<std::string>();
  if (!get("model").is_none()) r.model = path_arg(get("model"), "model");
  if (!get("model_hash").is_none()) r.model_hash = get("model_hash").cast<std::string>();
  if (!get("report").is_none()) r.report = report_from_dict(get("report").cast<py::dict>());
  if (!get("keypoints_source").is_none()) r.keypoints_source = get("keypoints_source").cast<std::string>();
  if (!get("smplcap_version").is_none()) r.smplcap_version = get("smplcap_version").cast<std::string>();
  if (!get("source").is_none()) r.source = path_arg(get("source"), "source");
  return r;
}

/// Python's OpenPose functions take and give the 19 keypoints too: body's joint table maps them
/// (C++ io keeps OpenPose's own order, io/openpose.h). J = 19 → COCO-18; 25 / 18 pass through.
at::Tensor keypoints_as_openpose(const at::Tensor& people) {
  if (people.defined() && people.dim() >= 2 && people.size(-2) == body::kNumKeypoints)
    return body::unmap_joints(people, body::joint_map("coco18"));
  return people;
}
std::vector<at::Tensor> openpose_as_keypoints(const io::OpenPoseSequence& seq) {
  const body::JointMap& map = body::joint_map(seq.layout);
  std::vector<at::Tensor> out;
  for (const auto& p : seq.people) out.push_back(body::map_joints(p, map));
  return out;
}
}  // namespace

/// The inverse of bvh_to_dict; missing end-site keys mean none, num_frames defaults to motion's rows.
io::Bvh bvh_from_dict(const py::dict& d) {
  for (const char* key : {"names", "parents", "offsets", "channels", "frame_time", "motion"})
    if (!d.contains(key)) throw ConfigError(std::string("BVH dict: missing key '") + key + "'");
  io::Bvh b;
  auto names = d["names"].cast<std::vector<std::string>>();
  auto channels = d["channels"].cast<std::vector<std::vector<std::string>>>();
  at::Tensor parents = to_tensor(d["parents"], "parents").to(torch::kLong).reshape({-1});
  at::Tensor offsets = to_tensor(d["offsets"], "offsets").to(torch::kDouble);
  const int64_t J = static_cast<int64_t>(names.size());
  if (static_cast<int64_t>(channels.size()) != J || parents.size(0) != J || offsets.sizes() != c10::IntArrayRef({J, 3}))
    throw ConfigError(smplcap::str("BVH dict: names, parents [J], offsets [J, 3] and channels must agree on J = ", J,
                                   ", got parents ", parents.sizes(), ", offsets ", offsets.sizes(), ", channels ",
                                   channels.size()));
  for (int64_t j = 0; j < J; ++j) {
    io::BvhJoint x;
    x.name = names[static_cast<size_t>(j)];
    x.parent = static_cast<int>(parents[j].item<int64_t>());
    for (int k = 0; k < 3; ++k) x.offset[static_cast<size_t>(k)] = offsets[j][k].item<double>();
    x.channels = channels[static_cast<size_t>(j)];
    b.joints.push_back(x);
  }
  if (d.contains("end_site_parents")) {
    at::Tensor ep = to_tensor(d["end_site_parents"], "end_site_parents").to(torch::kLong).reshape({-1});
    at::Tensor eo = d.contains("end_site_offsets")
                        ? to_tensor(d["end_site_offsets"], "end_site_offsets").to(torch::kDouble)
                        : torch::zeros({ep.size(0), 3}, torch::kDouble);
    if (eo.sizes() != c10::IntArrayRef({ep.size(0), 3}))
      throw ConfigError(
          smplcap::str("BVH dict: end_site_offsets must be [E, 3] with E = ", ep.size(0), ", got ", eo.sizes()));
    for (int64_t e = 0; e < ep.size(0); ++e) {
      io::BvhEndSite s;
      s.parent = static_cast<int>(ep[e].item<int64_t>());
      for (int k = 0; k < 3; ++k) s.offset[static_cast<size_t>(k)] = eo[e][k].item<double>();
      b.end_sites.push_back(s);
    }
  }
  b.motion = to_tensor(d["motion"], "motion").to(torch::kDouble).contiguous();
  if (b.motion.dim() == 1 && b.motion.numel() == 0) b.motion = b.motion.reshape({0, b.num_channels()});
  b.num_frames = d.contains("num_frames") ? d["num_frames"].cast<int64_t>() : (b.motion.dim() ? b.motion.size(0) : 0);
  b.frame_time = d["frame_time"].cast<double>();
  return b;
}

io::CaptureResult as_capture_result(const py::handle& obj) {
  if (py::isinstance<io::CaptureResult>(obj)) return obj.cast<io::CaptureResult>();
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj) || py::hasattr(obj, "__fspath__"))
    return io::read_capture_result(path_arg(obj, "capture result"));
  if (py::isinstance<py::dict>(obj)) return result_from_dict(py::reinterpret_borrow<py::dict>(obj));
  throw ConfigError(str("expected a capture result (smplcap.io.CaptureResult, a path to one, or a dict of its fields), got ",
                        py::str(py::type::of(obj)).cast<std::string>()));
}

std::string path_arg(const py::handle& obj, const char* what) {
  py::object p = py::reinterpret_borrow<py::object>(obj);
  if (!py::isinstance<py::str>(p) && !py::isinstance<py::bytes>(p) && py::hasattr(p, "__fspath__")) p = p.attr("__fspath__")();
  if (py::isinstance<py::bytes>(p)) return p.cast<std::string>();
  if (py::isinstance<py::str>(p)) {
    PyObject* b = PyUnicode_EncodeFSDefault(p.ptr());
    if (!b) throw py::error_already_set();
    return py::reinterpret_steal<py::bytes>(b).cast<std::string>();
  }
  throw ConfigError(smplcap::str(what, ": expected a path (str, bytes or os.PathLike), got ",
                                 py::str(py::type::of(obj)).cast<std::string>()));
}

void bind_io(py::module_& m) {
  py::module_ io = m.def_submodule("io", "Model and array files: .pkl (restricted unpickler), .npz, .h5");
  io.def("read_image", &io::read_image, py::arg("path"),
         "Image file (PNG, JPEG, BMP, TIFF, WebP) → [H, W, 3] uint8 RGB (grey/RGBA converted).");
  io.def(
      "write_image", [](const std::string& path, py::object image) { io::write_image(path, to_tensor(image, "image")); },
      py::arg("path"), py::arg("image"),
      "Writes [H, W, 3] uint8 RGB or [H, W] grey (tensor or numpy); format by extension; atomic.");
  py::class_<io::VideoWriter>(io, "VideoWriter", R"doc(The one video writer (io/video_writer.h): uint8 [H, W, 3] RGB frames in.

A .mp4 path is written as H.264 or MPEG-4 Part 2, whichever this OpenCV build has, else Motion-JPEG
.avi beside it. Frames go to a temporary file renamed onto the final name by close(); a writer that is
not closed leaves nothing under the final name. Use as a context manager to close on success:

    with smplcap.io.VideoWriter("overlay.mp4", fps=30) as video:
        for frame in frames:
            video.write(frame)
)doc")
      .def(py::init([](py::object path, double fps) { return std::make_unique<io::VideoWriter>(path_arg(path, "path"), fps); }),
           py::arg("path"), py::arg("fps"))
      .def("write", [](io::VideoWriter& w, py::object rgb) { w.write(to_tensor(rgb, "frame")); }, py::arg("frame"),
           "Appends one uint8 [H, W, 3] RGB frame (tensor or numpy); every frame the first one's size.")
      .def("close", [](io::VideoWriter& w) { return fs_str(w.close()); },
           "Finishes the file and renames it onto its final name; returns that name (.avi when it fell back).")
      .def_property_readonly("frames", &io::VideoWriter::frames)
      .def_property_readonly("path", [](const io::VideoWriter& w) { return fs_str(w.path()); })
      .def("__enter__", [](io::VideoWriter& w) -> io::VideoWriter& { return w; }, py::return_value_policy::reference)
      .def("__exit__", [](io::VideoWriter& w, py::object type, py::object, py::object) {
        if (type.is_none() && w.frames() > 0) w.close();  // on an exception: no file under the final name
      });
  // io::FrameReader, held so that close() (and the context manager) can release the file.
  struct PyFrameReader {
    std::unique_ptr<io::FrameReader> r;
    std::string path;
    io::FrameReader& get() {
      SMPLCAP_CHECK(r, ConfigError, "FrameReader ", path, ": closed");
      return *r;
    }
  };
  py::class_<PyFrameReader>(io, "FrameReader", R"doc(Reads a video file or a folder of images (io/frames.h, the reader capture and the CLI use).

Frames are uint8 [H, W, 3] RGB tensors (the library's one image layout), as read_image gives them. A
folder's images (.png, .jpg, .jpeg, .bmp) are its frames in name order. fps: the file's (0 for a folder or
when unknown); count: the frames the file declares (exact for a folder); position: the next frame's index.

    with smplcap.io.FrameReader("walk.mp4") as video:
        print(video.fps, video.count, video.width, video.height)
        for frame in video:            # [H, W, 3] uint8
            ...
        video.seek(10); tenth = video.read()   # None past the end
)doc")
      .def(py::init([](py::object path) {
             PyFrameReader p;
             p.path = path_arg(path, "path");
             p.r = std::make_unique<io::FrameReader>(p.path);
             return p;
           }),
           py::arg("path"), "Opens a video file or an image folder (IoError when it cannot be opened or has no frames).")
      .def(
          "read",
          [](PyFrameReader& p) -> py::object {
            at::Tensor f;
            bool ok = false;
            {
              py::gil_scoped_release nogil;
              ok = p.get().next(f);
            }
            return ok ? py::cast(f) : py::object(py::none());
          },
          "The next frame, uint8 [H, W, 3] RGB, or None at the end (or where a damaged file stops decoding).")
      .def("seek", [](PyFrameReader& p, int64_t i) { return p.get().seek(i); }, py::arg("index"),
           "Makes read() return frame `index` next; False for a negative index or past a folder's last image.")
      .def_property_readonly("position", [](PyFrameReader& p) { return p.get().position(); })
      .def_property_readonly("fps", [](PyFrameReader& p) { return p.get().fps(); },
                             "Frames per second (the file's); 0 for an image folder or when unknown.")
      .def_property_readonly("count", [](PyFrameReader& p) { return p.get().count(); },
                             "Frames the file declares (exact for a folder; 0 when unknown). A damaged file may decode fewer.")
      .def_property_readonly("width", [](PyFrameReader& p) { return p.get().width(); })
      .def_property_readonly("height", [](PyFrameReader& p) { return p.get().height(); })
      .def_property_readonly("path", [](const PyFrameReader& p) { return fs_str(p.path); })
      .def_property_readonly("closed", [](const PyFrameReader& p) { return !p.r; })
      .def("close", [](PyFrameReader& p) { p.r.reset(); }, "Releases the file (further calls raise ConfigError).")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__",
           [](PyFrameReader& p) {
             at::Tensor f;
             bool ok = false;
             {
               py::gil_scoped_release nogil;
               ok = p.get().next(f);
             }
             if (!ok) throw py::stop_iteration();
             return f;
           })
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](PyFrameReader& p, py::object, py::object, py::object) { p.r.reset(); })
      .def("__repr__", [](const PyFrameReader& p) {
        return display_str(p.r ? smplcap::str("FrameReader('", p.path, "', ", p.r->width(), "x", p.r->height(), ", ",
                                              p.r->count(), " frames at ", p.r->fps(), " fps)")
                               : smplcap::str("FrameReader('", p.path, "', closed)"));
      });
  io.def("read_array_dict", &io::read_array_dict, py::arg("path"),
         "Reads the numeric arrays of a model file (.pkl, .npz, .h5/.hdf5) as a dict of CPU tensors.\n"
         "Chumpy objects are unwrapped to their `x`; scipy sparse matrices densified to float64; "
         "uint32/uint64 become int64. Never executes pickle code.");
  io.def(
      "write_array_dict",
      [](const std::string& path, const std::map<std::string, py::object>& arrays, py::object chumpy_keys,
         py::object sparse_keys, py::object strings, bool compress) {
        std::map<std::string, at::Tensor> t;
        for (const auto& [k, v] : arrays) t[k] = to_tensor(v, k.c_str());
        io::ArrayDictWriteOptions o;
        if (!chumpy_keys.is_none()) o.chumpy_keys(chumpy_keys.cast<std::set<std::string>>());
        if (!sparse_keys.is_none()) o.sparse_keys(sparse_keys.cast<std::set<std::string>>());
        if (!strings.is_none()) o.strings(strings.cast<std::map<std::string, std::string>>());
        o.compress(compress);
        py::gil_scoped_release release;
        io::write_array_dict(path, t, o);
      },
      py::arg("path"), py::arg("arrays"), py::arg("chumpy_keys") = py::none(), py::arg("sparse_keys") = py::none(),
      py::arg("strings") = py::none(), py::arg("compress") = false,
      "Writes a dict of arrays atomically; .pkl uses the official SMPL layout (chumpy Ch for "
      "v_template/shapedirs/J/weights/posedirs, csc_matrix for J_regressor/cocoplus_regressor, "
      "bs_style='lbs', bs_type='lrotmin'). None keeps each default.");
  io.def(
      "read_npz",
      [](const std::string& path) {
        auto arrays = io::read_npz(path);
        py::dict d;
        for (auto& [k, a] : arrays) d[py::str(k)] = a.is_string() ? py::cast(a.strings) : py::cast(a.tensor);
        return d;
      },
      py::arg("path"), "Reads an .npz: numeric arrays as tensors, string arrays as flat lists of str (C order).");
  io.def(
      "write_npz",
      [](const std::string& path, const std::map<std::string, py::object>& arrays, bool compress) {
        std::map<std::string, at::Tensor> t;
        for (const auto& [k, v] : arrays) t[k] = to_tensor(v, k.c_str());
        py::gil_scoped_release release;
        io::write_npz(path, t, compress);
      },
      py::arg("path"), py::arg("arrays"), py::arg("compress") = false, "Writes tensors to an .npz atomically.");
  io.def(
      "unpickle_file", [](const std::string& path) { return to_python(io::unpickle_file(path), 0); }, py::arg("path"),
      "Loads a pickle with the restricted unpickler (numpy/scipy/chumpy data only). ndarrays become "
      "tensors (or lists of str); chumpy/sparse objects become dicts with '__class__', 'args', 'state' "
      "(sparse: also 'dense').");

  io.def(
      "write_openpose",
      [](const std::string& folder, const py::object& people, const std::string& stem, int64_t first_frame) {
        // [N, P, J, 3] or a list of [P_t, J, 3]; J = 19 (the library's keypoints, written as COCO-18
        // through body's joint table; head top has no COCO-18 joint) or OpenPose's own 25 / 18.
        std::vector<at::Tensor> frames;
        if (THPVariable_Check(people.ptr())) {
          auto t = THPVariable_Unpack(people.ptr());
          SMPLCAP_CHECK(t.dim() == 4, ConfigError, "write_openpose: people is [N, P, J, 3] or a list of [P, J, 3], got ",
                        t.sizes());
          for (int64_t i = 0; i < t.size(0); ++i) frames.push_back(t[i]);
        } else {
          for (const auto& item : people) frames.push_back(to_tensor(item, "people"));
        }
        for (auto& f : frames) f = keypoints_as_openpose(f);
        std::vector<std::string> files;
        {
          py::gil_scoped_release release;
          files = io::write_openpose(folder, frames, stem, first_frame);
        }
        return fs_str_list(files);
      },
      py::arg("folder"), py::arg("people"), py::arg("stem") = "frame", py::arg("first_frame") = 0,
      "Writes OpenPose JSON files that read_openpose reads back, one <stem>_<12-digit frame>_keypoints.json per\n"
      "frame (atomically): people [N, P, J, 3] or a list of [P_t, J, 3] (x px, y px, confidence), J = 19 (the\n"
      "library's keypoints, written in the COCO-18 layout), 25 (BODY_25) or 18 (COCO-18). Returns the file paths.");
  io.def(
      "write_openpose_file",
      [](const std::string& path, const at::Tensor& people) { io::write_openpose_file(path, keypoints_as_openpose(people)); },
      py::arg("path"), py::arg("people"),
         "One OpenPose JSON file from people [P, 19|25|18, 3] (19: the library's keypoints) (atomic).");
  io.def(
      "read_openpose",
      [](const std::string& folder, bool padded) -> py::object {
        auto seq = io::read_openpose(folder);
        const auto people = openpose_as_keypoints(seq);
        if (padded) return py::cast(io::pad_people(people));
        return py::cast(people);
      },
      py::arg("folder"), py::arg("padded") = true,
      "Every *_keypoints.json of a folder (BODY_25 or COCO-18, mapped to the 19 keypoints) → [N, P, 19, 3]\n"
      "(x px, y px, confidence; absent people zero), or with padded=False a list of [P_t, 19, 3].");
  io.def(
      "read_openpose_sequence",
      [](const std::string& folder) {
        auto seq = io::read_openpose(folder);
        py::dict d;
        d["files"] = fs_str_list(seq.files);
        d["frame_index"] = seq.frame_index;
        d["people"] = openpose_as_keypoints(seq);
        d["raw"] = seq.people;
        d["layout"] = seq.layout;
        return d;
      },
      py::arg("folder"),
      "read_openpose with file names, frame numbers, the layout ('body25'/'coco18', a joint map name) and\n"
      "'raw', the people in OpenPose's own order (C++ io::OpenPoseSequence::people).");
  io.def("read_openpose_file", &io::read_openpose_file, py::arg("path"),
         "One OpenPose JSON file → [P, J, 3] in its own joint order (J = 25 or 18).");
  io.def(
      "openpose_to_keypoints",
      [](const at::Tensor& op) { return body::map_joints(op, body::joint_map(io::openpose_layout(op))); },
      py::arg("openpose"),
      "[..., 25|18, 3] BODY_25/COCO-18 → [..., 19, 3] (head top absent: zeros): body.map_joints with the\n"
      "joint map io.openpose_layout names.");
  io.def("openpose_layout", &io::openpose_layout, py::arg("people"),
         "'body25' (J = 25) or 'coco18' (J = 18) for OpenPose people [..., J, 3]: the name of body's joint map.");
  io.def(
      "read_bvh",
      [](const std::string& path) {
        io::Bvh b;
        {
          py::gil_scoped_release release;
          b = io::read_bvh(path);
        }
        return bvh_to_dict(b);
      },
      py::arg("path"),
      "Reads a BVH file (tabs, CRLF/LF, any channel order, End Sites) into a dict: names [J] (str), "
      "parents (J,) int64 (-1 = root), offsets (J, 3), channels [J] lists of channel names in file order, "
      "end_site_parents (E,), end_site_offsets (E, 3), num_frames, frame_time (s), motion (F, C) float64, "
      "source. Joints are in depth-first file order. FormatError names the file and line.");
  io.def(
      "write_bvh",
      [](const std::string& path, const py::dict& bvh, int precision) {
        io::Bvh b = bvh_from_dict(bvh);
        io::BvhWriteOptions o;
        o.precision(precision);
        py::gil_scoped_release release;
        io::write_bvh(b, path, o);
      },
      py::arg("path"), py::arg("bvh"), py::arg("precision") = -1,
      "Writes a BVH dict (as read_bvh returns) atomically. precision: decimals per number; -1 = the shortest "
      "text that reads back to the identical value.");
  py::class_<io::CaptureResult> cr(io, "CaptureResult", R"doc(A capture result (io::CaptureResult): the one type for a capture's per-frame SMPL motion.

What smplcap.video.capture returns, read_capture_result reads and write_capture_result writes, and what
smplcap.bvh.write, smplcap.fuse, smplcap.compare and smplcap.write_motion_outputs take. Fields (C++ names;
tensors are torch tensors or None; N frames):
  theta, theta_init [N,85] HMR order [s, tx, ty | pose 72 | betas 10]; poses/_init [N,72] axis-angle;
  betas/_init [N,10]; cameras/_init [N,3] (s, tx, ty, normalised crop frame) -- theta or
  cameras+poses+betas is required, derive_parameters() makes the other form;
  joints/_init [N,24,3] and keypoints/_init [N,19,3] (model frame, m); keypoints_2d/_init [N,19,2] and
  detections [N,19,3] (image pixels); crop_to_image [N,2,3] float64; frame_index [N] int64;
  detection_flags [N] int64 (video::check_detections bits, 0 = held); contacts [N,2] int64 (left, right
  foot in contact, mocap::assess_world; None = no floor found);
  loss: dict of [windows, iterations] per term; fps (0 = unknown, frame_rate() applies 30),
  image_width, image_height, height (m, NaN unknown), tpose_frame (-1 none), projection ('paper'|'hmr'),
  model, model_hash (SHA-256 of its arrays), report (a dict: frames missing, plausibility; docs/video.md),
  smplcap_version, source (the file it was read from).
CaptureResult(d) builds one from a dict of these fields; to_dict() returns that dict.)doc");
  cr.def(py::init<>())
      .def(py::init([](const py::dict& d) { return result_from_dict(d); }), py::arg("fields"),
           "From a dict of the fields (as to_dict() returns; missing fields keep their defaults).")
      .def_static("from_dict", [](const py::dict& d) { return result_from_dict(d); }, py::arg("fields"))
      .def("to_dict", &result_to_dict, "Every field by name (tensors or None, loss as a dict).");
  for (const auto& f : kResultTensors) {
    auto member = f.member;
    const char* name = f.name;
    cr.def_property(
        name, [member](const io::CaptureResult& r) { return tensor_or_none(r.*member); },
        [member, name](io::CaptureResult& r, const py::object& v) { r.*member = to_tensor(v, name); });
  }
  cr.def_property(
        "loss", &loss_dict,
        [](io::CaptureResult& r, const py::dict& d) {
          r.loss.clear();
          for (const auto& item : d) r.loss[py::str(item.first).cast<std::string>()] = to_tensor(item.second, "loss");
        },
        "Loss terms by name ('2d', '3d_init', 'smooth', 'height', 'total'): [windows, iterations]. A copy: assign a "
        "dict to change it.")
      .def_readwrite("fps", &io::CaptureResult::fps, "Frames per second; 0 = unknown (frame_rate() gives 30).")
      .def_readwrite("image_width", &io::CaptureResult::image_width)
      .def_readwrite("image_height", &io::CaptureResult::image_height)
      .def_readwrite("height", &io::CaptureResult::height, "Subject height (m), NaN if unknown.")
      .def_readwrite("tpose_frame", &io::CaptureResult::tpose_frame)
      .def_readwrite("projection", &io::CaptureResult::projection)
      .def_property(
          "model", [](const io::CaptureResult& r) { return fs_str(r.model); },
          [](io::CaptureResult& r, const py::object& v) { r.model = path_arg(v, "model"); },
          "The body model file's path ('<synthetic>' for the built-in model).")
      .def_readwrite("model_hash", &io::CaptureResult::model_hash,
                     "SHA-256 of the capture's body model (SMPL.hash); '' = not recorded. bvh.write, "
                     "write_motion_outputs, fuse and compare refuse a model with another hash.")
      .def_property(
          "report", [](const io::CaptureResult& r) { return report_to_dict(r.report); },
          [](io::CaptureResult& r, const py::dict& d) { r.report = report_from_dict(d); },
          "The capture's report (a copy; assign a dict to change it): frames_declared, frames_missing, "
          "first_missing_frame (-1 none), confidence_median, confidence_max, weak_frames, root_speed_max (m/s), "
          "fast_root_steps, detections_flagged, jitter (m/s^3), foot_sliding_mm (mm/frame), below_floor_fraction, "
          "floor_tilt_deg, contact_frames, warnings (list of sentences). -1 / NaN: not measured. docs/video.md.")
      .def_readwrite("keypoints_source", &io::CaptureResult::keypoints_source,
                     "The 2D source of detections, one of 'movenet-lightning', 'movenet-thunder', 'given', or 'openpose' "
                     "and the folder after a colon; empty when unknown.")
      .def_readwrite("smplcap_version", &io::CaptureResult::smplcap_version)
      .def_property(
          "source", [](const io::CaptureResult& r) { return fs_str(r.source); },
          [](io::CaptureResult& r, const py::object& v) { r.source = path_arg(v, "source"); })
      .def_property_readonly("num_frames", &io::CaptureResult::num_frames)
      .def("frame_rate", &io::CaptureResult::frame_rate, "fps when known (> 0), else 30 (io::kDefaultFps).")
      .def("derive_parameters", &io::CaptureResult::derive_parameters, py::return_value_policy::reference_internal,
           "Fills theta from cameras/poses/betas or the reverse (and for *_init); returns self.")
      .def("slice_frames", &io::CaptureResult::slice_frames, py::arg("start"), py::arg("count"),
           "Frames [start, start + count) of every per-frame tensor (loss curves and metadata kept).")
      .def(
          "select_frames", [](const io::CaptureResult& r, py::object rows) { return r.select_frames(to_tensor(rows, "rows")); },
          py::arg("rows"),
          "The frames at these rows (int [M]) of every per-frame tensor; frame_index goes with them, so the\n"
          "kept frames keep their numbers and times (compare matches frames by time).")
      .def("validate", &io::CaptureResult::validate, py::arg("what") = "capture result",
           "ConfigError naming the field when a shape, fps or projection is wrong.")
      .def("__repr__", [](const io::CaptureResult& r) {
        return display_str(str("CaptureResult(", r.num_frames(), " frames, fps=", r.fps, ", projection='", r.projection, "'",
                               r.source.empty() ? std::string() : ", source='" + r.source + "'", ")"));
      });
  io.attr("DEFAULT_FPS") = io::kDefaultFps;
  io.def(
      "read_capture_result", [](const py::object& path) { return io::read_capture_result(path_arg(path, "path")); },
      py::arg("path"),
      "Reads a capture result file (theta, or poses+betas+cameras, required) into a CaptureResult (float64; missing\n"
      "optional datasets are None). FormatError names the file and the dataset.");
  io.def(
      "write_capture_result",
      [](const py::object& path, const py::object& result) {
        io::write_capture_result(path_arg(path, "path"), as_capture_result(result));
      },
      py::arg("path"), py::arg("result"),
      "Writes a CaptureResult (or a dict of its fields) atomically, every defined field included.");
}

}  // namespace smplcap::python
