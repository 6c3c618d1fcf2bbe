// SPDX-License-Identifier: BSD-3-Clause
// The `smplcap._smplcap` extension: one bind_<module>() per file, registered in a fixed order.
#include <torch/types.h>

#include <cstring>

#include "bind.h"
#include "smplcap/core/error.h"

namespace py = pybind11;

namespace smplcap::python {
void bind_video(py::module_& m);  // bind_video.cpp
}

PYBIND11_MODULE(_smplcap, m) {
  m.doc() = "smplcap native core (libtorch); import the `smplcap` package instead of this module.";
  // torch must be imported first so its tensor type casters are registered.
  py::module_::import("torch");

  // Error is the base of everything the library raises; each subclass also derives from the
  // matching built-in (OSError, ValueError), so `except OSError` works as users expect.
  py::object builtins = py::module_::import("builtins");
  py::object type = builtins.attr("type");
  auto make = [&](const char* name, py::tuple bases, const char* doc) {
    py::dict ns;
    ns["__doc__"] = doc;
    ns["__module__"] = "smplcap";
    py::object cls = type(name, bases, ns);
    m.attr(name) = cls;
    return cls;
  };
  // Handles (leaked references): these live as long as the interpreter and must not be decref'd at exit.
  static py::handle error = make("Error", py::make_tuple(builtins.attr("Exception")), "Base of smplcap's errors.").release();
  static py::handle io_error = make("IoError", py::make_tuple(py::reinterpret_borrow<py::object>(error), builtins.attr("OSError")),
                                    "A file could not be opened, read or written.").release();
  static py::handle format_error = make("FormatError", py::make_tuple(py::reinterpret_borrow<py::object>(error), builtins.attr("ValueError")),
                                        "A file's content is not what its format requires.").release();
  static py::handle config_error = make("ConfigError", py::make_tuple(py::reinterpret_borrow<py::object>(error), builtins.attr("ValueError")),
                                        "An argument or option is invalid.").release();
  py::register_exception_translator([](std::exception_ptr p) {
    // A message may hold bytes that are not UTF-8 (a file name, a line of a Latin-1 file):
    // PyErr_SetString would then raise with an empty message, so undecodable bytes are shown as
    // \xNN escapes instead.
    auto set = [](py::handle type, const char* what) {
      PyObject* msg = PyUnicode_DecodeUTF8(what, static_cast<Py_ssize_t>(std::strlen(what)), "backslashreplace");
      if (!msg) {
        PyErr_Clear();
        PyErr_SetString(type.ptr(), "(the error message could not be decoded)");
        return;
      }
      PyErr_SetObject(type.ptr(), msg);
      Py_DECREF(msg);
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const smplcap::IoError& e) {
      set(io_error, e.what());
    } catch (const smplcap::FormatError& e) {
      set(format_error, e.what());
    } catch (const smplcap::ConfigError& e) {
      set(config_error, e.what());
    } catch (const smplcap::Error& e) {
      set(error, e.what());
    }
  });

  smplcap::python::bind_core(m);
  smplcap::python::bind_geometry(m);
  smplcap::python::bind_io(m);
  smplcap::python::bind_camera(m);
  smplcap::python::bind_body(m);
  smplcap::python::bind_nets(m);
  smplcap::python::bind_losses(m);
  smplcap::python::bind_render(m);
  smplcap::python::bind_data(m);
  smplcap::python::bind_eval(m);
  smplcap::python::bind_keypoints(m);
  smplcap::python::bind_mocap(m);
  smplcap::python::bind_video(m);
  smplcap::python::bind_train(m);
  smplcap::python::bind_demo(m);
}
