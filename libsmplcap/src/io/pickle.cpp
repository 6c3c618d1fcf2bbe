// SPDX-License-Identifier: BSD-3-Clause
// Restricted unpickler: a stack machine over the pickle opcodes (see CPython Lib/pickletools.py for
// the opcode reference) that builds PyValue trees and never calls anything outside the allowlist.
#include "smplcap/io/pickle.h"

#include <torch/types.h>

#include <cmath>
#include <cstring>
#include <unordered_map>

#include "io_detail.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

// ---- PyValue --------------------------------------------------------------------------------------

PyValue::~PyValue() {
  // Move children into a local worklist; only values uniquely owned are expanded, so a deep chain
  // is destroyed in a loop rather than by recursion.
  std::vector<PyValuePtr> work;
  auto take = [&work](PyValue& v) {
    for (auto& it : v.items) work.push_back(std::move(it));
    v.items.clear();
    for (auto& kv : v.entries) {
      work.push_back(std::move(kv.first));
      work.push_back(std::move(kv.second));
    }
    v.entries.clear();
    if (v.args) work.push_back(std::move(v.args));
    if (v.state) work.push_back(std::move(v.state));
  };
  take(*this);
  while (!work.empty()) {
    PyValuePtr p = std::move(work.back());
    work.pop_back();
    if (p && p.use_count() == 1) take(*p);
  }
}

const char* kind_name(PyKind kind) {
  switch (kind) {
    case PyKind::None: return "None";
    case PyKind::Bool: return "bool";
    case PyKind::Int: return "int";
    case PyKind::Float: return "float";
    case PyKind::String: return "str";
    case PyKind::Bytes: return "bytes";
    case PyKind::List: return "list";
    case PyKind::Tuple: return "tuple";
    case PyKind::Dict: return "dict";
    case PyKind::Set: return "set";
    case PyKind::Array: return "ndarray";
    case PyKind::Object: return "object";
    case PyKind::Global: return "global";
  }
  return "?";
}

std::string PyValue::str() const {
  if (kind == PyKind::String) return raw8 ? detail::latin1_to_utf8(text) : text;
  throw FormatError(::smplcap::str("expected a str, got ", kind_name(kind)));
}

std::string PyValue::bytes() const {
  if (kind == PyKind::Bytes || (kind == PyKind::String && raw8)) return text;
  throw FormatError(::smplcap::str("expected bytes, got ", kind_name(kind)));
}

PyValuePtr PyValue::get(const std::string& key) const {
  if (kind != PyKind::Dict) return nullptr;
  for (const auto& [k, v] : entries) {
    if (k && (k->kind == PyKind::String || k->kind == PyKind::Bytes) && k->text == key) return v;
  }
  return nullptr;
}

std::vector<std::string> PyValue::string_keys() const {
  std::vector<std::string> out;
  for (const auto& kv : entries)
    if (kv.first && kv.first->kind == PyKind::String) out.push_back(kv.first->str());
  return out;
}

PyValuePtr PyValue::none() { return std::make_shared<PyValue>(PyKind::None); }
PyValuePtr PyValue::from_bool(bool v) {
  auto p = std::make_shared<PyValue>(PyKind::Bool);
  p->boolean = v;
  return p;
}
PyValuePtr PyValue::from_int(int64_t v) {
  auto p = std::make_shared<PyValue>(PyKind::Int);
  p->integer = v;
  return p;
}
PyValuePtr PyValue::from_float(double v) {
  auto p = std::make_shared<PyValue>(PyKind::Float);
  p->real = v;
  return p;
}
PyValuePtr PyValue::from_string(std::string utf8) {
  auto p = std::make_shared<PyValue>(PyKind::String);
  p->text = std::move(utf8);
  return p;
}
PyValuePtr PyValue::from_bytes(std::string raw) {
  auto p = std::make_shared<PyValue>(PyKind::Bytes);
  p->text = std::move(raw);
  return p;
}
PyValuePtr PyValue::list(std::vector<PyValuePtr> items) {
  auto p = std::make_shared<PyValue>(PyKind::List);
  p->items = std::move(items);
  return p;
}
PyValuePtr PyValue::tuple(std::vector<PyValuePtr> items) {
  auto p = std::make_shared<PyValue>(PyKind::Tuple);
  p->items = std::move(items);
  return p;
}
PyValuePtr PyValue::set(std::vector<PyValuePtr> items) {
  auto p = std::make_shared<PyValue>(PyKind::Set);
  p->items = std::move(items);
  return p;
}
PyValuePtr PyValue::dict(std::vector<std::pair<PyValuePtr, PyValuePtr>> entries) {
  auto p = std::make_shared<PyValue>(PyKind::Dict);
  p->entries = std::move(entries);
  return p;
}

