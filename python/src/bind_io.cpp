// SPDX-License-Identifier: BSD-3-Clause
// smplcap.io: model files (.pkl via the restricted unpickler, .npz, .h5) and npz/pickle helpers.
#include <torch/torch.h>

#include "bind.h"
#include "smplcap/core/error.h"
#include "smplcap/io/array_dict.h"
#include "smplcap/io/npy.h"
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

}  // namespace

void bind_io(py::module_& m) {
  py::module_ io = m.def_submodule("io", "Model and array files: .pkl (restricted unpickler), .npz, .h5");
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
        if (!chumpy_keys.is_none()) o.chumpy_keys = chumpy_keys.cast<std::set<std::string>>();
        if (!sparse_keys.is_none()) o.sparse_keys = sparse_keys.cast<std::set<std::string>>();
        if (!strings.is_none()) o.strings = strings.cast<std::map<std::string, std::string>>();
        o.compress = compress;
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
}

}  // namespace smplcap::python
