// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/types.h>

#include <filesystem>
#include <fstream>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/zip.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::io;

namespace {

std::string npy_header(const std::string& descr, bool fortran, const std::string& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                     ", 'shape': " + shape + ", }";
  while ((10 + dict.size() + 1) % 64) dict += ' ';
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(dict.size() & 0xFF);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

}  // namespace

TEST(Npy, RoundTripEveryDtype) {
  for (auto dt : {at::kBool, at::kByte, at::kChar, at::kShort, at::kInt, at::kLong, at::kHalf, at::kFloat,
                  at::kDouble}) {
    at::Tensor t = (torch::arange(24) - 7).reshape({2, 3, 4}).to(dt);
    NpyArray a = parse_npy(format_npy(t), "mem");
    ASSERT_FALSE(a.is_string());
    EXPECT_EQ(a.tensor.scalar_type(), dt);
    EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3, 4}));
    EXPECT_TRUE(torch::equal(a.tensor, t)) << dt;
  }
  // 0-d and empty arrays.
  NpyArray s = parse_npy(format_npy(torch::scalar_tensor(3.5, at::kDouble)), "mem");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_DOUBLE_EQ(s.tensor.item<double>(), 3.5);
  NpyArray e = parse_npy(format_npy(torch::zeros({0, 3})), "mem");
  EXPECT_EQ(e.shape, (std::vector<int64_t>{0, 3}));
  // Non-contiguous input is written in C order.
  at::Tensor nc = torch::arange(6, at::kFloat).reshape({2, 3}).t();
  EXPECT_TRUE(torch::equal(parse_npy(format_npy(nc), "mem").tensor, nc.contiguous()));
}

TEST(Npy, HeaderIsAlignedTo64) {
  std::string b = format_npy(torch::ones({3}));
  size_t hlen = static_cast<uint8_t>(b[8]) | static_cast<uint8_t>(b[9]) << 8;
  EXPECT_EQ((10 + hlen) % 64, 0u);
  EXPECT_NE(b.find("'shape': (3,)"), std::string::npos);
}

TEST(Npy, UnsignedWidened) {
  std::string raw(8, '\0');
  const uint32_t v[2] = {4294967295u, 7u};
  std::memcpy(raw.data(), v, 8);
  NpyArray a = parse_npy(npy_header("<u4", false, "(2,)") + raw, "mem");
  EXPECT_EQ(a.tensor.scalar_type(), at::kLong);
  EXPECT_EQ(a.tensor[0].item<int64_t>(), 4294967295LL);
  EXPECT_EQ(a.tensor[1].item<int64_t>(), 7);
  const uint16_t w[2] = {65535, 1};
  std::string raw2(4, '\0');
  std::memcpy(raw2.data(), w, 4);
  NpyArray b = parse_npy(npy_header("<u2", false, "(2,)") + raw2, "mem");
  EXPECT_EQ(b.tensor.scalar_type(), at::kInt);
  EXPECT_EQ(b.tensor[0].item<int64_t>(), 65535);
}

TEST(Npy, BigEndianAndFortran) {
  std::string raw;
  for (int i = 0; i < 3; ++i) {
    double d = i + 0.5;
    uint64_t bits;
    std::memcpy(&bits, &d, 8);
    for (int k = 7; k >= 0; --k) raw += static_cast<char>((bits >> (8 * k)) & 0xFF);
  }
  NpyArray a = parse_npy(npy_header(">f8", false, "(3,)") + raw, "mem");
  EXPECT_TRUE(torch::allclose(a.tensor, torch::tensor({0.5, 1.5, 2.5}, at::kDouble)));

  // Fortran order: file holds the transpose's C order.
  at::Tensor c = torch::arange(6, at::kInt).reshape({2, 3});
  at::Tensor f = c.t().contiguous();
  std::string fraw(static_cast<const char*>(f.data_ptr()), 24);
  NpyArray b = parse_npy(npy_header("<i4", true, "(2, 3)") + fraw, "mem");
  EXPECT_TRUE(torch::equal(b.tensor, c));
  EXPECT_TRUE(b.tensor.is_contiguous());
}

