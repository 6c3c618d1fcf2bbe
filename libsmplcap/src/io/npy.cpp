// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/npy.h"

#include <torch/types.h>

#include <algorithm>
#include <cstring>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/zip.h"
#include "io_detail.h"

namespace smplcap::io {

namespace {

constexpr char kMagic[] = "\x93NUMPY";

/// A parsed numpy dtype string such as "<f8" or "|S10".
struct Dtype {
  char order = '<';  // '<', '>', '|', '='
  char kind = 'f';   // f, i, u, b, U, S, c, O, V ...
  int64_t size = 0;  // bytes per item (for U: characters)
};

Dtype parse_descr(const std::string& descr, const std::string& what) {
  Dtype d;
  size_t i = 0;
  if (!descr.empty() && (descr[0] == '<' || descr[0] == '>' || descr[0] == '|' || descr[0] == '=')) {
    d.order = descr[0];
    i = 1;
  }
  SMPLCAP_CHECK(i < descr.size(), FormatError, what, ": empty dtype '", descr, "'");
  d.kind = descr[i++];
  if (d.kind == 'O') {
    throw FormatError(str(what, ": object arrays (dtype '", descr,
                          "') need pickle to load and are refused; save the array with a numeric or "
                          "string dtype"));
  }
  std::string num = descr.substr(i);
  SMPLCAP_CHECK(!num.empty() && num.size() < 12 && num.find_first_not_of("0123456789") == std::string::npos,
                FormatError, what, ": unsupported dtype '", descr, "'");
  d.size = std::stoll(num);
  return d;
}

c10::ScalarType scalar_type_for(const Dtype& d, const std::string& descr, const std::string& what) {
  switch (d.kind) {
    case 'f':
      if (d.size == 2) return at::kHalf;
      if (d.size == 4) return at::kFloat;
      if (d.size == 8) return at::kDouble;
      break;
    case 'i':
      if (d.size == 1) return at::kChar;
      if (d.size == 2) return at::kShort;
      if (d.size == 4) return at::kInt;
      if (d.size == 8) return at::kLong;
      break;
    case 'u':
      if (d.size == 1) return at::kByte;
      if (d.size == 2) return at::kInt;
      if (d.size == 4 || d.size == 8) return at::kLong;
      break;
    case 'b':
      if (d.size == 1) return at::kBool;
      break;
    case 'c':
      if (d.size == 8) return at::kComplexFloat;
      if (d.size == 16) return at::kComplexDouble;
      break;
    default:
      break;
  }
  throw FormatError(str(what, ": unsupported dtype '", descr, "'"));
}

bool host_is_little() {
  const uint16_t x = 1;
  return *reinterpret_cast<const uint8_t*>(&x) == 1;
}

}  // namespace

namespace detail {

int64_t checked_numel(const std::vector<int64_t>& shape, int64_t itemsize, const std::string& what) {
  // `span`, the product of the nonzero dimensions, bounds every stride a tensor of this shape has:
  // a shape such as (0, 10^17, 10^17) holds no items, yet its strides would overflow int64 (and
  // libtorch's SymInt takes such values for symbolic sizes).
  int64_t span = 1;
  bool empty = false;
  for (int64_t s : shape) {
    SMPLCAP_CHECK(s >= 0, FormatError, what, ": negative dimension in shape");
    if (s == 0) {
      empty = true;
      continue;
    }
    SMPLCAP_CHECK(!__builtin_mul_overflow(span, s, &span), FormatError, what, ": shape too large");
  }
  int64_t bytes = 0;
  SMPLCAP_CHECK(!__builtin_mul_overflow(span, std::max<int64_t>(itemsize, 1), &bytes) && bytes < (int64_t(1) << 62),
                FormatError, what, ": shape too large");
  return empty ? 0 : span;
}

at::Tensor tensor_from_raw(const char* data, size_t avail, const std::string& descr,
                           const std::vector<int64_t>& shape, bool fortran_order, const std::string& what) {
  Dtype d = parse_descr(descr, what);
  SMPLCAP_CHECK(d.kind != 'U' && d.kind != 'S', FormatError, what, ": expected a numeric dtype, got '", descr, "'");
  c10::ScalarType st = scalar_type_for(d, descr, what);
  int64_t n = checked_numel(shape, d.size, what);
  const uint64_t need = static_cast<uint64_t>(n) * static_cast<uint64_t>(d.size);
  SMPLCAP_CHECK(avail >= need, FormatError, what, ": data truncated: ", avail, " bytes for ", n,
                " items of dtype '", descr, "' (", need, " bytes needed)");
  // Read into a buffer of the file's item type, then convert to the torch dtype.
  c10::ScalarType raw_type = st;
  if (d.kind == 'u' && d.size == 2) raw_type = at::kShort;  // reinterpret, widen below
  if (d.kind == 'u' && d.size == 4) raw_type = at::kInt;
  at::Tensor raw = at::empty({n}, at::TensorOptions().dtype(raw_type));
  if (need) std::memcpy(raw.data_ptr(), data, need);
  const bool swap = d.order == '>' && d.size > 1 && host_is_little();
  if (swap) {
    auto* p = static_cast<uint8_t*>(raw.data_ptr());
    const int64_t sz = d.kind == 'c' ? d.size / 2 : d.size;  // complex: swap each half
    for (int64_t i = 0; i < static_cast<int64_t>(need); i += sz) std::reverse(p + i, p + i + sz);
  }
  at::Tensor t;
  if (d.kind == 'u' && d.size == 2) {
    t = raw.view(at::kShort).to(at::kInt).bitwise_and(0xFFFF);
  } else if (d.kind == 'u' && d.size == 4) {
    t = raw.to(at::kLong).bitwise_and(int64_t(0xFFFFFFFF));
  } else if (d.kind == 'b') {
    // numpy writes 0/1 but be safe with other nonzero bytes.
    t = raw.view(at::kByte).ne(0);
  } else {
    t = raw;
  }
  if (fortran_order && shape.size() > 1) {
    std::vector<int64_t> rev(shape.rbegin(), shape.rend());
    std::vector<int64_t> perm;
    for (int64_t i = static_cast<int64_t>(shape.size()) - 1; i >= 0; --i) perm.push_back(i);
    return t.reshape(rev).permute(perm).contiguous();
  }
  return t.reshape(shape);
}

}  // namespace detail

namespace {

/// Tiny parser for the header's Python dict literal.
class HeaderParser {
 public:
  HeaderParser(const std::string& s, const std::string& what) : s_(s), what_(what) {}

