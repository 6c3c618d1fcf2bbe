// SPDX-License-Identifier: BSD-3-Clause
// Restricted unpickler: a stack machine over the pickle opcodes (see CPython Lib/pickletools.py for
// the opcode reference) that builds PyValue trees and never calls anything outside the allowlist;
// then PyValue → tensor conversions. The value tree is pickle_value.cpp, the allowlist
// pickle_allowlist.cpp, the writer pickle_write.cpp.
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
    auto it = opts_.extra_globals().find(key);
    if (it != opts_.extra_globals().end()) return &it->second;
    if (opts_.default_globals()) {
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
                  "' from ", what_, ": ", detail::kRefusalHint);
    push(PyValue::global(module, name));
  }

  const GlobalHandler& handler_of(const PyValuePtr& callable, const char* op) {
    SMPLCAP_CHECK(callable && callable->kind == PyKind::Global, FormatError, what_, ": ", op,
                  " needs a class or function, got ", describe(callable), " (byte ", pos_ - 1, ")");
    const GlobalHandler* h = find_handler(callable->module, callable->name);
    SMPLCAP_CHECK(h != nullptr, FormatError, "refusing to load global '", callable->qualified_name(), "' from ",
                  what_, ": ", detail::kRefusalHint);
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
        SMPLCAP_CHECK(bool(opts_.persistent_load()), FormatError, what_, ": persistent ids (PERSID) are not supported here");
        push(opts_.persistent_load()(pid));
        break;
      }
      case 'Q': {
        auto pid = pop();
        SMPLCAP_CHECK(bool(opts_.persistent_load()), FormatError, what_,
                      ": persistent ids (BINPERSID) are not supported here");
        push(opts_.persistent_load()(pid));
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
  try {
    return Unpickler(bytes, what, options).run();
  } catch (const FormatError& e) {
    // Protocol 2 and later start with PROTO (0x80); a file that does not and fails is most likely
    // not a pickle at all (a text file, an .npz renamed): say so beside the opcode error.
    if (static_cast<unsigned char>(bytes[0]) == 0x80) throw;
    std::string head;
    for (size_t i = 0; i < bytes.size() && i < 8; ++i) {
      const unsigned char c = static_cast<unsigned char>(bytes[i]);
      head += (c >= 0x20 && c < 0x7f) ? std::string(1, char(c)) : str("\\x", "0123456789abcdef"[c >> 4], "0123456789abcdef"[c & 15]);
    }
    throw FormatError(str(e.what(), " (not a pickle? the file starts with '", head,
                          "'; a pickle of protocol 2 or later starts with byte 0x80)"));
  }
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
  std::vector<int64_t> dims = detail::pickle_shape(shape, what);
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

}  // namespace smplcap::io