TEST(Npy, Strings) {
  std::vector<std::string> s{"a", "héllo", "", "xyz"};
  NpyArray a = parse_npy(format_npy_strings(s, {2, 2}), "mem");
  ASSERT_TRUE(a.is_string());
  EXPECT_EQ(a.descr, "<U5");
  EXPECT_EQ(a.strings, s);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 2}));
  NpyArray b = parse_npy(npy_header("|S3", false, "(2,)") + std::string("ab\0xyz", 6), "mem");
  EXPECT_EQ(b.strings, (std::vector<std::string>{"ab", "xyz"}));
  EXPECT_THROW(format_npy_strings(s, {3}), ConfigError);
}

TEST(Npy, ObjectArraysRefused) {
  try {
    parse_npy(npy_header("|O", false, "(2,)") + std::string(16, '\0'), "f.npz: key 'x'");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("f.npz: key 'x'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("object arrays"), std::string::npos);
  }
}

TEST(Npy, MalformedHeadersAreFormatErrors) {
  EXPECT_THROW(parse_npy("", "m"), FormatError);
  EXPECT_THROW(parse_npy("hello world, not npy", "m"), FormatError);
  EXPECT_THROW(parse_npy(npy_header("<f9", false, "(1,)") + std::string(9, '\0'), "m"), FormatError);
  EXPECT_THROW(parse_npy(npy_header("<f8", false, "(-1,)"), "m"), FormatError);
  EXPECT_THROW(parse_npy(npy_header("<f8", false, "(99999999999, 99999999999)"), "m"), FormatError);
  EXPECT_THROW(parse_npy(npy_header("<f8", false, "[1]") + std::string(8, '\0'), "m"), FormatError);
}

TEST(Npy, TruncatedAtEveryCutPoint) {
  std::string full = format_npy(torch::arange(10, at::kDouble));
  for (size_t cut = 0; cut < full.size(); ++cut) {
    EXPECT_THROW(parse_npy(full.substr(0, cut), "cut.npy"), FormatError) << cut;
  }
  std::string s = format_npy_strings({"abc", "de"}, {2});
  for (size_t cut = 0; cut < s.size(); ++cut) EXPECT_THROW(parse_npy(s.substr(0, cut), "cut.npy"), FormatError);
}

TEST(Npz, RoundTripStoredAndCompressed) {
  std::string dir = smplcap::testing::temp_dir("npz_rt");
  std::map<std::string, NpyArray> m;
  m["a"].tensor = torch::randn({3, 4}, at::kDouble);
  m["b"].tensor = torch::arange(5, at::kLong);
  m["names"].strings = {"x", "yy"};
  m["names"].shape = {2};
  for (bool compress : {false, true}) {
    std::string p = dir + (compress ? "/c.npz" : "/s.npz");
    write_npz(p, m, compress);
    auto r = read_npz(p);
    ASSERT_EQ(r.size(), 3u);
    EXPECT_TRUE(torch::equal(r["a"].tensor, m["a"].tensor));
    EXPECT_TRUE(torch::equal(r["b"].tensor, m["b"].tensor));
    EXPECT_EQ(r["names"].strings, m["names"].strings);
    ZipReader z(p);
    EXPECT_TRUE(z.has("a.npy"));
    EXPECT_FALSE(z.has("a"));
  }
  // Only the final file remains (atomic write leaves no temporaries).
  size_t n = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file();
  EXPECT_EQ(n, 2u);
  write_npz(dir + "/empty.npz", std::map<std::string, at::Tensor>{});
  EXPECT_TRUE(read_npz(dir + "/empty.npz").empty());
}

TEST(Npz, RealSmplMeanParams) {
  SMPLCAP_REQUIRE_SAMPLE("smpl_mean/smpl_mean_params.npz");
  std::string p = smplcap::testing::shared_data("smpl_mean/smpl_mean_params.npz");
  auto m = read_npz(p);
  ASSERT_TRUE(m.count("pose") && m.count("shape") && m.count("cam"));
  EXPECT_EQ(m["pose"].shape, (std::vector<int64_t>{144}));
  EXPECT_EQ(m["pose"].tensor.scalar_type(), at::kFloat);
  EXPECT_EQ(m["shape"].shape, (std::vector<int64_t>{10}));
  EXPECT_NEAR(m["cam"].tensor[0].item<float>(), 0.9f, 1e-6);
}

TEST(Npz, RealH36m) {
  SMPLCAP_REQUIRE_SAMPLE("h36m/test_h36m.npz");
  std::string p = smplcap::testing::shared_data("h36m/test_h36m.npz");
  auto m = read_npz(p);
  EXPECT_EQ(m["part"].shape, (std::vector<int64_t>{4, 24, 3}));
  EXPECT_EQ(m["pose"].tensor.sizes(), (std::vector<int64_t>{4, 72}));
  ASSERT_TRUE(m["imgname"].is_string());
  EXPECT_EQ(m["imgname"].strings.size(), 4u);
  EXPECT_NE(m["imgname"].strings[0].find(".jpg"), std::string::npos);
  EXPECT_EQ(m["imgname"].descr, "<U67");
}

TEST(Npz, BadInput) {
  std::string dir = smplcap::testing::temp_dir("npz_bad");
  EXPECT_THROW(read_npz(dir + "/missing.npz"), IoError);
  write_file_atomically(dir + "/text.npz", "this is not a zip file at all");
  try {
    read_npz(dir + "/text.npz");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("text.npz"), std::string::npos);
  }
  // A zip whose entry is not npy: the error names the key.
  write_zip(dir + "/junk.npz", {{"pose.npy", "garbage"}});
  try {
    read_npz(dir + "/junk.npz");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'pose'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ZipReader(dir + "/junk.npz").read("nope"), FormatError);
}

