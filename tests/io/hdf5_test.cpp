// SPDX-License-Identifier: BSD-3-Clause
#include <gtest/gtest.h>
#include <torch/types.h>

#include <filesystem>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/hdf5.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::io;

TEST(Hdf5, ReadsMpiiValid) {
  SMPLCAP_REQUIRE_SAMPLE("mpii/valid.h5");
  std::string p = smplcap::testing::shared_data("mpii/valid.h5");
  H5File f(p);
  EXPECT_TRUE(f.has("imgname"));
  EXPECT_TRUE(f.is_string("imgname"));
  auto names = f.read_strings("imgname");
  ASSERT_EQ(names.size(), 2958u);
  EXPECT_EQ(names[0], "005808361.jpg");
  at::Tensor c = f.read("center");
  EXPECT_EQ(c.sizes(), (std::vector<int64_t>{2958, 2}));
  EXPECT_EQ(c.scalar_type(), at::kDouble);
  EXPECT_DOUBLE_EQ(c[0][0].item<double>(), 966.0);
  EXPECT_NEAR(c[0][1].item<double>(), 410.7773184, 1e-6);
  EXPECT_NEAR(f.read("scale")[0].item<double>(), 5.898109866728492, 1e-9);
  EXPECT_EQ(f.shape("part"), (std::vector<int64_t>{2958, 16, 2}));
  auto keys = f.keys();
  EXPECT_NE(std::find(keys.begin(), keys.end(), "visible"), keys.end());
  EXPECT_EQ(std::get<std::string>(f.read_attribute("/", "name")), "mpii");
  std::string msg;
  try {
    f.read("nope");
  } catch (const FormatError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("valid.h5"), std::string::npos);
  EXPECT_NE(msg.find("'/nope'"), std::string::npos);
  EXPECT_THROW(f.read("imgname"), FormatError);
  EXPECT_THROW(f.read_strings("center"), FormatError);
}

TEST(Hdf5, RoundTripDtypesGroupsStringsAttributes) {
  std::string dir = smplcap::testing::temp_dir("h5_rt");
  std::string p = dir + "/out.h5";
  std::vector<at::Tensor> ts;
  for (auto dt : {at::kByte, at::kChar, at::kShort, at::kInt, at::kLong, at::kFloat, at::kDouble})
    ts.push_back((torch::arange(24) - 3).reshape({2, 3, 4}).to(dt));
  H5File::create_atomic(p, [&](H5File& f) {
    for (size_t i = 0; i < ts.size(); ++i) f.write("g/sub/t" + std::to_string(i), ts[i], i % 2 ? 4 : 0);
    f.write("scalar", torch::scalar_tensor(2.5, at::kDouble));
    f.write("empty", torch::zeros({0, 3}));
    f.write("flag", torch::tensor({true, false}));
    f.write_strings("names", {"a", "héllo", ""});
    f.write_attribute("/", "version", int64_t(3));
    f.write_attribute("/", "fps", 29.97);
    f.write_attribute("g", "desc", std::string("group"));
    f.write_attribute("scalar", "v", std::vector<double>{1, 2});
    f.write("scalar", torch::scalar_tensor(3.5, at::kDouble));  // replace
  });
  H5File f(p);
  for (size_t i = 0; i < ts.size(); ++i) {
    at::Tensor r = f.read("g/sub/t" + std::to_string(i));
    EXPECT_EQ(r.scalar_type(), ts[i].scalar_type());
    EXPECT_TRUE(torch::equal(r, ts[i])) << i;
  }
  EXPECT_TRUE(f.is_group("g"));
  EXPECT_FALSE(f.is_group("g/sub/t0"));
  EXPECT_FALSE(f.has("g/nothing/x"));
  EXPECT_EQ(f.keys("g/sub").size(), ts.size());
  EXPECT_DOUBLE_EQ(f.read("scalar").item<double>(), 3.5);
  EXPECT_EQ(f.read("empty").sizes(), (std::vector<int64_t>{0, 3}));
  EXPECT_EQ(f.read("flag").scalar_type(), at::kByte);
  EXPECT_EQ(f.read_strings("names"), (std::vector<std::string>{"a", "héllo", ""}));
  EXPECT_EQ(std::get<int64_t>(f.read_attribute("/", "version")), 3);
  EXPECT_DOUBLE_EQ(std::get<double>(f.read_attribute("/", "fps")), 29.97);
  EXPECT_EQ(std::get<std::string>(f.read_attribute("g", "desc")), "group");
  EXPECT_FALSE(f.has_attribute("scalar", "v"));  // dataset replaced: attribute gone
  EXPECT_THROW(f.read_attribute("/", "none"), FormatError);
}

TEST(Hdf5, ErrorsAndAtomicity) {
  std::string dir = smplcap::testing::temp_dir("h5_err");
  EXPECT_THROW(H5File(dir + "/missing.h5"), IoError);
  write_file_atomically(dir + "/text.h5", "not hdf5");
  EXPECT_THROW(H5File(dir + "/text.h5"), FormatError);
  // A failing fill leaves nothing behind.
  EXPECT_THROW(H5File::create_atomic(dir + "/half.h5",
                                     [](H5File& f) {
                                       f.write("a", torch::ones({3}));
                                       throw ConfigError("stop");
                                     }),
               ConfigError);
  EXPECT_FALSE(std::filesystem::exists(dir + "/half.h5"));
  size_t n = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) n += 1 + 0 * e.is_regular_file();
  EXPECT_EQ(n, 1u);
  // Truncated HDF5 files: FormatError/IoError, never a crash.
  std::string p = dir + "/full.h5";
  H5File::create_atomic(p, [](H5File& f) { f.write("x", torch::randn({100, 10})); });
  std::string full = read_file(p);
  for (size_t cut = 0; cut < full.size(); cut += full.size() / 37 + 1) {
    write_file_atomically(dir + "/cut.h5", full.substr(0, cut));
    try {
      H5File f(dir + "/cut.h5");
      f.read("x");
      ADD_FAILURE() << "cut " << cut << " read fine";
    } catch (const smplcap::Error&) {
    }
  }
}

TEST(Hdf5, CharCodeNamesAndFixedLengthStrings) {
  // pose-hg-train's converter stores image names as [N, L] float arrays of character codes.
  const std::string p = smplcap::testing::temp_dir("hdf5_codes") + "/a.h5";
  const std::string a = "im01.jpg", b = "x.png";
  auto codes = torch::zeros({2, 10}, torch::kDouble);
  for (size_t i = 0; i < a.size(); ++i) codes[0][int64_t(i)] = double(a[i]);
  for (size_t i = 0; i < b.size(); ++i) codes[1][int64_t(i)] = double(b[i]);
  H5File::create_atomic(p, [&](H5File& f) {
    f.write("imgname", codes);
    f.write_strings("fixed", {"ab", "abcdef"}, {}, 13);
    f.write("center", torch::tensor({966.0, 410.5}, torch::kDouble));
  });
  H5File f(p);
  EXPECT_EQ(f.read_strings("imgname"), (std::vector<std::string>{a, b}));
  EXPECT_TRUE(f.is_string("fixed"));
  EXPECT_EQ(f.read_strings("fixed"), (std::vector<std::string>{"ab", "abcdef"}));
  EXPECT_THROW(f.read_strings("center"), FormatError);  // numbers that are not character codes
}