  void parse(std::string& descr, bool& fortran, std::vector<int64_t>& shape) {
    bool have_descr = false, have_fortran = false, have_shape = false;
    skip();
    expect('{');
    while (true) {
      skip();
      if (peek() == '}') break;
      std::string key = parse_string();
      skip();
      expect(':');
      skip();
      if (key == "descr") {
        SMPLCAP_CHECK(peek() == '\'' || peek() == '"', FormatError, what_,
                      ": structured dtypes are not supported (descr is not a string)");
        descr = parse_string();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran = parse_bool();
        have_fortran = true;
      } else if (key == "shape") {
        shape = parse_shape();
        have_shape = true;
      } else {
        throw FormatError(str(what_, ": unexpected key '", key, "' in the npy header"));
      }
      skip();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      skip();
      expect('}');
      --pos_;
      break;
    }
    expect('}');
    SMPLCAP_CHECK(have_descr && have_fortran && have_shape, FormatError, what_,
                  ": npy header lacks descr, fortran_order or shape: ", s_);
  }

 private:
  char peek() const {
    SMPLCAP_CHECK(pos_ < s_.size(), FormatError, what_, ": npy header ends early: ", s_);
    return s_[pos_];
  }
  void skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\t' || s_[pos_] == '\r'))
      ++pos_;
  }
  void expect(char c) {
    SMPLCAP_CHECK(peek() == c, FormatError, what_, ": malformed npy header (expected '", c, "' at ", pos_,
                  "): ", s_);
    ++pos_;
  }
  std::string parse_string() {
    char q = peek();
    SMPLCAP_CHECK(q == '\'' || q == '"', FormatError, what_, ": malformed npy header (expected a string): ", s_);
    ++pos_;
    size_t end = s_.find(q, pos_);
    SMPLCAP_CHECK(end != std::string::npos, FormatError, what_, ": malformed npy header (open string): ", s_);
    std::string out = s_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return out;
  }
  bool parse_bool() {
    if (s_.compare(pos_, 4, "True") == 0) {
      pos_ += 4;
      return true;
    }
    if (s_.compare(pos_, 5, "False") == 0) {
      pos_ += 5;
      return false;
    }
    throw FormatError(str(what_, ": malformed npy header (fortran_order is not True/False): ", s_));
  }
  std::vector<int64_t> parse_shape() {
    std::vector<int64_t> shape;
    expect('(');
    while (true) {
      skip();
      if (peek() == ')') break;
      size_t start = pos_;
      while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
      // numpy may write Python 2 longs as "3L".
      std::string num = s_.substr(start, pos_ - start);
      SMPLCAP_CHECK(!num.empty() && num.size() < 19, FormatError, what_, ": malformed shape in npy header: ", s_);
      shape.push_back(std::stoll(num));
      if (pos_ < s_.size() && s_[pos_] == 'L') ++pos_;
      skip();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      SMPLCAP_CHECK(peek() == ')', FormatError, what_, ": malformed shape in npy header: ", s_);
    }
    expect(')');
    return shape;
  }