namespace {

std::string descr_of(c10::ScalarType t) {
  switch (t) {
    case at::kBool: return "|b1";
    case at::kByte: return "|u1";
    case at::kChar: return "|i1";
    case at::kShort: return "<i2";
    case at::kInt: return "<i4";
    case at::kLong: return "<i8";
    case at::kHalf: return "<f2";
    case at::kFloat: return "<f4";
    case at::kDouble: return "<f8";
    case at::kComplexFloat: return "<c8";
    case at::kComplexDouble: return "<c16";
    default: throw ConfigError(::smplcap::str("pickle: dtype ", t, " has no numpy equivalent"));
  }
}

}  // namespace

PyValuePtr PyValue::array(const at::Tensor& tensor) {
  SMPLCAP_CHECK(tensor.defined(), ConfigError, "PyValue::array: undefined tensor");
  auto p = std::make_shared<PyValue>(PyKind::Array);
  p->tensor = tensor.detach().to(at::kCPU).contiguous();
  p->descr = descr_of(p->tensor.scalar_type());
  p->shape.assign(p->tensor.sizes().begin(), p->tensor.sizes().end());
  return p;
}

PyValuePtr PyValue::string_array(std::vector<std::string> strings, std::vector<int64_t> shape) {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  SMPLCAP_CHECK(n == static_cast<int64_t>(strings.size()), ConfigError, "PyValue::string_array: ", strings.size(),
                " strings for ", n, " items");
  auto p = std::make_shared<PyValue>(PyKind::Array);
  size_t maxlen = 1;
  for (const auto& s : strings) maxlen = std::max(maxlen, detail::decode_utf8_lenient(s).size());
  p->descr = "<U" + std::to_string(maxlen);
  p->strings = std::move(strings);
  p->shape = std::move(shape);
  return p;
}

PyValuePtr PyValue::global(std::string module, std::string name) {
  auto p = std::make_shared<PyValue>(PyKind::Global);
  p->module = std::move(module);
  p->name = std::move(name);
  return p;
}

PyValuePtr PyValue::object(std::string module, std::string name, PyValuePtr args, PyValuePtr state) {
  auto p = std::make_shared<PyValue>(PyKind::Object);
  p->module = std::move(module);
  p->name = std::move(name);
  p->args = std::move(args);
  p->state = std::move(state);
  return p;
}

void PyValue::set_item(const std::string& key, PyValuePtr value) {
  entries.emplace_back(from_string(key), std::move(value));
}

std::string describe(const PyValuePtr& v) {
  if (!v) return "null";
  switch (v->kind) {
    case PyKind::Array: {
      std::string s = "ndarray " + v->descr + " [";
      for (size_t i = 0; i < v->shape.size(); ++i) s += (i ? ", " : "") + std::to_string(v->shape[i]);
      return s + "]";
    }
    case PyKind::Object: return "object " + v->qualified_name();
    case PyKind::Global: return "global " + v->qualified_name();
    case PyKind::Dict: return ::smplcap::str("dict with ", v->entries.size(), " entries");
    case PyKind::List:
    case PyKind::Tuple:
    case PyKind::Set: return ::smplcap::str(kind_name(v->kind), " of ", v->items.size(), " items");
    default: return kind_name(v->kind);
  }
}

// ---- Default allowlist ----------------------------------------------------------------------------

