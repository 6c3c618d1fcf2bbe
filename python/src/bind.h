// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// One bind_<module>() per binding file (as Open3D does), called in a fixed order from module.cpp.
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <torch/csrc/autograd/python_variable.h>
#include <torch/csrc/utils/pybind.h>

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

}  // namespace smplcap::python