  const std::string& s_;
  const std::string& what_;
  size_t pos_ = 0;
};

std::string decode_strings_item(const char* p, const Dtype& d, bool& ok) {
  ok = true;
  if (d.kind == 'S') {
    size_t n = static_cast<size_t>(d.size);
    while (n > 0 && p[n - 1] == '\0') --n;
    return std::string(p, n);
  }
  // UTF-32, d.size code points.
  std::u32string cps;
  const bool big = d.order == '>';
  for (int64_t i = 0; i < d.size; ++i) {
    const auto* b = reinterpret_cast<const uint8_t*>(p + 4 * i);
    uint32_t cp = big ? (uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | b[3])
                      : (uint32_t(b[3]) << 24 | uint32_t(b[2]) << 16 | uint32_t(b[1]) << 8 | b[0]);
    cps.push_back(cp);
  }
  while (!cps.empty() && cps.back() == 0) cps.pop_back();
  std::string out;
  for (char32_t cp : cps) {
    if (cp > 0x10FFFF) ok = false;
    detail::append_utf8(out, cp);
  }
  return out;
}

std::string format_header(const std::string& descr, const std::vector<int64_t>& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i) {
    dict += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) dict += ",";
    if (i + 1 < shape.size()) dict += " ";
  }
  dict += "), }";
  // Total header (magic + version + len + dict + '\n') padded to a multiple of 64 with spaces.
  size_t prefix = 10;
  bool v2 = false;
  size_t total = prefix + dict.size() + 1;
  size_t padded = (total + 63) / 64 * 64;
  if (padded - prefix > 65535) {
    v2 = true;
    prefix = 12;
    total = prefix + dict.size() + 1;
    padded = (total + 63) / 64 * 64;
  }
  dict.append(padded - total, ' ');
  dict += '\n';
  std::string out(kMagic, 6);
  out += static_cast<char>(v2 ? 2 : 1);
  out += '\0';
  const uint32_t len = static_cast<uint32_t>(dict.size());
  out += static_cast<char>(len & 0xFF);
  out += static_cast<char>((len >> 8) & 0xFF);
  if (v2) {
    out += static_cast<char>((len >> 16) & 0xFF);
    out += static_cast<char>((len >> 24) & 0xFF);
  }
  return out + dict;
}

}  // namespace

