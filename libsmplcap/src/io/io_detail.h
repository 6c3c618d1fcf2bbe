// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Helpers shared by the io sources (not installed).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::io::detail {

/// Appends code point `cp` to `out` as UTF-8.
inline void append_utf8(std::string& out, char32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

/// Decodes UTF-8; a byte that does not start a valid sequence is taken as Latin-1 (so any byte
/// string survives). Sets `*valid` false when that happened.
inline std::u32string decode_utf8_lenient(const std::string& s, bool* valid = nullptr) {
  std::u32string out;
  if (valid) *valid = true;
  const auto* p = reinterpret_cast<const uint8_t*>(s.data());
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    uint8_t c = p[i];
    int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    bool ok = len > 0 && i + len <= n;
    char32_t cp = len == 1 ? c : len == 2 ? (c & 0x1F) : len == 3 ? (c & 0x0F) : (c & 0x07);
    for (int k = 1; ok && k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) ok = false;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    if (!ok) {
      if (valid) *valid = false;
      out += static_cast<char32_t>(c);
      ++i;
    } else {
      out += cp;
      i += len;
    }
  }
  return out;
}

/// Latin-1 bytes → UTF-8.
inline std::string latin1_to_utf8(const std::string& s) {
  std::string out;
  for (unsigned char c : s) append_utf8(out, c);
  return out;
}

/// Number of items of `shape`, FormatError (prefixed with `what`) on negative dims, or when the
/// product of the nonzero dimensions times `itemsize` (a bound on every byte stride) reaches 2^62.
int64_t checked_numel(const std::vector<int64_t>& shape, int64_t itemsize, const std::string& what);

/// Builds a C-contiguous CPU tensor from raw numpy data of dtype `descr` ("<f8", ">i4", "|b1", ...)
/// and `shape`; `fortran_order` data is transposed into C order. FormatError when `avail` bytes do
/// not hold the array or the dtype is unsupported (strings and objects included).
at::Tensor tensor_from_raw(const char* data, size_t avail, const std::string& descr,
                           const std::vector<int64_t>& shape, bool fortran_order, const std::string& what);

/// Decodes numpy string data (`<U..`, `>U..`, `|S..`) of `shape` into C-order UTF-8 strings
/// (trailing NULs stripped; `|S` bytes kept as they are). FormatError when truncated.
std::vector<std::string> strings_from_raw(const char* data, size_t avail, const std::string& descr,
                                          const std::vector<int64_t>& shape, bool fortran_order,
                                          const std::string& what);

}  // namespace smplcap::io::detail