namespace {

const std::string kRefusalHint = "only numpy/scipy/chumpy/torch data classes are allowed";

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

std::vector<int64_t> shape_of(const PyValuePtr& v, const std::string& what) {
  SMPLCAP_CHECK(v && (v->kind == PyKind::Tuple || v->kind == PyKind::List), FormatError, what,
                ": ndarray shape must be a tuple, got ", describe(v));
  std::vector<int64_t> shape;
  for (const auto& d : v->items) {
    SMPLCAP_CHECK(d && d->kind == PyKind::Int && !d->big_int && d->integer >= 0, FormatError, what,
                  ": ndarray shape has a bad dimension (", describe(d), ")");
    shape.push_back(d->integer);
  }
  return shape;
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
  std::vector<int64_t> shape = shape_of(state->items[o], what);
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
    std::vector<int64_t> shape = shape_of(arg_at(args, 2, what, "numpy _frombuffer"), what);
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

// ---- Unpickler ------------------------------------------------------------------------------------

namespace {

/// Breaks the reference cycles among the values reachable from `roots` and says whether there was
/// one. A pickle can make a container hold itself (through the memo or DUP: `l = []; l.append(l)`),
/// which shared_ptr ownership would leak. One depth-first search; every value with an edge back into
/// the search path has its children dropped, which leaves an acyclic graph.
bool break_cycles(const std::vector<std::weak_ptr<PyValue>>& roots) {
  auto children = [](const PyValue& v) {
    std::vector<PyValuePtr> out;
    for (const auto& it : v.items)
      if (it) out.push_back(it);
    for (const auto& [k, x] : v.entries) {
      if (k) out.push_back(k);
      if (x) out.push_back(x);
    }
    if (v.args) out.push_back(v.args);
    if (v.state) out.push_back(v.state);
    return out;
  };
  struct Frame {
    PyValuePtr v;
    std::vector<PyValuePtr> kids;
    size_t next = 0;
    bool back_edge = false;
  };
  std::unordered_map<const PyValue*, uint8_t> color;  // 1: on the search path, 2: done
  std::vector<PyValuePtr> cut;
  std::vector<Frame> path;
  for (const auto& w : roots) {
    PyValuePtr r = w.lock();
    if (!r || color.count(r.get())) continue;
    color[r.get()] = 1;
    path.push_back({r, children(*r)});
    while (!path.empty()) {
      Frame& f = path.back();
      if (f.next == f.kids.size()) {
        color[f.v.get()] = 2;
        if (f.back_edge) cut.push_back(std::move(f.v));
        path.pop_back();
        continue;
      }
      PyValuePtr c = f.kids[f.next++];
      auto it = color.find(c.get());
      if (it == color.end()) {
        color[c.get()] = 1;
        auto kids = children(*c);
        path.push_back({std::move(c), std::move(kids)});  // invalidates f
      } else if (it->second == 1) {
        f.back_edge = true;
      }
    }
  }
  for (const auto& v : cut) {
    v->items.clear();
    v->entries.clear();
    v->args.reset();
    v->state.reset();
  }
  return !cut.empty();
}

class Unpickler {
 public:
  Unpickler(const std::string& data, const std::string& what, const UnpicklerOptions& opts)
      : d_(data), what_(what), opts_(opts) {}
  ~Unpickler() {
    // After an error: the partial values may hold cycles too.
    if (!cycles_checked_) try {
        break_cycles(pushed_);
      } catch (...) {
      }
  }
  Unpickler(const Unpickler&) = delete;
  Unpickler& operator=(const Unpickler&) = delete;

  PyValuePtr run() {
    while (true) {
      const size_t op_pos = pos_;
      const uint8_t op = u8();
      try {
        if (op == '.') {
          SMPLCAP_CHECK(!stack_.empty(), FormatError, what_, ": STOP with an empty stack");
          PyValuePtr out = stack_.back();
          cycles_checked_ = true;
          SMPLCAP_CHECK(!break_cycles(pushed_), FormatError, what_,
                        ": recursive structure (a container that holds itself) is not supported in a data pickle");
          return out;
        }
        step(op);
      } catch (const FormatError&) {
        throw;
      } catch (const c10::Error& e) {
        throw FormatError(str(what_, ": invalid data at byte ", op_pos, ": ", e.what_without_backtrace()));
      } catch (const std::bad_alloc&) {
        throw FormatError(str(what_, ": out of memory at byte ", op_pos));
      }
      SMPLCAP_CHECK(stack_.size() + marks_.size() <= d_.size() + 16, FormatError, what_, ": stack too deep");
    }
  }

 private:
  [[noreturn]] void truncated() const {
    throw FormatError(str(what_, ": truncated pickle (unexpected end of data at byte ", pos_, " of ", d_.size(), ")"));
  }
  void need(uint64_t n) const {
    if (n > d_.size() - pos_) truncated();
  }
  uint8_t u8() {
    need(1);
    return static_cast<uint8_t>(d_[pos_++]);
  }
  uint64_t le(int n) {
    need(static_cast<uint64_t>(n));
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= uint64_t(static_cast<uint8_t>(d_[pos_ + i])) << (8 * i);
    pos_ += static_cast<size_t>(n);
    return v;
  }
  std::string take(uint64_t n) {
    need(n);
    std::string s = d_.substr(pos_, static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return s;
  }
  std::string line() {
    size_t end = d_.find('\n', pos_);
    if (end == std::string::npos) truncated();
    std::string s = d_.substr(pos_, end - pos_);
    pos_ = end + 1;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return s;
  }

  PyValuePtr pop() {
    SMPLCAP_CHECK(!stack_.empty() && (marks_.empty() || stack_.size() > marks_.back()), FormatError, what_,
                  ": stack underflow at byte ", pos_ - 1);
    PyValuePtr v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  PyValuePtr& top() {
    SMPLCAP_CHECK(!stack_.empty() && (marks_.empty() || stack_.size() > marks_.back()), FormatError, what_,
                  ": stack underflow at byte ", pos_ - 1);
    return stack_.back();
  }
  std::vector<PyValuePtr> pop_mark() {
    SMPLCAP_CHECK(!marks_.empty(), FormatError, what_, ": MARK expected before byte ", pos_ - 1);
    size_t m = marks_.back();
    marks_.pop_back();
    std::vector<PyValuePtr> items(std::make_move_iterator(stack_.begin() + static_cast<std::ptrdiff_t>(m)),
                                  std::make_move_iterator(stack_.end()));
    stack_.resize(m);
    return items;
  }
  void push(PyValuePtr v) {
    pushed_.push_back(v);  // every value a cycle can pass through (memo gets and DUP push)
    stack_.push_back(std::move(v));
  }

  void memo_put(uint64_t idx) {
    SMPLCAP_CHECK(!stack_.empty(), FormatError, what_, ": PUT with an empty stack");
    memo_[idx] = stack_.back();
  }
  void memo_get(uint64_t idx) {
    auto it = memo_.find(idx);
    SMPLCAP_CHECK(it != memo_.end(), FormatError, what_, ": memo key ", idx, " not defined (byte ", pos_, ")");
    push(it->second);
  }

  PyValuePtr make_int_from_le(const std::string& bytes) {
    auto v = std::make_shared<PyValue>(PyKind::Int);
    if (bytes.empty()) return v;
    const bool neg = static_cast<uint8_t>(bytes.back()) & 0x80;
    // Fits int64 when every byte beyond the 8th is the sign extension.
    bool fits = true;
    for (size_t i = 8; i < bytes.size(); ++i)
      if (static_cast<uint8_t>(bytes[i]) != (neg ? 0xFF : 0x00)) fits = false;
    uint64_t u = neg ? ~uint64_t(0) : 0;
    for (size_t i = 0; i < std::min<size_t>(8, bytes.size()); ++i) {
      u &= ~(uint64_t(0xFF) << (8 * i));
      u |= uint64_t(static_cast<uint8_t>(bytes[i])) << (8 * i);
    }
    if (bytes.size() >= 8 && fits && ((u >> 63) != 0) != neg) fits = false;
    v->integer = static_cast<int64_t>(u);
    if (!fits) {
      v->big_int = true;
      v->text = bytes;
    }
    return v;
  }

  PyValuePtr parse_text_int(std::string s, bool is_long) {
    if (!s.empty() && s.back() == 'L') s.pop_back();
    if (!is_long && s == "00") return PyValue::from_bool(false);
    if (!is_long && s == "01") return PyValue::from_bool(true);
    size_t i = 0;
    bool neg = false;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) neg = s[i++] == '-';
    SMPLCAP_CHECK(i < s.size() && s.find_first_not_of("0123456789", i) == std::string::npos, FormatError, what_,
                  ": bad integer literal '", s.substr(0, 40), "'");
    auto v = std::make_shared<PyValue>(PyKind::Int);
    unsigned __int128 acc = 0;
    for (; i < s.size(); ++i) {
      acc = acc * 10 + static_cast<unsigned>(s[i] - '0');
      if (acc > (static_cast<unsigned __int128>(1) << 64)) {
        v->big_int = true;
        v->text = s;  // decimal text for huge literals
        v->integer = neg ? INT64_MIN : INT64_MAX;
        return v;
      }
    }
    if (neg ? acc > (static_cast<unsigned __int128>(1) << 63) : acc > static_cast<unsigned __int128>(INT64_MAX)) {
      v->big_int = true;
      v->text = s;
      v->integer = neg ? INT64_MIN : INT64_MAX;
      return v;
    }
    v->integer = neg ? static_cast<int64_t>(-static_cast<__int128>(acc)) : static_cast<int64_t>(acc);
    return v;
  }

  /// Python repr string literal (protocol 0 STRING) → raw bytes.
  std::string unescape_repr(const std::string& s) {
    SMPLCAP_CHECK(s.size() >= 2 && (s[0] == '\'' || s[0] == '"') && s.back() == s[0], FormatError, what_,
                  ": STRING argument is not a quoted string");
    std::string out;
    for (size_t i = 1; i + 1 < s.size(); ++i) {
      char c = s[i];
      if (c != '\\') {
        out += c;
        continue;
      }
      SMPLCAP_CHECK(i + 2 < s.size(), FormatError, what_, ": STRING: trailing backslash");
      char e = s[++i];
      switch (e) {
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'a': out += '\a'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'v': out += '\v'; break;
        case '\n': break;
        case 'x': {
          SMPLCAP_CHECK(i + 3 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
                            std::isxdigit(static_cast<unsigned char>(s[i + 2])),
                        FormatError, what_, ": STRING: bad \\x escape");
          out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
          i += 2;
          break;
        }
        default:
          if (e >= '0' && e <= '7') {
            int v = e - '0';
            for (int k = 0; k < 2 && i + 2 < s.size() && s[i + 1] >= '0' && s[i + 1] <= '7'; ++k) v = v * 8 + (s[++i] - '0');
            out += static_cast<char>(v & 0xFF);
          } else {
            out += '\\';
            out += e;
          }
      }
    }
    return out;
  }

  /// raw-unicode-escape (protocol 0 UNICODE) → UTF-8.
  std::string raw_unicode_escape(const std::string& s) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '\\' && i + 1 < s.size() && (s[i + 1] == 'u' || s[i + 1] == 'U')) {
        const size_t n = s[i + 1] == 'u' ? 4 : 8;
        SMPLCAP_CHECK(i + 2 + n <= s.size(), FormatError, what_, ": UNICODE: bad escape");
        std::string hex = s.substr(i + 2, n);
        SMPLCAP_CHECK(hex.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos, FormatError, what_,
                      ": UNICODE: bad escape");
        uint32_t cp = static_cast<uint32_t>(std::stoul(hex, nullptr, 16));
        SMPLCAP_CHECK(cp <= 0x10FFFF, FormatError, what_, ": UNICODE: code point out of range");
        detail::append_utf8(out, cp);
        i += 1 + n;
      } else {
        detail::append_utf8(out, static_cast<unsigned char>(s[i]));
      }
    }
    return out;
  }

  PyValuePtr make_str(std::string utf8) {
    bool valid = true;
    detail::decode_utf8_lenient(utf8, &valid);
    SMPLCAP_CHECK(valid, FormatError, what_, ": invalid UTF-8 in a unicode string at byte ", pos_);
    return PyValue::from_string(std::move(utf8));
  }
  PyValuePtr make_py2_str(std::string raw) {
    auto v = PyValue::from_string(std::move(raw));
    v->raw8 = true;
    return v;
  }

  const GlobalHandler* find_handler(const std::string& module, const std::string& name) const {
    const std::string key = module + " " + name;
    auto it = opts_.extra_globals.find(key);
    if (it != opts_.extra_globals.end()) return &it->second;
    if (opts_.default_globals) {
      const auto& g = default_pickle_globals();
      auto jt = g.find(key);
      if (jt != g.end()) return &jt->second;
      if (module == "chumpy" || module.rfind("chumpy.", 0) == 0) {
        static const GlobalHandler chumpy{};
        return &chumpy;
      }
    }
    return nullptr;
  }

  void push_global(const std::string& module, const std::string& name) {
    SMPLCAP_CHECK(find_handler(module, name) != nullptr, FormatError, "refusing to load global '", module, " ", name,
                  "' from ", what_, ": ", kRefusalHint);
    push(PyValue::global(module, name));
  }

  const GlobalHandler& handler_of(const PyValuePtr& callable, const char* op) {
    SMPLCAP_CHECK(callable && callable->kind == PyKind::Global, FormatError, what_, ": ", op,
                  " needs a class or function, got ", describe(callable), " (byte ", pos_ - 1, ")");
    const GlobalHandler* h = find_handler(callable->module, callable->name);
    SMPLCAP_CHECK(h != nullptr, FormatError, "refusing to load global '", callable->qualified_name(), "' from ",
                  what_, ": ", kRefusalHint);
    return *h;
  }

  PyValuePtr do_reduce(const PyValuePtr& callable, const PyValuePtr& args) {
    const GlobalHandler& h = handler_of(callable, "REDUCE");
    SMPLCAP_CHECK(args && args->kind == PyKind::Tuple, FormatError, what_, ": REDUCE arguments must be a tuple, got ",
                  describe(args));
    if (h.reduce) return h.reduce(args, what_);
    return PyValue::object(callable->module, callable->name, args, nullptr);
  }

  PyValuePtr do_newobj(const PyValuePtr& cls, const PyValuePtr& args) {
    const GlobalHandler& h = handler_of(cls, "NEWOBJ");
    if (h.newobj) return h.newobj(args, what_);
    return PyValue::object(cls->module, cls->name, args, nullptr);
  }

  void do_build() {
    PyValuePtr state = pop();
    PyValuePtr& obj = top();
    if (obj->kind == PyKind::Object) {
      const GlobalHandler* h = find_handler(obj->module, obj->name);
      if (h && h->build) {
        obj = h->build(obj, state, what_);
        return;
      }
      if (obj->state && obj->state->kind == PyKind::Dict && state && state->kind == PyKind::Dict) {
        for (auto& kv : state->entries) obj->state->entries.push_back(kv);
      } else {
        obj->state = state;
      }
      return;
    }
    if (obj->kind == PyKind::Dict && state && state->kind == PyKind::Dict) {  // OrderedDict subclass state
      return;
    }
    throw FormatError(str(what_, ": BUILD on a ", describe(obj), " is not supported (byte ", pos_ - 1, ")"));
  }

  void set_items(PyValuePtr& d, std::vector<PyValuePtr>& kv) {
    SMPLCAP_CHECK(d->kind == PyKind::Dict, FormatError, what_, ": SETITEM(S) on a ", describe(d), " (byte ", pos_ - 1, ")");
    SMPLCAP_CHECK(kv.size() % 2 == 0, FormatError, what_, ": SETITEMS with an odd number of items");
    for (size_t i = 0; i < kv.size(); i += 2) {
      // Python dict semantics: an existing key is overwritten.
      bool replaced = false;
      const PyValuePtr& k = kv[i];
      if (k && (k->kind == PyKind::String || k->kind == PyKind::Bytes || k->kind == PyKind::Int)) {
        for (auto& e : d->entries) {
          if (e.first && e.first->kind == k->kind && e.first->text == k->text && e.first->integer == k->integer) {
            e.second = kv[i + 1];
            replaced = true;
            break;
          }
        }
      }
      if (!replaced) d->entries.emplace_back(kv[i], kv[i + 1]);
    }
  }

  void append_items(PyValuePtr& l, std::vector<PyValuePtr>&& items, const char* op) {
    SMPLCAP_CHECK(l->kind == PyKind::List || l->kind == PyKind::Set, FormatError, what_, ": ", op, " on a ",
                  describe(l), " (byte ", pos_ - 1, ")");
    for (auto& it : items) l->items.push_back(std::move(it));
  }

  void step(uint8_t op) {
    switch (op) {
      case 0x80: {  // PROTO
        uint8_t p = u8();
        SMPLCAP_CHECK(p <= 5, FormatError, what_, ": unsupported pickle protocol ", int(p));
        break;
      }
      case 0x95: le(8); break;  // FRAME: framing is transparent
      case '(': marks_.push_back(stack_.size()); break;
      case '0': pop(); break;
      case '1': pop_mark(); break;
      case '2': push(top()); break;
      // Integers
      case 'J': push(PyValue::from_int(static_cast<int32_t>(static_cast<uint32_t>(le(4))))); break;
      case 'K': push(PyValue::from_int(u8())); break;
      case 'M': push(PyValue::from_int(static_cast<int64_t>(le(2)))); break;
      case 'I': push(parse_text_int(line(), false)); break;
      case 'L': push(parse_text_int(line(), true)); break;
      case 0x8a: {  // LONG1
        uint8_t n = u8();
        push(make_int_from_le(take(n)));
        break;
      }
      case 0x8b: {  // LONG4
        int32_t n = static_cast<int32_t>(static_cast<uint32_t>(le(4)));
        SMPLCAP_CHECK(n >= 0, FormatError, what_, ": LONG4 with a negative length");
        push(make_int_from_le(take(static_cast<uint64_t>(n))));
        break;
      }
      // Floats
      case 'G': {
        need(8);
        uint64_t bits = 0;
        for (int i = 0; i < 8; ++i) bits = (bits << 8) | static_cast<uint8_t>(d_[pos_ + i]);
        pos_ += 8;
        double v;
        std::memcpy(&v, &bits, 8);
        push(PyValue::from_float(v));
        break;
      }
      case 'F': {
        std::string s = line();
        char* end = nullptr;
        double v = std::strtod(s.c_str(), &end);
        SMPLCAP_CHECK(!s.empty() && end && *end == '\0', FormatError, what_, ": bad float literal '", s.substr(0, 40), "'");
        push(PyValue::from_float(v));
        break;
      }
      // Strings and bytes
      case 'S': push(make_py2_str(unescape_repr(line()))); break;
      case 'T': {  // BINSTRING
        int32_t n = static_cast<int32_t>(static_cast<uint32_t>(le(4)));
        SMPLCAP_CHECK(n >= 0, FormatError, what_, ": BINSTRING with a negative length");
        push(make_py2_str(take(static_cast<uint64_t>(n))));
        break;
      }
      case 'U': push(make_py2_str(take(u8()))); break;  // SHORT_BINSTRING
      case 'B': push(PyValue::from_bytes(take(le(4)))); break;
      case 'C': push(PyValue::from_bytes(take(u8()))); break;
      case 0x8e: push(PyValue::from_bytes(take(le(8)))); break;  // BINBYTES8
      case 0x96: push(PyValue::from_bytes(take(le(8)))); break;  // BYTEARRAY8
      case 'V': push(make_str(raw_unicode_escape(line()))); break;
      case 'X': push(make_str(take(le(4)))); break;
      case 0x8c: push(make_str(take(u8()))); break;
      case 0x8d: push(make_str(take(le(8)))); break;
      case 0x97:
      case 0x98:
        throw FormatError(str(what_, ": out-of-band buffers (NEXT_BUFFER/READONLY_BUFFER) are not supported"));
      // Constants
      case 'N': push(PyValue::none()); break;
      case 0x88: push(PyValue::from_bool(true)); break;
      case 0x89: push(PyValue::from_bool(false)); break;
      // Tuples
      case ')': push(PyValue::tuple()); break;
      case 't': push(PyValue::tuple(pop_mark())); break;
      case 0x85: {
        auto a = pop();
        push(PyValue::tuple({a}));
        break;
      }
      case 0x86: {
        auto b = pop();
        auto a = pop();
        push(PyValue::tuple({a, b}));
        break;
      }
      case 0x87: {
        auto c = pop();
        auto b = pop();
        auto a = pop();
        push(PyValue::tuple({a, b, c}));
        break;
      }
      // Lists
      case ']': push(PyValue::list()); break;
      case 'l': push(PyValue::list(pop_mark())); break;
      case 'a': {
        auto v = pop();
        append_items(top(), {v}, "APPEND");
        break;
      }
      case 'e': {
        auto items = pop_mark();
        append_items(top(), std::move(items), "APPENDS");
        break;
      }
      // Dicts
      case '}': push(PyValue::dict()); break;
      case 'd': {
        auto kv = pop_mark();
        auto d = PyValue::dict();
        set_items(d, kv);
        push(d);
        break;
      }
      case 's': {
        auto v = pop();
        auto k = pop();
        std::vector<PyValuePtr> kv{k, v};
        set_items(top(), kv);
        break;
      }
      case 'u': {
        auto kv = pop_mark();
        set_items(top(), kv);
        break;
      }
      // Sets
      case 0x8f: push(PyValue::set()); break;
      case 0x90: {
        auto items = pop_mark();
        SMPLCAP_CHECK(top()->kind == PyKind::Set, FormatError, what_, ": ADDITEMS on a ", describe(top()));
        append_items(top(), std::move(items), "ADDITEMS");
        break;
      }
      case 0x91: push(PyValue::set(pop_mark())); break;
      // Globals and objects
      case 'c': {
        std::string module = line();
        std::string name = line();
        push_global(module, name);
        break;
      }
      case 0x93: {
        auto name = pop();
        auto module = pop();
        SMPLCAP_CHECK(module->kind == PyKind::String && name->kind == PyKind::String, FormatError, what_,
                      ": STACK_GLOBAL needs two strings");
        push_global(module->str(), name->str());
        break;
      }
      case 'R': {
        auto args = pop();
        auto fn = pop();
        push(do_reduce(fn, args));
        break;
      }
      case 0x81: {
        auto args = pop();
        auto cls = pop();
        push(do_newobj(cls, args));
        break;
      }
      case 0x92: {
        pop();  // kwargs
        auto args = pop();
        auto cls = pop();
        push(do_newobj(cls, args));
        break;
      }
      case 'i': {  // INST module\nname\n, MARK args
        std::string module = line();
        std::string name = line();
        auto args = pop_mark();
        push_global(module, name);
        auto cls = pop();
        push(do_newobj(cls, PyValue::tuple(std::move(args))));
        break;
      }
      case 'o': {  // OBJ: MARK cls args...
        auto items = pop_mark();
        SMPLCAP_CHECK(!items.empty(), FormatError, what_, ": OBJ without a class");
        auto cls = items.front();
        items.erase(items.begin());
        push(do_newobj(cls, PyValue::tuple(std::move(items))));
        break;
      }
      case 'b': do_build(); break;
      case 0x82:
      case 0x83:
      case 0x84:
        throw FormatError(str(what_, ": pickle extension codes (EXT1/2/4) are not supported"));
      // Memo
      case 'p': {
        std::string s = line();
        SMPLCAP_CHECK(!s.empty() && s.size() < 19 && s.find_first_not_of("0123456789") == std::string::npos,
                      FormatError, what_, ": bad PUT index");
        memo_put(std::stoull(s));
        break;
      }
      case 'q': memo_put(u8()); break;
      case 'r': memo_put(le(4)); break;
      case 0x94: memo_put(memo_.size()); break;
      case 'g': {
        std::string s = line();
        SMPLCAP_CHECK(!s.empty() && s.size() < 19 && s.find_first_not_of("0123456789") == std::string::npos,
                      FormatError, what_, ": bad GET index");
        memo_get(std::stoull(s));
        break;
      }
      case 'h': memo_get(u8()); break;
      case 'j': memo_get(le(4)); break;
      // Persistent ids
      case 'P': {
        auto pid = PyValue::from_string(line());
        SMPLCAP_CHECK(bool(opts_.persistent_load), FormatError, what_, ": persistent ids (PERSID) are not supported here");
        push(opts_.persistent_load(pid));
        break;
      }
      case 'Q': {
        auto pid = pop();
        SMPLCAP_CHECK(bool(opts_.persistent_load), FormatError, what_,
                      ": persistent ids (BINPERSID) are not supported here");
        push(opts_.persistent_load(pid));
        break;
      }
      default:
        throw FormatError(str(what_, ": unknown pickle opcode 0x", std::hex, int(op), std::dec, " at byte ", pos_ - 1));
    }
    SMPLCAP_CHECK(stack_.empty() || stack_.back() != nullptr, FormatError, what_, ": a handler returned null");
  }

  const std::string& d_;
  const std::string& what_;
  const UnpicklerOptions& opts_;
  size_t pos_ = 0;
  std::vector<PyValuePtr> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, PyValuePtr> memo_;
  std::vector<std::weak_ptr<PyValue>> pushed_;
  bool cycles_checked_ = false;
};

}  // namespace

