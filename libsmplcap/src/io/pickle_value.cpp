// SPDX-License-Identifier: BSD-3-Clause
// PyValue, the restricted unpickler's value tree (io/pickle.h): constructors, accessors, describe().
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
namespace {
PyValuePtr sequence(PyKind kind, std::vector<PyValuePtr> items) {
  auto p = std::make_shared<PyValue>(kind);
  p->items = std::move(items);
  return p;
}
}  // namespace
PyValuePtr PyValue::list(std::vector<PyValuePtr> items) { return sequence(PyKind::List, std::move(items)); }
PyValuePtr PyValue::tuple(std::vector<PyValuePtr> items) { return sequence(PyKind::Tuple, std::move(items)); }
PyValuePtr PyValue::set(std::vector<PyValuePtr> items) { return sequence(PyKind::Set, std::move(items)); }
PyValuePtr PyValue::dict(std::vector<std::pair<PyValuePtr, PyValuePtr>> entries) {
  auto p = std::make_shared<PyValue>(PyKind::Dict);
  p->entries = std::move(entries);
  return p;
}

namespace detail {

std::string numpy_descr(c10::ScalarType t) {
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

std::vector<int64_t> pickle_shape(const PyValuePtr& v, const std::string& what) {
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

}  // namespace detail

PyValuePtr PyValue::array(const at::Tensor& tensor) {
  SMPLCAP_CHECK(tensor.defined(), ConfigError, "PyValue::array: undefined tensor");
  auto p = std::make_shared<PyValue>(PyKind::Array);
  p->tensor = tensor.detach().to(at::kCPU).contiguous();
  p->descr = detail::numpy_descr(p->tensor.scalar_type());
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

}  // namespace smplcap::io
