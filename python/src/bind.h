// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// One bind_<module>() per binding file (as Open3D does), called in a fixed order from module.cpp.
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <torch/csrc/autograd/python_variable.h>
#include <torch/csrc/utils/pybind.h>

#include <algorithm>
#include <string>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/capture_result.h"

namespace py = pybind11;

namespace smplcap::python {

void bind_core(py::module_& m);
void bind_geometry(py::module_& m);
void bind_io(py::module_& m);
void bind_body(py::module_& m);
void bind_camera(py::module_& m);
void bind_nets(py::module_& m);
void bind_losses(py::module_& m);
void bind_data(py::module_& m);
void bind_render(py::module_& m);
void bind_eval(py::module_& m);
void bind_keypoints(py::module_& m);
void bind_mocap(py::module_& m);
void bind_train(py::module_& m);
void bind_demo(py::module_& m);

/// Accepts a torch tensor or anything numpy can turn into an array (lists, numpy arrays) and
/// returns a tensor; None → undefined tensor. `name` appears in the error message.
at::Tensor to_tensor(const py::handle& obj, const char* name);

/// A capture result from a smplcap.io.CaptureResult, a path to a result file (str or PathLike;
/// read), or a dict of its fields (bind_io.cpp). ConfigError for anything else.
io::CaptureResult as_capture_result(const py::handle& obj);

/// A BVH as smplcap.io.read_bvh returns it (a dict) → io::Bvh (bind_io.cpp); missing end-site keys
/// mean none, num_frames defaults to the motion's rows.
io::Bvh bvh_from_dict(const py::dict& d);

/// A path for Python: its bytes decoded as the file system's names are (UTF-8 with surrogateescape,
/// os.fsdecode), so a name that is not UTF-8 comes back as the str os.listdir gives for it.
inline py::str fs_str(const std::string& path) {
  PyObject* s = PyUnicode_DecodeFSDefaultAndSize(path.data(), static_cast<Py_ssize_t>(path.size()));
  if (!s) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(s);
}
/// Text for people (a repr, a message) that may hold a path's non-UTF-8 bytes: shown as \xNN.
inline py::str display_str(const std::string& text) {
  PyObject* s = PyUnicode_DecodeUTF8(text.data(), static_cast<Py_ssize_t>(text.size()), "backslashreplace");
  if (!s) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(s);
}
/// The same for a list of paths.
inline py::list fs_str_list(const std::vector<std::string>& paths) {
  py::list out;
  for (const auto& p : paths) out.append(fs_str(p));
  return out;
}

/// A path argument as the bytes the file system uses: a str (encoded as os.fsencode does, so the
/// surrogates of a non-UTF-8 name become its bytes again), bytes, or an os.PathLike. ConfigError
/// naming `what` for anything else.
std::string path_arg(const py::handle& obj, const char* what);

/// The native (C++) object behind a Python wrapper: smplcap.Hmr, smplcap.Discriminator and
/// smplcap.SMPL are torch.nn.Modules that keep theirs behind `_native_object()` (python/smplcap/_modules.py).
/// Anything else is returned as it is.
inline py::object unwrap_native(const py::handle& obj) {
  if (!obj.is_none() && py::hasattr(obj, "_native_object")) return obj.attr("_native_object")();
  return py::reinterpret_borrow<py::object>(obj);
}

/// An Options struct's field as a Python keyword option: the name, its Python type (the stubs show
/// it, python/make_stubs.py), how Python sets it and how it reads back. One table per Options struct
/// (refine_fields, capture_fields in bind_video.cpp; fuse_fields, export_fields in bind_mocap.cpp) is
/// the one list behind the keyword options, their listing (option_rows) and the stubs; the defaults
/// are read from a default-constructed Options, never repeated in the bindings.
template <class Options>
struct OptionField {
  const char* name;
  const char* type;
  void (*set)(Options&, py::handle);
  py::object (*get)(const Options&);
};

/// A field whose setter and getter are the TORCH_ARG of the same name (C++ type CPPTYPE).
#define SMPLCAP_OPTION_FIELD(OPTIONS, NAME, PYTYPE, CPPTYPE)                                            \
  ::smplcap::python::OptionField<OPTIONS> {                                                           \
    #NAME, PYTYPE, [](OPTIONS& o, py::handle v) { o.NAME(v.cast<CPPTYPE>()); },                       \
        [](const OPTIONS& o) -> py::object { return py::cast(o.NAME()); }                              \
  }

/// (name, type, default) rows of `fields`, the defaults those of a default-constructed Options.
template <class Options>
py::list option_rows(const std::vector<OptionField<Options>>& fields) {
  const Options defaults;
  py::list rows;
  for (const auto& f : fields) rows.append(py::make_tuple(f.name, f.type, f.get(defaults)));
  return rows;
}

/// Sets the keyword options `kw` on `o` through `fields`; ConfigError naming `what` and the options
/// it knows for an unknown one, and naming the option and its type for a value of another type.
template <class Options>
void apply_option_fields(Options& o, const py::dict& kw, const std::vector<OptionField<Options>>& fields,
                         const char* what) {
  for (const auto& item : kw) {
    const auto k = item.first.cast<std::string>();
    auto it = std::find_if(fields.begin(), fields.end(), [&](const OptionField<Options>& f) { return k == f.name; });
    if (it == fields.end()) {
      std::string names;
      for (const auto& f : fields) names += (names.empty() ? "" : ", ") + std::string(f.name);
      throw ConfigError(smplcap::str(what, ": unknown option '", k, "' (", names, ")"));
    }
    try {
      it->set(o, item.second);
    } catch (const py::cast_error&) {
      throw ConfigError(smplcap::str(what, ": option '", k, "' expects ", it->type, ", got ",
                                     py::repr(item.second).cast<std::string>()));
    }
  }
}

}  // namespace smplcap::python
