// SPDX-License-Identifier: BSD-3-Clause
// io/image.h: RGB order checked against OpenCV's own decoder (BGR), lossless round trips, grey
// input, errors that name the file, and atomic writes.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "smplcap/core/error.h"
#include "io/image_cv.h"
#include "smplcap/io/image.h"
#include "test_util.h"

using namespace smplcap;

namespace {
at::Tensor pattern(int h, int w) {  // distinct R, G, B per pixel
  auto t = torch::empty({h, w, 3}, torch::kUInt8);
  auto a = t.accessor<uint8_t, 3>();
  for (int i = 0; i < h; ++i)
    for (int j = 0; j < w; ++j) a[i][j][0] = uint8_t(10 * i), a[i][j][1] = uint8_t(7 * j), a[i][j][2] = uint8_t(200 - i - j);
  return t;
}
}  // namespace

TEST(Image, RgbRoundTripAndOpenCvSeesBgr) {
  const std::string dir = smplcap::testing::temp_dir("image_rgb");
  const auto img = pattern(9, 13);
  for (const char* ext : {".png", ".bmp", ".tif"}) {  // lossless formats
    const std::string p = dir + "/a" + ext;
    io::write_image(p, img);
    EXPECT_TRUE(torch::equal(io::read_image(p), img)) << ext;
    // An independent decoder: OpenCV's imread gives BGR, so channel 0 there is our channel 2.
    cv::Mat bgr = cv::imread(p, cv::IMREAD_COLOR);
    ASSERT_FALSE(bgr.empty());
    EXPECT_EQ(bgr.at<cv::Vec3b>(4, 5)[0], img[4][5][2].item<uint8_t>()) << ext;
    EXPECT_EQ(bgr.at<cv::Vec3b>(4, 5)[2], img[4][5][0].item<uint8_t>()) << ext;
  }
  // Grey writes one channel; reading gives it three times.
  const auto grey = img.select(2, 1).contiguous();
  io::write_image(dir + "/g.png", grey);
  const auto back = io::read_image(dir + "/g.png");
  EXPECT_EQ(back.sizes(), (std::vector<int64_t>{9, 13, 3}));
  for (int c = 0; c < 3; ++c) EXPECT_TRUE(torch::equal(back.select(2, c), grey)) << c;
  // A non-contiguous view is written as its values.
  io::write_image(dir + "/t.png", img.transpose(0, 1));
  EXPECT_TRUE(torch::equal(io::read_image(dir + "/t.png"), img.transpose(0, 1).contiguous()));
}

TEST(Image, JpegQualityIsOpenCvsQualityParameter) {
  // Independent expectation: OpenCV's own encoder at the same quality gives the same bytes.
  const std::string dir = smplcap::testing::temp_dir("image_jpeg_quality");
  auto img = torch::randint(0, 256, {32, 48, 3}, torch::kUInt8);
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(32, 48, CV_8UC3, img.data_ptr<uint8_t>()), bgr, cv::COLOR_RGB2BGR);
  auto file = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  for (int q : {20, 90}) {
    const std::string p = dir + "/q" + std::to_string(q) + ".jpg";
    io::write_image(p, img, q);
    std::vector<uchar> want;
    ASSERT_TRUE(cv::imencode(".jpg", bgr, want, {cv::IMWRITE_JPEG_QUALITY, q}));
    EXPECT_EQ(file(p), std::string(want.begin(), want.end())) << q;
  }
  EXPECT_LT(file(dir + "/q20.jpg").size(), file(dir + "/q90.jpg").size());
  EXPECT_THROW(io::write_image(dir + "/bad.jpg", img, 101), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.jpg"));
}

TEST(Image, ErrorsNameTheFileAndLeaveNothingHalfWritten) {
  const std::string dir = smplcap::testing::temp_dir("image_errors");
  auto expect_msg = [](auto&& fn, const std::string& part) {
    try {
      fn();
      ADD_FAILURE() << "no error, expected one mentioning " << part;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect_msg([&] { io::read_image(dir + "/none.png"); }, "none.png");
  { std::ofstream(dir + "/junk.png") << "not a png"; }
  EXPECT_THROW(io::read_image(dir + "/junk.png"), IoError);
  expect_msg([&] { io::write_image(dir + "/a.gif", pattern(2, 2)); }, "unknown image extension");
  expect_msg([&] { io::write_image(dir + "/a.png", torch::zeros({2, 2, 3})); }, "uint8");
  expect_msg([&] { io::write_image(dir + "/a.png", torch::zeros({2, 2, 4}, torch::kUInt8)); }, "[H, W, 3]");
  EXPECT_FALSE(std::filesystem::exists(dir + "/a.png"));
  // A failed write leaves the previous file as it was.
  io::write_image(dir + "/keep.png", pattern(3, 3));
  EXPECT_THROW(io::write_image(dir + "/keep.png", torch::zeros({3, 3})), ConfigError);
  EXPECT_TRUE(torch::equal(io::read_image(dir + "/keep.png"), pattern(3, 3)));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "leftover " << e.path();
}

TEST(Image, TruncatedJpegIsRefusedNotHalfDecoded) {
  // GAP-10 of docs/bad_input.md: libjpeg decodes a cut-off JPEG with a warning and grey rows below
  // the cut; read_image (and so io::FrameReader's image folders and the dataset loaders) refuses it.
  const std::string dir = smplcap::testing::temp_dir("image_truncated");
  const at::Tensor img = torch::randint(0, 255, {64, 80, 3}, torch::kUInt8);
  const std::string full = dir + "/full.jpg";
  io::write_image(full, img);
  std::string bytes;
  {
    std::ifstream in(full, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_TRUE(io::detail::jpeg_is_complete(bytes));
  EXPECT_EQ(io::read_image(full).sizes(), img.sizes());
  // Cut at 60 %: OpenCV itself still decodes it (the half picture this check is for).
  const std::string cut = dir + "/cut.jpg";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 6 / 10);
  EXPECT_FALSE(cv::imread(cut, cv::IMREAD_COLOR).empty()) << "OpenCV no longer decodes cut JPEGs: the check is moot";
  try {
    io::read_image(cut);
    ADD_FAILURE() << "a truncated JPEG was read";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(cut + ": truncated JPEG"), std::string::npos) << e.what();
  }
  // Bytes after the end-of-image marker (camera trailers) are fine; so is every other format.
  const std::string trailer = dir + "/trailer.jpg";
  std::ofstream(trailer, std::ios::binary) << bytes << std::string("TRAILER\xFF\xD8 of a camera", 21);
  EXPECT_EQ(io::read_image(trailer).sizes(), img.sizes());
  EXPECT_TRUE(io::detail::jpeg_is_complete(std::string("\x89PNG\r\n\x1a\n", 8)));
  EXPECT_FALSE(io::detail::jpeg_is_complete(std::string("\xFF\xD8\xFF\xE0", 4)));  // no scan at all
}