NpyArray parse_npy(const std::string& bytes, const std::string& what) {
  SMPLCAP_CHECK(bytes.size() >= 10 && bytes.compare(0, 6, kMagic, 6) == 0, FormatError, what,
                ": not a .npy file (bad magic or too short, ", bytes.size(), " bytes)");
  const int major = static_cast<uint8_t>(bytes[6]);
  SMPLCAP_CHECK(major >= 1 && major <= 3, FormatError, what, ": unsupported .npy format version ", major, ".",
                static_cast<int>(static_cast<uint8_t>(bytes[7])));
  size_t hlen = 0, hstart = 0;
  const auto* b = reinterpret_cast<const uint8_t*>(bytes.data());
  if (major == 1) {
    hlen = size_t(b[8]) | size_t(b[9]) << 8;
    hstart = 10;
  } else {
    SMPLCAP_CHECK(bytes.size() >= 12, FormatError, what, ": truncated .npy header");
    hlen = size_t(b[8]) | size_t(b[9]) << 8 | size_t(b[10]) << 16 | size_t(b[11]) << 24;
    hstart = 12;
  }
  SMPLCAP_CHECK(bytes.size() >= hstart + hlen, FormatError, what, ": truncated .npy header (", bytes.size(),
                " bytes, header needs ", hstart + hlen, ")");
  std::string header = bytes.substr(hstart, hlen);
  NpyArray arr;
  bool fortran = false;
  HeaderParser(header, what).parse(arr.descr, fortran, arr.shape);
  const char* data = bytes.data() + hstart + hlen;
  const size_t avail = bytes.size() - hstart - hlen;
  Dtype d = parse_descr(arr.descr, what);
  if (d.kind == 'U' || d.kind == 'S') {
    arr.strings = detail::strings_from_raw(data, avail, arr.descr, arr.shape, fortran, what);
    return arr;
  }
  arr.tensor = detail::tensor_from_raw(data, avail, arr.descr, arr.shape, fortran, what);
  return arr;
}

std::string format_npy(const at::Tensor& tensor) {
  SMPLCAP_CHECK(tensor.defined(), ConfigError, "format_npy: undefined tensor");
  at::Tensor t = tensor.detach().to(at::kCPU).contiguous();
  std::string descr;
  switch (t.scalar_type()) {
    case at::kBool: descr = "|b1"; break;
    case at::kByte: descr = "|u1"; break;
    case at::kChar: descr = "|i1"; break;
    case at::kShort: descr = "<i2"; break;
    case at::kInt: descr = "<i4"; break;
    case at::kLong: descr = "<i8"; break;
    case at::kHalf: descr = "<f2"; break;
    case at::kFloat: descr = "<f4"; break;
    case at::kDouble: descr = "<f8"; break;
    case at::kComplexFloat: descr = "<c8"; break;
    case at::kComplexDouble: descr = "<c16"; break;
    default:
      throw ConfigError(::smplcap::str("format_npy: dtype ", t.scalar_type(), " has no numpy equivalent"));
  }
  SMPLCAP_CHECK(host_is_little(), ConfigError, "format_npy: big-endian hosts are not supported");
  std::vector<int64_t> shape(t.sizes().begin(), t.sizes().end());
  std::string out = format_header(descr, shape);
  const size_t nbytes = static_cast<size_t>(t.numel()) * t.element_size();
  out.append(static_cast<const char*>(t.data_ptr()), nbytes);
  return out;
}

std::string format_npy_strings(const std::vector<std::string>& strings, const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t s : shape) {
    SMPLCAP_CHECK(s >= 0, ConfigError, "format_npy_strings: negative dimension");
    n *= s;
  }
  SMPLCAP_CHECK(n == static_cast<int64_t>(strings.size()), ConfigError, "format_npy_strings: ", strings.size(),
                " strings do not fill shape of ", n, " items");
  std::vector<std::u32string> cps;
  size_t maxlen = 1;
  for (const auto& s : strings) {
    cps.push_back(detail::decode_utf8_lenient(s));
    maxlen = std::max(maxlen, cps.back().size());
  }
  std::string out = format_header("<U" + std::to_string(maxlen), shape);
  for (const auto& u : cps) {
    for (size_t i = 0; i < maxlen; ++i) {
      uint32_t cp = i < u.size() ? static_cast<uint32_t>(u[i]) : 0;
      for (int k = 0; k < 4; ++k) out += static_cast<char>((cp >> (8 * k)) & 0xFF);
    }
  }
  return out;
}

