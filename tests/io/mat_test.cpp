// SPDX-License-Identifier: BSD-3-Clause
// io/mat.h: the MATLAB layout (column-major dims, reversed in the tensor), navigation of missing
// parts, errors. The dataset readers on top are checked against scipy.io.loadmat in pytest
// (python/tests/test_data.py) on the real LSP-extended file.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <filesystem>
#include <fstream>

#include "smplcap/core/error.h"
#include "smplcap/io/mat.h"
#include "test_util.h"

using namespace smplcap;

TEST(Mat, ArrayRoundTripKeepsMatlabLayout) {
  const std::string p = smplcap::testing::temp_dir("mat_roundtrip") + "/a.mat";
  // t[i2][i1][i0] = 100 i2 + 10 i1 + i0 is written as the MATLAB array M(i0+1, i1+1, i2+1) of size 4x3x2.
  auto t = torch::empty({2, 3, 4}, torch::kDouble);
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 4; ++c) t[a][b][c] = 100 * a + 10 * b + c;
  io::write_mat_array(p, "joints", t);
  EXPECT_EQ(io::mat_variable_names(p), (std::vector<std::string>{"joints"}));
  const io::MatVariable v = io::read_mat_variable(p, "joints");
  const io::MatValue m = v.value();
  ASSERT_TRUE(m.valid() && m.is_numeric());
  EXPECT_FALSE(m.is_struct() || m.is_cell() || m.is_char());
  EXPECT_EQ(m.dims(), (std::vector<int64_t>{4, 3, 2}));
  EXPECT_EQ(m.numel(), 24);
  EXPECT_TRUE(torch::equal(m.array(), t));
  EXPECT_DOUBLE_EQ(m.scalar(), 0.0);  // M(1,1,1)
  // Navigating into parts a numeric array does not have gives null values, not errors.
  EXPECT_FALSE(m.field("x").valid());
  EXPECT_FALSE(m.cell(0).valid());
  EXPECT_TRUE(std::isnan(m.field("x").scalar()));
  EXPECT_EQ(m.field("x").string(), "");
  EXPECT_EQ(m.field("x").numel(), 0);
  // A 1-D tensor is a column vector.
  io::write_mat_array(p, "v", torch::arange(5, torch::kDouble));
  EXPECT_EQ(io::read_mat_variable(p, "v").value().dims(), (std::vector<int64_t>{5, 1}));
}

TEST(Mat, ErrorsNameTheFileAndVariable) {
  const std::string dir = smplcap::testing::temp_dir("mat_errors");
  try {
    io::read_mat_variable(dir + "/none.mat", "joints");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("none.mat"), std::string::npos) << e.what();
  }
  const std::string p = dir + "/a.mat";
  io::write_mat_array(p, "joints", torch::zeros({2, 2}));
  try {
    io::read_mat_variable(p, "annot2");
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("no variable 'annot2' (the file holds 'joints')"), std::string::npos) << e.what();
  }
  try {
    io::MatValue().array();
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("numeric array"), std::string::npos) << e.what();
  }
  // Not a MAT file: a FormatError that says so (it was an IoError, "cannot open").
  const std::string bad = dir + "/bad.mat";
  { std::ofstream(bad) << "not a mat file"; }
  try {
    io::read_mat_variable(bad, "joints");
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mat: not a MAT file (expected a MATLAB 5 or 7.3 .mat; the file has 14 bytes)"),
              std::string::npos) << e.what();
  }
}

// libmatio reads a compressed variable whose zlib stream is cut short as zeros, without an error
// (docs/bad_input.md, LSP truncated): the variables' declared byte counts are checked against the
// file's size first.
TEST(Mat, TruncatedFileIsRefusedNotReadAsZeros) {
  const std::string dir = smplcap::testing::temp_dir("mat_truncated");
  const std::string p = dir + "/joints.mat";
  io::write_mat_array(p, "joints", torch::rand({4, 14, 3}, torch::kDouble) + 1);
  std::string bytes;
  {
    std::ifstream in(p, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 140u);
  // Every cut after the variable's 8-byte tag (byte 136) up to the last byte is refused.
  for (size_t cut : {size_t(136), size_t(137), size_t(200), bytes.size() / 2, bytes.size() - 1}) {
    const std::string c = dir + "/cut.mat";
    { std::ofstream(c, std::ios::binary) << bytes.substr(0, cut); }
    try {
      io::read_mat_variable(c, "joints");
      FAIL() << "no error for a cut at byte " << cut;
    } catch (const FormatError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("cut.mat: truncated MAT file: the compressed variable at byte 128 declares"), std::string::npos)
          << m;
      EXPECT_NE(m.find(std::to_string(cut) + " bytes in all"), std::string::npos) << m;
    }
  }
  // The whole file still reads.
  EXPECT_EQ(io::read_mat_variable(p, "joints").value().numel(), 4 * 14 * 3);
}