PyValuePtr unpickle(const std::string& bytes, const std::string& what, const UnpicklerOptions& options) {
  SMPLCAP_CHECK(!bytes.empty(), FormatError, what, ": empty file, expected a pickle");
  return Unpickler(bytes, what, options).run();
}

PyValuePtr unpickle_file(const std::string& path, const UnpicklerOptions& options) {
  return unpickle(read_file(path), path, options);
}

// ---- Conversions ----------------------------------------------------------------------------------

bool is_sparse_matrix(const PyValuePtr& v) {
  return v && v->kind == PyKind::Object && v->module.rfind("scipy.sparse", 0) == 0 &&
         (v->name == "csc_matrix" || v->name == "csr_matrix" || v->name == "csc_array" || v->name == "csr_array");
}

at::Tensor sparse_to_dense(const PyValuePtr& v, const std::string& what) {
  SMPLCAP_CHECK(is_sparse_matrix(v), FormatError, what, ": expected a scipy csc/csr matrix, got ", describe(v));
  const PyValuePtr& st = v->state;
  SMPLCAP_CHECK(st && st->kind == PyKind::Dict, FormatError, what, ": sparse matrix without a state dict");
  PyValuePtr shape = st->get("_shape");
  if (!shape) shape = st->get("shape");
  PyValuePtr data = st->get("data"), indices = st->get("indices"), indptr = st->get("indptr");
  SMPLCAP_CHECK(shape && data && indices && indptr, FormatError, what,
                ": sparse matrix state lacks _shape, data, indices or indptr");
  std::vector<int64_t> dims = shape_of(shape, what);
  SMPLCAP_CHECK(dims.size() == 2, FormatError, what, ": sparse matrix _shape must have 2 dims");
  for (const auto* p : {&data, &indices, &indptr}) {
    SMPLCAP_CHECK((*p)->kind == PyKind::Array && (*p)->tensor.defined() && (*p)->tensor.dim() == 1, FormatError,
                  what, ": sparse matrix data/indices/indptr must be 1-D numeric arrays");
  }
  int64_t total = 0;
  SMPLCAP_CHECK(!__builtin_mul_overflow(dims[0], dims[1], &total) && total <= (int64_t(1) << 28), FormatError, what,
                ": sparse matrix of shape (", dims[0], ", ", dims[1], ") is too large to densify");
  const bool csc = v->name.rfind("csc", 0) == 0;
  const int64_t major = csc ? dims[1] : dims[0], minor = csc ? dims[0] : dims[1];
  at::Tensor vals = data->tensor.to(at::kDouble).contiguous();
  at::Tensor idx = indices->tensor.to(at::kLong).contiguous();
  at::Tensor ptr = indptr->tensor.to(at::kLong).contiguous();
  SMPLCAP_CHECK(ptr.numel() == major + 1, FormatError, what, ": sparse indptr has ", ptr.numel(), " entries, expected ",
                major + 1);
  SMPLCAP_CHECK(idx.numel() == vals.numel(), FormatError, what, ": sparse indices and data differ in length");
  at::Tensor dense = at::zeros({dims[0], dims[1]}, at::kDouble);
  double* out = dense.data_ptr<double>();
  const double* pv = vals.data_ptr<double>();
  const int64_t* pi = idx.data_ptr<int64_t>();
  const int64_t* pp = ptr.data_ptr<int64_t>();
  const int64_t nnz = idx.numel();
  for (int64_t j = 0; j < major; ++j) {
    SMPLCAP_CHECK(pp[j] >= 0 && pp[j] <= pp[j + 1] && pp[j + 1] <= nnz, FormatError, what, ": sparse indptr is not monotonic or exceeds nnz");
    for (int64_t k = pp[j]; k < pp[j + 1]; ++k) {
      SMPLCAP_CHECK(pi[k] >= 0 && pi[k] < minor, FormatError, what, ": sparse index ", pi[k], " out of range");
      if (csc) out[pi[k] * dims[1] + j] += pv[k];
      else out[j * dims[1] + pi[k]] += pv[k];
    }
  }
  return dense;
}

