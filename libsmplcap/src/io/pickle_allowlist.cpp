// SPDX-License-Identifier: BSD-3-Clause
// The restricted unpickler's default allowlist (io/pickle.h): the numpy, scipy, chumpy and torch
// globals an SMPL or weights pickle may name, each rebuilt as data (no code runs).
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

// ---- Default allowlist ----------------------------------------------------------------------------

namespace {

using detail::kRefusalHint;

PyValuePtr arg_at(const PyValuePtr& args, size_t i, const std::string& what, const char* fn) {
  SMPLCAP_CHECK(args && args->kind == PyKind::Tuple && i < args->items.size() && args->items[i], FormatError, what,
                ": ", fn, ": expected at least ", i + 1, " arguments");
  return args->items[i];
}

/// A numpy dtype Object → descr string ("<f8", "|u1", "<U13"); "" when structured or unknown.
std::string dtype_descr(const PyValuePtr& dt, const std::string& what) {
  SMPLCAP_CHECK(dt && dt->kind == PyKind::Object && dt->name == "dtype", FormatError, what,
                ": expected a numpy dtype, got ", describe(dt));
  PyValuePtr a0 = arg_at(dt->args, 0, what, "numpy.dtype");
  SMPLCAP_CHECK(a0->kind == PyKind::String || a0->kind == PyKind::Bytes, FormatError, what,
                ": numpy.dtype: expected a type string, got ", describe(a0));
  std::string type = a0->kind == PyKind::String ? a0->str() : a0->text;
  char order = 0;
  if (dt->state && dt->state->kind == PyKind::Tuple && dt->state->items.size() >= 2) {
    const PyValuePtr& bo = dt->state->items[1];
    if (bo && (bo->kind == PyKind::String || bo->kind == PyKind::Bytes) && bo->text.size() == 1) order = bo->text[0];
    // Structured dtypes have names (item 3) that are not None.
    if (dt->state->items.size() >= 4 && dt->state->items[3] && dt->state->items[3]->kind != PyKind::None) return "";
  }
  if (type.empty()) return "";
  if (type[0] == '<' || type[0] == '>' || type[0] == '|' || type[0] == '=') {
    order = type[0];
    type = type.substr(1);
  }
  if (order == 0) order = (type.size() == 2 && type[1] == '1') || type[0] == 'S' ? '|' : '<';
  if (order == '=') order = '<';
  return std::string(1, order) + type;
}

bool is_string_descr(const std::string& descr) {
  return descr.size() >= 2 && (descr[1] == 'U' || descr[1] == 'S');
}

/// Fills an Array value from raw numpy bytes.
void fill_array(PyValue& out, const std::string& descr, std::vector<int64_t> shape, bool fortran,
                const std::string& raw, const std::string& what) {
  out.kind = PyKind::Array;
  out.descr = descr;
  out.shape = std::move(shape);
  if (is_string_descr(descr)) {
    out.strings = detail::strings_from_raw(raw.data(), raw.size(), descr, out.shape, fortran, what);
  } else {
    out.tensor = detail::tensor_from_raw(raw.data(), raw.size(), descr, out.shape, fortran, what);
  }
}


/// Raw data of an ndarray state: bytes, Python 2 str, or unicode str holding Latin-1 code points.
bool raw_bytes_of(const PyValuePtr& v, std::string& out) {
  if (!v) return false;
  if (v->kind == PyKind::Bytes || (v->kind == PyKind::String && v->raw8)) {
    out = v->text;
    return true;
  }
  if (v->kind == PyKind::String) {  // Python 3 loading a Python 2 pickle with encoding='latin1'
    out.clear();
    for (char32_t cp : detail::decode_utf8_lenient(v->text)) {
      if (cp > 0xFF) return false;
      out += static_cast<char>(cp);
    }
    return true;
  }
  return false;
}

PyValuePtr ndarray_build(const PyValuePtr& obj, const PyValuePtr& state, const std::string& what) {
  SMPLCAP_CHECK(state && state->kind == PyKind::Tuple && (state->items.size() == 5 || state->items.size() == 4),
                FormatError, what, ": ndarray state must be a 4- or 5-tuple, got ", describe(state));
  const size_t o = state->items.size() == 5 ? 1 : 0;
  std::vector<int64_t> shape = detail::pickle_shape(state->items[o], what);
  std::string descr = dtype_descr(state->items[o + 1], what);
  const PyValuePtr& ff = state->items[o + 2];
  bool fortran = ff && ((ff->kind == PyKind::Bool && ff->boolean) || (ff->kind == PyKind::Int && ff->integer != 0));
  std::string raw;
  if (descr.empty() || !raw_bytes_of(state->items[o + 3], raw) || descr[1] == 'O' || descr[1] == 'V') {
    // Object or structured arrays: keep the state unconverted (no tensor).
    obj->state = state;
    return obj;
  }
  // Fill in place: the memo may already hold this object (BINPUT comes before BUILD).
  fill_array(*obj, descr, std::move(shape), fortran, raw, what);
  obj->args.reset();
  obj->module.clear();
  obj->name.clear();
  return obj;
}

std::string codecs_encode(const PyValuePtr& args, const std::string& what) {
  PyValuePtr s = arg_at(args, 0, what, "_codecs.encode");
  std::string enc = "utf-8";
  if (args->items.size() > 1) enc = arg_at(args, 1, what, "_codecs.encode")->str();
  for (auto& c : enc) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  SMPLCAP_CHECK(s->kind == PyKind::String, FormatError, what, ": _codecs.encode: expected a str, got ", describe(s));
  if (s->raw8) return s->text;
  if (enc == "utf-8" || enc == "utf8") return s->text;
  SMPLCAP_CHECK(enc == "latin1" || enc == "latin-1" || enc == "iso-8859-1" || enc == "ascii", FormatError, what,
                ": _codecs.encode: unsupported encoding '", enc, "'");
  std::string out;
  for (char32_t cp : detail::decode_utf8_lenient(s->text)) {
    SMPLCAP_CHECK(cp <= (enc == "ascii" ? 0x7Fu : 0xFFu), FormatError, what,
                  ": _codecs.encode: character out of range for ", enc);
    out += static_cast<char>(cp);
  }
  return out;
}

std::vector<PyValuePtr> iterable_items(const PyValuePtr& v, const std::string& what, const char* fn) {
  SMPLCAP_CHECK(v && (v->kind == PyKind::List || v->kind == PyKind::Tuple || v->kind == PyKind::Set), FormatError,
                what, ": ", fn, ": expected a list, got ", describe(v));
  return v->items;
}

std::map<std::string, GlobalHandler> make_default_globals() {
  std::map<std::string, GlobalHandler> g;
  GlobalHandler reconstruct;
  reconstruct.reduce = [](const PyValuePtr& args, const std::string& what) {
    PyValuePtr cls = arg_at(args, 0, what, "numpy _reconstruct");
    SMPLCAP_CHECK(cls->kind == PyKind::Global, FormatError, what, ": _reconstruct: expected a class, got ",
                  describe(cls));
    return PyValue::object(cls->module, cls->name, args, nullptr);
  };
  for (const char* m : {"numpy.core.multiarray", "numpy._core.multiarray"}) g[std::string(m) + " _reconstruct"] = reconstruct;

  GlobalHandler ndarray;
  ndarray.build = ndarray_build;
  g["numpy ndarray"] = ndarray;

  GlobalHandler dtype;  // defaults: Object of class numpy dtype with args; BUILD stores the state.
  g["numpy dtype"] = dtype;

  GlobalHandler scalar;
  scalar.reduce = [](const PyValuePtr& args, const std::string& what) {
    std::string descr = dtype_descr(arg_at(args, 0, what, "numpy scalar"), what);
    std::string raw;
    SMPLCAP_CHECK(args->items.size() >= 2 && raw_bytes_of(args->items[1], raw), FormatError, what,
                  ": numpy scalar: expected raw bytes");
    SMPLCAP_CHECK(!descr.empty() && descr[1] != 'O' && descr[1] != 'V', FormatError, what,
                  ": numpy scalar of an unsupported dtype");
    auto arr = std::make_shared<PyValue>();
    fill_array(*arr, descr, {}, false, raw, what);
    return arr;
  };
  for (const char* m : {"numpy.core.multiarray", "numpy._core.multiarray"}) g[std::string(m) + " scalar"] = scalar;

  GlobalHandler frombuffer;  // protocol 5: numpy.core.numeric._frombuffer(buf, dtype, shape, order)
  frombuffer.reduce = [](const PyValuePtr& args, const std::string& what) {
    std::string raw;
    SMPLCAP_CHECK(raw_bytes_of(arg_at(args, 0, what, "numpy _frombuffer"), raw), FormatError, what,
                  ": _frombuffer: expected a buffer");
    std::string descr = dtype_descr(arg_at(args, 1, what, "numpy _frombuffer"), what);
    SMPLCAP_CHECK(!descr.empty(), FormatError, what, ": _frombuffer: unsupported dtype");
    std::vector<int64_t> shape = detail::pickle_shape(arg_at(args, 2, what, "numpy _frombuffer"), what);
    bool fortran = args->items.size() > 3 && args->items[3]->kind == PyKind::String && args->items[3]->text == "F";
    auto arr = std::make_shared<PyValue>();
    fill_array(*arr, descr, std::move(shape), fortran, raw, what);
    return arr;
  };
  for (const char* m : {"numpy.core.numeric", "numpy._core.numeric"}) g[std::string(m) + " _frombuffer"] = frombuffer;

  GlobalHandler encode;
  encode.reduce = [](const PyValuePtr& args, const std::string& what) {
    return PyValue::from_bytes(codecs_encode(args, what));
  };
  g["_codecs encode"] = encode;

  GlobalHandler bytes_h;  // bytes(), bytes(list_of_ints), bytes(str, encoding)
  bytes_h.reduce = [](const PyValuePtr& args, const std::string& what) {
    if (!args || args->items.empty()) return PyValue::from_bytes("");
    const PyValuePtr& a = args->items[0];
    if (a && a->kind == PyKind::String) return PyValue::from_bytes(codecs_encode(args, what));
    if (a && (a->kind == PyKind::Bytes)) return PyValue::from_bytes(a->text);
    std::string out;
    for (const auto& it : iterable_items(a, what, "bytes")) {
      SMPLCAP_CHECK(it->kind == PyKind::Int && it->integer >= 0 && it->integer < 256, FormatError, what,
                    ": bytes(): item out of range");
      out += static_cast<char>(it->integer);
    }
    return PyValue::from_bytes(out);
  };
  for (const char* m : {"__builtin__", "builtins"}) {
    g[std::string(m) + " bytes"] = bytes_h;
    g[std::string(m) + " bytearray"] = bytes_h;
  }

  GlobalHandler set_h;
  set_h.reduce = [](const PyValuePtr& args, const std::string& what) {
    if (!args || args->items.empty()) return PyValue::set();
    return PyValue::set(iterable_items(args->items[0], what, "set"));
  };
  for (const char* m : {"__builtin__", "builtins"}) {
    g[std::string(m) + " set"] = set_h;
    g[std::string(m) + " frozenset"] = set_h;
  }
  GlobalHandler object_h;  // only as the `base` argument of copy_reg._reconstructor
  object_h.reduce = [](const PyValuePtr&, const std::string& what) -> PyValuePtr {
    throw FormatError(str(what, ": refusing to call builtins.object"));
  };
  g["__builtin__ object"] = object_h;
  g["builtins object"] = object_h;

  GlobalHandler odict;
  odict.reduce = [](const PyValuePtr& args, const std::string& what) {
    auto d = PyValue::dict();
    if (args && !args->items.empty()) {
      for (const auto& it : iterable_items(args->items[0], what, "OrderedDict")) {
        SMPLCAP_CHECK(it && (it->kind == PyKind::Tuple || it->kind == PyKind::List) && it->items.size() == 2,
                      FormatError, what, ": OrderedDict: expected (key, value) pairs");
        d->entries.emplace_back(it->items[0], it->items[1]);
      }
    }
    return d;
  };
  odict.newobj = [](const PyValuePtr&, const std::string&) { return PyValue::dict(); };
  g["collections OrderedDict"] = odict;

  GlobalHandler reconstructor;  // copy_reg._reconstructor(cls, base, state): protocol 0/1 objects
  reconstructor.reduce = [](const PyValuePtr& args, const std::string& what) {
    PyValuePtr cls = arg_at(args, 0, what, "copy_reg._reconstructor");
    SMPLCAP_CHECK(cls->kind == PyKind::Global, FormatError, what, ": _reconstructor: expected a class");
    PyValuePtr st = args->items.size() > 2 ? args->items[2] : nullptr;
    if (st && st->kind == PyKind::None) st = nullptr;
    return PyValue::object(cls->module, cls->name, PyValue::tuple(), st);
  };
  g["copy_reg _reconstructor"] = reconstructor;
  g["copyreg _reconstructor"] = reconstructor;

  // scipy sparse matrices: NEWOBJ + BUILD(state dict), kept as Object.
  for (const char* m : {"scipy.sparse.csc", "scipy.sparse._csc", "scipy.sparse.csr", "scipy.sparse._csr"}) {
    const bool csc = std::strstr(m, "csc") != nullptr;
    g[std::string(m) + (csc ? " csc_matrix" : " csr_matrix")] = GlobalHandler{};
    g[std::string(m) + (csc ? " csc_array" : " csr_array")] = GlobalHandler{};
  }
  return g;
}

}  // namespace

const std::map<std::string, GlobalHandler>& default_pickle_globals() {
  static const std::map<std::string, GlobalHandler> g = make_default_globals();
  return g;
}

}  // namespace smplcap::io
