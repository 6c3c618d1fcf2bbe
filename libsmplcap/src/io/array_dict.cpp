// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/array_dict.h"

#include <torch/types.h>

#include <filesystem>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/pickle.h"

namespace smplcap::io {

namespace {

const char* kSupported = "supported: .pkl, .npz, .h5, .hdf5";

std::map<std::string, at::Tensor> read_pkl(const std::string& path) {
  PyValuePtr root = unpickle_file(path);
  SMPLCAP_CHECK(root->kind == PyKind::Dict, FormatError, path, ": expected a pickled dict at the top level, got ",
                describe(root));
  std::map<std::string, at::Tensor> out;
  for (const auto& [k, v] : root->entries) {
    if (!k || k->kind != PyKind::String) continue;
    const std::string key = k->str();
    at::Tensor t = pyvalue_to_tensor(v, str(path, ": key '", key, "'"));
    // Only arrays and array-like objects; plain Python scalars are not model arrays.
    if (t.defined() && v->kind != PyKind::Bool && v->kind != PyKind::Int && v->kind != PyKind::Float) out[key] = t;
  }
  return out;
}

}  // namespace

std::map<std::string, at::Tensor> read_array_dict(const std::string& path) {
  std::error_code ec;
  SMPLCAP_CHECK(std::filesystem::exists(path, ec), IoError, path, ": no such file");
  const std::string ext = file_extension(path);
  if (ext == ".pkl") return read_pkl(path);
  if (ext == ".npz") {
    std::map<std::string, at::Tensor> out;
    for (auto& [k, a] : read_npz(path))
      if (!a.is_string()) out[k] = a.tensor;
    return out;
  }
  if (ext == ".h5" || ext == ".hdf5") {
    H5File f(path);
    std::map<std::string, at::Tensor> out;
    for (const std::string& k : f.keys("/")) {
      if (f.is_group(k) || f.is_string(k)) continue;
      out[k] = f.read(k);
    }
    return out;
  }
  throw FormatError(str(path, ": unknown model file extension '", ext, "' (", kSupported, ")"));
}

void write_array_dict(const std::string& path, const std::map<std::string, at::Tensor>& arrays,
                      const ArrayDictWriteOptions& opts) {
  const std::string ext = file_extension(path);
  for (const auto& [k, t] : arrays) {
    SMPLCAP_CHECK(!k.empty(), ConfigError, path, ": empty key");
    SMPLCAP_CHECK(t.defined(), ConfigError, path, ": key '", k, "': undefined tensor");
    SMPLCAP_CHECK(!opts.strings().count(k), ConfigError, path, ": key '", k, "' is both an array and a string entry");
  }
  if (ext == ".pkl") {
    auto root = PyValue::dict();
    for (const auto& [k, t] : arrays) {
      if (opts.chumpy_keys().count(k)) {
        root->set_item(k, make_chumpy(t));
      } else if (opts.sparse_keys().count(k)) {
        SMPLCAP_CHECK(t.dim() == 2, ConfigError, path, ": key '", k, "' must be 2-D to be written as a sparse matrix, got ",
                      t.dim(), "-D");
        root->set_item(k, make_csc_matrix(t));
      } else {
        root->set_item(k, PyValue::array(t));
      }
    }
    for (const auto& [k, s] : opts.strings()) root->set_item(k, PyValue::from_string(s));
    write_pickle(path, root);
    return;
  }
  if (ext == ".npz") {
    std::map<std::string, NpyArray> out;
    for (const auto& [k, t] : arrays) {
      NpyArray a;
      a.tensor = t;
      out[k] = a;
    }
    for (const auto& [k, s] : opts.strings()) {
      NpyArray a;
      a.descr = "<U";
      a.strings = {s};
      out[k] = a;  // 0-d string array, as np.savez(bs_style='lbs') writes
    }
    write_npz(path, out, opts.compress());
    return;
  }
  if (ext == ".h5" || ext == ".hdf5") {
    H5File::create_atomic(path, [&](H5File& f) {
      for (const auto& [k, t] : arrays) f.write(k, t, opts.compress() ? 4 : 0);
      for (const auto& [k, s] : opts.strings()) f.write_strings(k, {s});
    });
    return;
  }
  throw FormatError(str(path, ": unknown model file extension '", ext, "' (", kSupported, ")"));
}

}  // namespace smplcap::io
