// SPDX-License-Identifier: BSD-3-Clause
// io/json_number.h: JSON numbers are taken only when they fit the target type, against the ranges
// of int64 and float written out by hand (nlohmann's get<>() would cast 2e59 or 1e300 silently).
#include "io/json_number.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>

using nlohmann::json;
using smplcap::io::detail::json_float;
using smplcap::io::detail::json_integer;
using smplcap::io::detail::json_number;

namespace {
// The type_error's message for `text` parsed as JSON, or "" when json_integer takes it.
std::string integer_error(const std::string& text) {
  try {
    json_integer(json::parse(text), "id");
  } catch (const json::type_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(JsonNumber, IntegersInsideInt64) {
  EXPECT_EQ(json_integer(json::parse("7"), "id"), 7);
  EXPECT_EQ(json_integer(json::parse("-9223372036854775808"), "id"), std::numeric_limits<int64_t>::min());
  EXPECT_EQ(json_integer(json::parse("9223372036854775807"), "id"), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(json_integer(json::parse("3.0"), "id"), 3);        // integral floats, as some writers spell ids
  EXPECT_EQ(json_integer(json::parse("-1e18"), "id"), -1000000000000000000);
  // 2^63 - 1024 is the largest double below 2^63.
  EXPECT_EQ(json_integer(json::parse("9223372036854774784.0"), "id"), 9223372036854774784);
}

TEST(JsonNumber, IntegersOutsideInt64OrNotIntegralAreTypeErrors) {
  for (const char* text : {"9223372036854775808", "18446744073709551615", "9.3e18", "2e59", "-1e300", "1e300", "2.5",
                           "\"7\"", "null", "[1]", "true"}) {
    const std::string e = integer_error(text);
    EXPECT_NE(e.find("id must be an integer, got "), std::string::npos) << text << ": " << e;
  }
  // A number that parses as a double out of range (a 59-digit integer) is refused, not cast.
  EXPECT_NE(integer_error(std::string(59, '9')).find("must be an integer"), std::string::npos);
}

TEST(JsonNumber, IntegerRange) {
  EXPECT_EQ(json_integer(json::parse("5"), "n", 1, 5), 5);
  for (const char* text : {"0", "6", "2e59", "1.5"}) {
    try {
      json_integer(json::parse(text), "n", 1, 5);
      ADD_FAILURE() << text;
    } catch (const json::type_error& e) {
      EXPECT_NE(std::string(e.what()).find("n must be an integer in [1, 5], got "), std::string::npos) << e.what();
    }
  }
}

TEST(JsonNumber, FloatsInsideFloatRange) {
  EXPECT_EQ(json_float(json::parse("1.5"), "x"), 1.5f);
  EXPECT_EQ(json_float(json::parse("-3"), "x"), -3.f);
  EXPECT_EQ(json_float(json::parse("3.4028234663852886e38"), "x"), std::numeric_limits<float>::max());
  for (const char* text : {"1e39", "-1e300", "\"1\"", "null"}) {
    EXPECT_THROW(json_float(json::parse(text), "x"), json::type_error) << text;
  }
  EXPECT_EQ(json_number(json::parse("1e300"), "x"), 1e300);
  EXPECT_EQ(json_number(json::parse("18446744073709551615"), "x"), 18446744073709551615.0);
  EXPECT_THROW(json_number(json::parse("\"1e3\""), "x"), json::type_error);
}