std::string format_npy(const NpyArray& array) {
  if (array.is_string()) return format_npy_strings(array.strings, array.shape);
  return format_npy(array.tensor);
}

NpyArray read_npy(const std::string& path) { return parse_npy(read_file(path), path); }

void write_npy(const std::string& path, const at::Tensor& tensor) { write_file_atomically(path, format_npy(tensor)); }

std::map<std::string, NpyArray> read_npz(const std::string& path) {
  ZipReader zip(path);
  std::map<std::string, NpyArray> out;
  for (const std::string& name : zip.names()) {
    if (!name.empty() && name.back() == '/') continue;  // folder entries
    std::string key = name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    out[key] = parse_npy(zip.read(name), str(path, ": key '", key, "'"));
  }
  return out;
}

void write_npz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool compress) {
  std::vector<ZipEntry> entries;
  for (const auto& [key, arr] : arrays) {
    SMPLCAP_CHECK(!key.empty(), ConfigError, path, ": empty key");
    entries.emplace_back(key + ".npy", format_npy(arr));
  }
  write_zip(path, entries, compress);
}

void write_npz(const std::string& path, const std::map<std::string, at::Tensor>& arrays, bool compress) {
  std::vector<ZipEntry> entries;
  for (const auto& [key, t] : arrays) {
    SMPLCAP_CHECK(!key.empty(), ConfigError, path, ": empty key");
    SMPLCAP_CHECK(t.defined(), ConfigError, path, ": key '", key, "': undefined tensor");
    entries.emplace_back(key + ".npy", format_npy(t));
  }
  write_zip(path, entries, compress);
}

namespace detail {

std::vector<std::string> strings_from_raw(const char* data, size_t avail, const std::string& descr,
                                          const std::vector<int64_t>& shape, bool fortran_order,
                                          const std::string& what) {
  Dtype d = parse_descr(descr, what);
  SMPLCAP_CHECK(d.kind == 'U' || d.kind == 'S', FormatError, what, ": expected a string dtype, got '", descr, "'");
  std::vector<std::string> out;
  const int64_t item = d.kind == 'U' ? 4 * d.size : d.size;
  SMPLCAP_CHECK(d.size > 0 || detail::checked_numel(shape, 1, what) == 0, FormatError, what,
                ": zero-length string dtype '", descr, "'");
  int64_t n = detail::checked_numel(shape, item, what);
  const uint64_t need = static_cast<uint64_t>(n) * static_cast<uint64_t>(item);
  SMPLCAP_CHECK(avail >= need, FormatError, what, ": data truncated: ", avail, " bytes for ", n,
                " strings of dtype '", descr, "' (", need, " bytes needed)");
  out.resize(static_cast<size_t>(n));
  // Fortran order: item k in file order is element with reversed-index layout.
  const size_t nd = shape.size();
  std::vector<int64_t> cstride(nd, 1), fstride(nd, 1);
  for (size_t i = nd; i-- > 1;) cstride[i - 1] = cstride[i] * shape[i];
  for (size_t i = 1; i < nd; ++i) fstride[i] = fstride[i - 1] * shape[i - 1];
  for (int64_t k = 0; k < n; ++k) {
    int64_t src = k;
    if (fortran_order && nd > 1) {
      src = 0;
      int64_t rem = k;
      for (size_t i = 0; i < nd; ++i) {
        int64_t idx = rem / cstride[i];
        rem %= cstride[i];
        src += idx * fstride[i];
      }
    }
    bool ok = true;
    out[static_cast<size_t>(k)] = decode_strings_item(data + src * item, d, ok);
    SMPLCAP_CHECK(ok, FormatError, what, ": invalid code point in string item ", src);
  }
  return out;
}

}  // namespace detail

}  // namespace smplcap::io
