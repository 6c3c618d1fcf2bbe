// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Range-checked reads of JSON numbers, shared by every JSON reader (not installed).
///
/// nlohmann's `get<int64_t>()` of a number stored as a double casts it without a check: undefined
/// behaviour for 2e59 (fuzz_coco found it, fuzz/regressions/coco/). These take what the JSON holds
/// and throw nlohmann's own `type_error` (a `json::exception`, so the callers' existing handlers add
/// the file and the field) naming `what` and the value when it does not fit.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace smplcap::io::detail {

/// `v` as an int64: a JSON integer in int64's range, or a float with an integral value inside it
/// (`3.0`, as some writers spell integers). Else type_error "<what> must be an integer, got <v>".
inline int64_t json_integer(const nlohmann::json& v, const std::string& what) {
  if (v.is_number_unsigned()) {
    if (v.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) return v.get<int64_t>();
  } else if (v.is_number_integer()) {
    return v.get<int64_t>();
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    // 2^63 is exactly representable; every double below it in magnitude fits an int64.
    if (std::isfinite(d) && std::floor(d) == d && std::fabs(d) < 9223372036854775808.0) return static_cast<int64_t>(d);
  }
  throw nlohmann::json::type_error::create(302, what + " must be an integer, got " + v.dump(), &v);
}

/// json_integer() within [lo, hi]; else type_error "<what> must be an integer in [lo, hi], got <v>".
inline int64_t json_integer(const nlohmann::json& v, const std::string& what, int64_t lo, int64_t hi) {
  const auto range = " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  int64_t x = 0;
  try {
    x = json_integer(v, what);
  } catch (const nlohmann::json::type_error&) {
    throw nlohmann::json::type_error::create(302, what + " must be an integer" + range + ", got " + v.dump(), &v);
  }
  if (x < lo || x > hi)
    throw nlohmann::json::type_error::create(302, what + " must be an integer" + range + ", got " + v.dump(), &v);
  return x;
}

/// `v` as a double: any JSON number (JSON itself has no NaN or infinity). Else type_error.
inline double json_number(const nlohmann::json& v, const std::string& what) {
  if (v.is_number()) return v.get<double>();
  throw nlohmann::json::type_error::create(302, what + " must be a number, got " + v.dump(), &v);
}

/// `v` as a float: a JSON number inside float's finite range. Else type_error.
inline float json_float(const nlohmann::json& v, const std::string& what) {
  if (v.is_number()) {
    const double d = v.get<double>();
    if (std::fabs(d) <= static_cast<double>(std::numeric_limits<float>::max())) return static_cast<float>(d);
  }
  throw nlohmann::json::type_error::create(302, what + " must be a number within float range, got " + v.dump(), &v);
}

}  // namespace smplcap::io::detail