at::Tensor pyvalue_to_tensor(const PyValuePtr& v, const std::string& what) {
  if (!v) return at::Tensor();
  switch (v->kind) {
    case PyKind::Array: return v->tensor;  // undefined for string arrays
    case PyKind::Bool: return at::scalar_tensor(v->boolean, at::kBool);
    case PyKind::Int: return v->big_int ? at::Tensor() : at::scalar_tensor(v->integer, at::kLong);
    case PyKind::Float: return at::scalar_tensor(v->real, at::kDouble);
    case PyKind::Object: {
      if (is_sparse_matrix(v)) return sparse_to_dense(v, what);
      if (v->module == "chumpy" || v->module.rfind("chumpy.", 0) == 0) {
        PyValuePtr x = v->state ? v->state->get("x") : nullptr;
        SMPLCAP_CHECK(x, FormatError, what, ": chumpy object ", v->qualified_name(), " has no 'x' in its state");
        if (x->kind == PyKind::Object && (x->module.rfind("chumpy", 0) == 0)) {
          PyValuePtr inner = x->state ? x->state->get("x") : nullptr;  // one level of nesting
          return inner && inner->kind == PyKind::Array ? inner->tensor : at::Tensor();
        }
        return x->kind == PyKind::Array ? x->tensor : pyvalue_to_tensor(x->kind == PyKind::Object ? nullptr : x, what);
      }
      return at::Tensor();
    }
    default: return at::Tensor();
  }
}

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
      dtype(descr_of(t.scalar_type()));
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
