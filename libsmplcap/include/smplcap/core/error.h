// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The library's one error policy: every failure a user can cause is thrown as a subclass of
/// smplcap::Error whose message names the file, the key or field, and what was expected.
/// Python maps IoError → OSError, FormatError/ConfigError → ValueError (see python/src/module.cpp).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace smplcap {

/// Base of every exception the library throws on purpose.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A file could not be opened, read, or written (missing file, permission, disk full).
class IoError : public Error {
 public:
  using Error::Error;
};

/// A file was read but its content is not what the format requires (missing key, wrong shape,
/// truncated data, NaN in a model, a pickle asking for a forbidden global).
class FormatError : public Error {
 public:
  using Error::Error;
};

/// An option or argument is invalid (bad shape of an input tensor, unknown backbone name, ...).
class ConfigError : public Error {
 public:
  using Error::Error;
};

namespace detail {
inline void append_all(std::ostringstream&) {}
template <typename T, typename... Rest>
void append_all(std::ostringstream& os, const T& v, const Rest&... rest) {
  os << v;
  append_all(os, rest...);
}
}  // namespace detail

/// Concatenates its arguments with operator<< (like c10::str), for building error messages.
template <typename... Args>
std::string str(const Args&... args) {
  std::ostringstream os;
  detail::append_all(os, args...);
  return os.str();
}

}  // namespace smplcap

/// Throws `ErrType(str(args...))` when `cond` is false.
#define SMPLCAP_CHECK(cond, ErrType, ...)                 \
  do {                                                    \
    if (!(cond)) throw ErrType(::smplcap::str(__VA_ARGS__)); \
  } while (0)
