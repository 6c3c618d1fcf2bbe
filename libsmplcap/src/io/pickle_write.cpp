// SPDX-License-Identifier: BSD-3-Clause
// The pickle writer (io/pickle.h): protocol-2 pickles of PyValue trees, chumpy and scipy values.
#include "smplcap/io/pickle.h"

#include <torch/types.h>

#include <cmath>
#include <cstring>
#include <unordered_map>

#include "io_detail.h"
#include "pickle_detail.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

// ---- Writer ---------------------------------------------------------------------------------------

PyValuePtr make_chumpy(const at::Tensor& x) {
  auto state = PyValue::dict();
  state->set_item("x", PyValue::array(x));
  state->set_item("_dirty_vars", PyValue::set());
  state->set_item("_itr", PyValue::none());
  state->set_item("_make_dense", PyValue::from_bool(false));
  state->set_item("_make_sparse", PyValue::from_bool(false));
  state->set_item("_depends_on_deps", PyValue::dict());
  return PyValue::object("chumpy.ch", "Ch", PyValue::tuple(), state);
}

PyValuePtr make_csc_matrix(const at::Tensor& dense_in) {
  SMPLCAP_CHECK(dense_in.defined() && dense_in.dim() == 2, ConfigError, "make_csc_matrix: expected a 2-D tensor");
  at::Tensor dense = dense_in.detach().to(at::kCPU).to(at::kDouble).contiguous();
  const int64_t rows = dense.size(0), cols = dense.size(1);
  const double* p = dense.data_ptr<double>();
  std::vector<double> data;
  std::vector<int32_t> indices, indptr{0};
  for (int64_t j = 0; j < cols; ++j) {
    for (int64_t i = 0; i < rows; ++i) {
      double v = p[i * cols + j];
      if (v != 0.0) {
        data.push_back(v);
        indices.push_back(static_cast<int32_t>(i));
      }
    }
    indptr.push_back(static_cast<int32_t>(data.size()));
  }
  auto state = PyValue::dict();
  state->set_item("_shape", PyValue::tuple({PyValue::from_int(rows), PyValue::from_int(cols)}));
  state->set_item("maxprint", PyValue::from_int(50));
  state->set_item("indices", PyValue::array(at::tensor(at::ArrayRef<int32_t>(indices), at::kInt).clone()));
  state->set_item("indptr", PyValue::array(at::tensor(at::ArrayRef<int32_t>(indptr), at::kInt).clone()));
  state->set_item("data", PyValue::array(at::tensor(at::ArrayRef<double>(data), at::kDouble).clone()));
  return PyValue::object("scipy.sparse.csc", "csc_matrix", PyValue::tuple(), state);
}

namespace {

class PickleWriter {
 public:
  std::string finish(const PyValuePtr& v) {
    out_ += "\x80\x02";
    save(v, 0);
    out_ += '.';
    return std::move(out_);
  }