TEST(Npz, TruncatedAndCorruptedArchives) {
  std::string dir = smplcap::testing::temp_dir("npz_trunc");
  std::map<std::string, at::Tensor> m{{"a", torch::randn({16})}, {"b", torch::arange(9)}};
  for (bool compress : {false, true}) {
    std::string p = dir + "/full.npz";
    write_npz(p, m, compress);
    std::string full = read_file(p);
    for (size_t cut = 0; cut < full.size(); cut += 7) {
      write_file_atomically(dir + "/cut.npz", full.substr(0, cut));
      EXPECT_THROW(read_npz(dir + "/cut.npz"), FormatError) << cut;
    }
    // Flip bytes anywhere: either a FormatError (CRC, zip structure or npy header checks) or,
    // where the byte does not matter (a time stamp, header padding), exactly the original arrays.
    // Never another exception, never different numbers.
    int refused = 0, same = 0;
    for (size_t pos = 0; pos < full.size(); pos += 11) {
      std::string bad = full;
      bad[pos] = static_cast<char>(bad[pos] ^ 0x5A);
      write_file_atomically(dir + "/flip.npz", bad);
      try {
        auto back = read_npz(dir + "/flip.npz");
        ASSERT_EQ(back.size(), m.size()) << "flip at " << pos;
        for (const auto& [k, v] : m) {
          ASSERT_TRUE(back.count(k)) << "flip at " << pos << " lost " << k;
          EXPECT_TRUE(torch::equal(back.at(k).tensor, v)) << "flip at " << pos << " changed " << k << " silently";
        }
        ++same;
      } catch (const FormatError&) {
        ++refused;
      }
    }
    EXPECT_GT(refused, 0) << "no flipped byte was caught (compress=" << compress << ")";
    EXPECT_EQ(refused + same, static_cast<int>((full.size() + 10) / 11));
  }
}
