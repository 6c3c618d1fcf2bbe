// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// A restricted unpickler and a small protocol-2 pickle writer.
///
/// The unpickler never executes pickle code. It parses protocols 0-5 into a tree of PyValue, and
/// every GLOBAL / STACK_GLOBAL goes through an allowlist: numpy arrays, dtypes and scalars are
/// rebuilt, chumpy and scipy sparse objects are kept as Object (class + state), a few harmless
/// builtins (set, frozenset, bytes, bytearray, OrderedDict, `_codecs encode`) are evaluated, and any
/// other global is refused with a FormatError naming it. Other loaders (the torch `.pth` reader)
/// extend the allowlist through UnpicklerOptions.
///
/// Example:
/// \code
///   auto root = smplcap::io::unpickle_file("basicModel_neutral_lbs_10_207_0_v1.0.0.pkl");
///   at::Tensor v = smplcap::io::pyvalue_to_tensor(root->get("v_template"), "v_template");
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace smplcap::io {

/// The kinds of value a pickle can hold.
enum class PyKind { None, Bool, Int, Float, String, Bytes, List, Tuple, Dict, Set, Array, Object, Global };

/// Name of a kind ("dict", "ndarray", ...), for error messages.
const char* kind_name(PyKind kind);

struct PyValue;
/// Values are shared: the pickle memo and containers may hold the same object twice.
using PyValuePtr = std::shared_ptr<PyValue>;

/// One unpickled value. Fields are used according to `kind`.
struct PyValue {
  PyKind kind = PyKind::None;
  bool boolean = false;  ///< Bool
  int64_t integer = 0;   ///< Int (when big_int, the low 64 bits)
  bool big_int = false;  ///< Int that did not fit int64: `text` holds its little-endian two's complement bytes
  double real = 0.0;     ///< Float
  /// String: UTF-8 text; when `raw8`, the raw bytes of a Python 2 `str` (decoded as Latin-1 by text()).
  /// Bytes: the raw bytes. Global/Object: unused.
  std::string text;
  bool raw8 = false;
  /// List / Tuple / Set items; Object: unused.
  std::vector<PyValuePtr> items;
  /// Dict entries in insertion order (keys may be any value).
  std::vector<std::pair<PyValuePtr, PyValuePtr>> entries;
  /// Array (numpy ndarray or numpy scalar, shape {}): dtype string ("<f8", "<U13"), shape, and
  /// either `tensor` (numeric, C-contiguous CPU) or `strings` (C order).
  std::string descr;
  std::vector<int64_t> shape;
  at::Tensor tensor;
  std::vector<std::string> strings;
  /// Global and Object: the class, e.g. module "chumpy.ch", name "Ch".
  std::string module, name;
  /// Object: constructor arguments (a Tuple, may be null) and the BUILD state (may be null).
  PyValuePtr args, state;

  PyValue() = default;
  explicit PyValue(PyKind k) : kind(k) {}
  /// Releases deep trees iteratively, so a maliciously nested pickle cannot overflow the stack.
  ~PyValue();
  PyValue(const PyValue&) = delete;
  PyValue& operator=(const PyValue&) = delete;

  bool is(PyKind k) const { return kind == k; }
  /// "module name" of a Global or Object.
  std::string qualified_name() const { return module + " " + name; }
  /// String as UTF-8 (Python 2 strings decoded as Latin-1, as `encoding='latin1'` does).
  std::string str() const;
  /// Bytes, or a Python 2 string's raw bytes; FormatError for other kinds.
  std::string bytes() const;
  /// Dict lookup by string key (unicode or Python 2 str keys); nullptr when absent or not a dict.
  PyValuePtr get(const std::string& key) const;
  /// Dict keys that are strings, in order.
  std::vector<std::string> string_keys() const;

  // Constructors for building values (used by the writer and by handlers).
  static PyValuePtr none();
  static PyValuePtr from_bool(bool v);
  static PyValuePtr from_int(int64_t v);
  static PyValuePtr from_float(double v);
  static PyValuePtr from_string(std::string utf8);
  static PyValuePtr from_bytes(std::string raw);
  static PyValuePtr list(std::vector<PyValuePtr> items = {});
  static PyValuePtr tuple(std::vector<PyValuePtr> items = {});
  static PyValuePtr set(std::vector<PyValuePtr> items = {});
  static PyValuePtr dict(std::vector<std::pair<PyValuePtr, PyValuePtr>> entries = {});
  /// A numpy ndarray holding `tensor` (moved to CPU, made contiguous; descr from its dtype).
  static PyValuePtr array(const at::Tensor& tensor);
  /// A numpy `<U` ndarray of strings.
  static PyValuePtr string_array(std::vector<std::string> strings, std::vector<int64_t> shape);
  static PyValuePtr global(std::string module, std::string name);
  static PyValuePtr object(std::string module, std::string name, PyValuePtr args, PyValuePtr state);

  /// Dict insertion helper (string key).
  void set_item(const std::string& key, PyValuePtr value);
};

/// Short description of a value for error messages ("dict with 3 entries", "ndarray <f8 [6890, 3]").
std::string describe(const PyValuePtr& v);

/// What an allowed global does when the pickle uses it.
struct GlobalHandler {
  /// REDUCE (call with a Tuple of arguments). Unset: the result is an Object of this class with `args`.
  std::function<PyValuePtr(const PyValuePtr& args, const std::string& what)> reduce;
  /// NEWOBJ / NEWOBJ_EX (cls.__new__(cls, *args)). Unset: an Object of this class with `args`.
  std::function<PyValuePtr(const PyValuePtr& args, const std::string& what)> newobj;
  /// BUILD on an Object of this class (setstate). Unset: the state is stored in Object::state.
  std::function<PyValuePtr(const PyValuePtr& obj, const PyValuePtr& state, const std::string& what)> build;
};

/// Options of the unpickler.
struct UnpicklerOptions {
  /// Extra allowed globals keyed by "module name" (e.g. "torch._utils _rebuild_tensor_v2"); they take
  /// precedence over the built-in table.
  using Globals = std::map<std::string, GlobalHandler>;
  TORCH_ARG(Globals, extra_globals) = {};
  /// Called for PERSID / BINPERSID with the persistent id; unset → FormatError.
  using PersistentLoad = std::function<PyValuePtr(const PyValuePtr& pid)>;
  TORCH_ARG(PersistentLoad, persistent_load) = {};
  /// When false, only `extra_globals` are allowed (no numpy/scipy/chumpy defaults).
  TORCH_ARG(bool, default_globals) = true;
};

/// The built-in allowlist (numpy, scipy sparse, chumpy, safe builtins) as "module name" → handler.
/// chumpy classes are matched by module prefix "chumpy" in addition to this table.
const std::map<std::string, GlobalHandler>& default_pickle_globals();

/// Unpickles `bytes`. `what` names the file in errors. Throws FormatError on malformed or truncated
/// input, on a refused global ("refusing to load global 'os system' from X.pkl: ..."), and on
/// out-of-band buffers and extension codes, which are not supported.
PyValuePtr unpickle(const std::string& bytes, const std::string& what, const UnpicklerOptions& options = {});

/// Reads and unpickles a file; IoError when it cannot be read.
PyValuePtr unpickle_file(const std::string& path, const UnpicklerOptions& options = {});

/// Numeric content of a value as a CPU tensor: numpy arrays (numeric) as is, chumpy objects as
/// their state's `x`, scipy csc/csr matrices densified to float64 [rows, cols], Python bools/ints/
/// floats as 0-d tensors. Returns an undefined tensor for anything else (strings, dicts, ...).
/// FormatError (naming `what`) when a sparse matrix or chumpy state is malformed.
at::Tensor pyvalue_to_tensor(const PyValuePtr& value, const std::string& what);

/// True when the value is an Object of a scipy sparse csc/csr class.
bool is_sparse_matrix(const PyValuePtr& value);
/// Densifies a scipy csc/csr Object to float64 [rows, cols]; FormatError naming `what` on bad indices.
at::Tensor sparse_to_dense(const PyValuePtr& value, const std::string& what);

// ---- Writer ---------------------------------------------------------------------------------------

/// A chumpy `Ch` object holding `x` (written as NEWOBJ `chumpy.ch Ch` + BUILD with the official
/// SMPL state dict: x, _dirty_vars=set(), _itr=None, _make_dense=False, _make_sparse=False,
/// _depends_on_deps={}).
PyValuePtr make_chumpy(const at::Tensor& x);
/// A `scipy.sparse.csc csc_matrix` of the 2-D tensor `dense` (entries != 0 kept; data float64,
/// indices/indptr int32; state _shape, data, indices, indptr, maxprint=50).
PyValuePtr make_csc_matrix(const at::Tensor& dense);

/// Serialises a value as a protocol-2 pickle as Python 3 writes it (str as BINUNICODE, bytes as
/// `_codecs encode(str, 'latin1')`, ndarrays via `numpy.core.multiarray _reconstruct` + BUILD).
/// Supported kinds: None, Bool, Int, Float, String, Bytes, List, Tuple, Dict, Set, Array, Object
/// (NEWOBJ of its class with its args, then BUILD with its state when set). ConfigError otherwise.
std::string pickle_dumps(const PyValuePtr& value);

/// Writes pickle_dumps(value) to `path` atomically.
void write_pickle(const std::string& path, const PyValuePtr& value);

}  // namespace smplcap::io