 private:
  void op(char c) { out_ += c; }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) out_ += static_cast<char>((v >> (8 * i)) & 0xFF);
  }
  void global(const std::string& module, const std::string& name) {
    // Python 3 at protocol 2 maps builtins → __builtin__ (fix_imports).
    op('c');
    out_ += (module == "builtins" ? std::string("__builtin__") : module) + "\n" + name + "\n";
  }
  void unicode(const std::string& s) {
    op('X');
    u32(static_cast<uint32_t>(s.size()));
    out_ += s;
  }
  void bytes(const std::string& b) {
    if (b.empty()) {  // Python 3: bytes() via REDUCE
      global("__builtin__", "bytes");
      op(')');
      op('R');
      return;
    }
    global("_codecs", "encode");
    unicode(detail::latin1_to_utf8(b));
    unicode("latin1");
    op('\x86');
    op('R');
  }
  void integer(int64_t v) {
    if (v >= 0 && v < 256) {
      op('K');
      out_ += static_cast<char>(v);
    } else if (v >= 0 && v < 65536) {
      op('M');
      out_ += static_cast<char>(v & 0xFF);
      out_ += static_cast<char>((v >> 8) & 0xFF);
    } else if (v >= INT32_MIN && v <= INT32_MAX) {
      op('J');
      u32(static_cast<uint32_t>(static_cast<int32_t>(v)));
    } else {
      // LONG1: minimal little-endian two's complement.
      std::string b;
      uint64_t u = static_cast<uint64_t>(v);
      for (int i = 0; i < 8; ++i) b += static_cast<char>((u >> (8 * i)) & 0xFF);
      while (b.size() > 1) {
        uint8_t last = static_cast<uint8_t>(b.back()), prev = static_cast<uint8_t>(b[b.size() - 2]);
        if ((last == 0x00 && !(prev & 0x80)) || (last == 0xFF && (prev & 0x80))) b.pop_back();
        else break;
      }
      op('\x8a');
      out_ += static_cast<char>(b.size());
      out_ += b;
    }
  }
  void items_tuple(const std::vector<PyValuePtr>& items, int depth) {
    if (items.empty()) {
      op(')');
      return;
    }
    if (items.size() <= 3) {
      for (const auto& it : items) save(it, depth + 1);
      op(static_cast<char>(0x84 + items.size()));
      return;
    }
    op('(');
    for (const auto& it : items) save(it, depth + 1);
    op('t');
  }
  void dtype(const std::string& descr) {
    global("numpy", "dtype");
    unicode(descr.substr(1));
    op('\x89');  // align=False
    op('\x88');  // copy=True
    op('\x87');
    op('R');
    // state: (3, byteorder, None, None, None, elsize, alignment, flags)
    op('(');
    integer(3);
    unicode(descr.substr(0, 1));
    op('N');
    op('N');
    op('N');
    if (descr[1] == 'U') {
      const int64_t n = std::stoll(descr.substr(2));
      integer(4 * n);
      integer(4);
      integer(8);
    } else {
      integer(-1);
      integer(-1);
      integer(0);
    }
    op('t');
    op('b');
  }
  void ndarray(const PyValue& a, int depth) {
    global("numpy.core.multiarray", "_reconstruct");
    global("numpy", "ndarray");
    integer(0);
    op('\x85');
    bytes("b");
    op('\x87');
    op('R');
    op('(');
    integer(1);
    std::vector<PyValuePtr> dims;
    for (int64_t s : a.shape) dims.push_back(PyValue::from_int(s));
    items_tuple(dims, depth);
    std::string raw;
    if (a.tensor.defined()) {
      at::Tensor t = a.tensor.detach().to(at::kCPU).contiguous();
      dtype(detail::numpy_descr(t.scalar_type()));
      op('\x89');
      raw.assign(static_cast<const char*>(t.data_ptr()), static_cast<size_t>(t.numel()) * t.element_size());
    } else {
      size_t maxlen = static_cast<size_t>(std::stoll(a.descr.substr(2)));
      dtype("<U" + std::to_string(maxlen));
      op('\x89');
      for (const auto& s : a.strings) {
        std::u32string u = detail::decode_utf8_lenient(s);
        for (size_t i = 0; i < maxlen; ++i) {
          uint32_t cp = i < u.size() ? static_cast<uint32_t>(u[i]) : 0;
          for (int k = 0; k < 4; ++k) raw += static_cast<char>((cp >> (8 * k)) & 0xFF);
        }
      }
    }
    bytes(raw);
    op('t');
    op('b');
  }

  void save(const PyValuePtr& v, int depth) {
    SMPLCAP_CHECK(v, ConfigError, "pickle_dumps: null value");
    SMPLCAP_CHECK(depth < 500, ConfigError, "pickle_dumps: value nested too deeply");
    switch (v->kind) {
      case PyKind::None: op('N'); break;
      case PyKind::Bool: op(v->boolean ? '\x88' : '\x89'); break;
      case PyKind::Int:
        SMPLCAP_CHECK(!v->big_int, ConfigError, "pickle_dumps: integers beyond 64 bits are not supported");
        integer(v->integer);
        break;
      case PyKind::Float: {
        op('G');
        uint64_t bits;
        std::memcpy(&bits, &v->real, 8);
        for (int i = 7; i >= 0; --i) out_ += static_cast<char>((bits >> (8 * i)) & 0xFF);
        break;
      }
      case PyKind::String: unicode(v->str()); break;
      case PyKind::Bytes: bytes(v->text); break;
      case PyKind::Tuple: items_tuple(v->items, depth); break;
      case PyKind::List:
        op(']');
        batched(v->items, depth, 'e');
        break;
      case PyKind::Set:
        global("__builtin__", "set");
        op(']');
        batched(v->items, depth, 'e');
        op('\x85');
        op('R');
        break;
      case PyKind::Dict:
        op('}');
        for (size_t i = 0; i < v->entries.size(); i += 1000) {
          op('(');
          for (size_t k = i; k < std::min(v->entries.size(), i + 1000); ++k) {
            save(v->entries[k].first, depth + 1);
            save(v->entries[k].second, depth + 1);
          }
          op('u');
        }
        break;
      case PyKind::Array: ndarray(*v, depth); break;
      case PyKind::Object:
        global(v->module, v->name);
        if (v->args && v->args->kind == PyKind::Tuple) items_tuple(v->args->items, depth);
        else op(')');
        op('\x81');
        if (v->state) {
          save(v->state, depth + 1);
          op('b');
        }
        break;
      case PyKind::Global: global(v->module, v->name); break;
    }
  }
  void batched(const std::vector<PyValuePtr>& items, int depth, char appends) {
    for (size_t i = 0; i < items.size(); i += 1000) {
      op('(');
      for (size_t k = i; k < std::min(items.size(), i + 1000); ++k) save(items[k], depth + 1);
      op(appends);
    }
  }

  std::string out_;
};

}  // namespace

std::string pickle_dumps(const PyValuePtr& value) { return PickleWriter().finish(value); }

void write_pickle(const std::string& path, const PyValuePtr& value) {
  write_file_atomically(path, pickle_dumps(value));
}

}  // namespace smplcap::io
