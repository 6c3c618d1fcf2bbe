// SPDX-License-Identifier: BSD-3-Clause
// io/frames.h and io/video_writer.h: frames are RGB (checked against pictures OpenCV wrote from BGR
// matrices itself), the writer's videos read back with their colours, frame count and rate, and a
// writer that is not closed leaves nothing under the final name.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <array>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "smplcap/core/error.h"
#include "smplcap/io/frames.h"
#include "smplcap/io/video_writer.h"
#include "test_util.h"

using namespace smplcap;
namespace fs = std::filesystem;

namespace {
// Flat frames of these RGB colours (saturated, so lossy codecs keep them apart).
constexpr std::array<std::array<uint8_t, 3>, 4> kColors{{{230, 20, 20}, {20, 230, 20}, {20, 20, 230}, {230, 230, 20}}};

at::Tensor flat(const std::array<uint8_t, 3>& rgb, int64_t h, int64_t w) {
  return torch::tensor({rgb[0], rgb[1], rgb[2]}, torch::kUInt8).view({1, 1, 3}).expand({h, w, 3}).contiguous();
}
}  // namespace

TEST(FrameReader, ImageFoldersGiveRgb) {
  const std::string dir = smplcap::testing::temp_dir("frames_rgb");
  // Written by OpenCV itself from BGR matrices: pixel (2, 3) of frame k is B = 10k+1, G = 10k+2, R = 10k+3.
  for (int k = 0; k < 3; ++k) {
    cv::Mat bgr(6, 8, CV_8UC3, cv::Scalar(0, 0, 0));
    bgr.at<cv::Vec3b>(2, 3) = cv::Vec3b(uchar(10 * k + 1), uchar(10 * k + 2), uchar(10 * k + 3));
    ASSERT_TRUE(cv::imwrite(dir + "/f" + std::to_string(k) + ".png", bgr));
  }
  cv::Mat grey(6, 8, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(cv::imwrite(dir + "/f3.png", grey));
  io::FrameReader reader(dir);
  EXPECT_EQ(reader.count(), 4);
  at::Tensor f;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(reader.next(f));
    ASSERT_EQ(f.sizes(), (std::vector<int64_t>{6, 8, 3}));
    EXPECT_EQ(f[2][3][0].item<int>(), 10 * k + 3) << "red first";
    EXPECT_EQ(f[2][3][1].item<int>(), 10 * k + 2);
    EXPECT_EQ(f[2][3][2].item<int>(), 10 * k + 1);
  }
  ASSERT_TRUE(reader.next(f));  // grey → three equal channels
  EXPECT_TRUE(torch::equal(f, torch::full({6, 8, 3}, 77, torch::kUInt8)));
  EXPECT_FALSE(reader.next(f));
}

TEST(VideoWriter, RoundTripKeepsColoursCountAndRate) {
  const std::string dir = smplcap::testing::temp_dir("video_writer");
  const int64_t H = 48, W = 64, N = 8;
  io::VideoWriter video(dir + "/v.mp4", 25.0);
  for (int64_t k = 0; k < N; ++k) video.write(flat(kColors[static_cast<size_t>(k % 4)], H, W));
  EXPECT_EQ(video.frames(), N);
  const std::string written = video.close();
  EXPECT_TRUE(written == dir + "/v.mp4" || written == dir + "/v.avi") << written;
  EXPECT_TRUE(fs::is_regular_file(written));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().rfind(".tmp_", 0), std::string::npos) << e.path();
  io::FrameReader reader(written);
  EXPECT_NEAR(reader.fps(), 25.0, 0.01);
  at::Tensor f;
  int64_t n = 0;
  while (reader.next(f)) {
    ASSERT_EQ(f.sizes(), (std::vector<int64_t>{H, W, 3}));
    const at::Tensor mean = f.to(torch::kDouble).mean(std::vector<int64_t>{0, 1});
    const auto& c = kColors[static_cast<size_t>(n % 4)];
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(mean[ch].item<double>(), c[static_cast<size_t>(ch)], 16.0) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, N);
}

TEST(VideoWriter, UnclosedWriterLeavesNothingAndBadFramesAreRefused) {
  const std::string dir = smplcap::testing::temp_dir("video_writer_abort");
  {
    io::VideoWriter video(dir + "/v.mp4", 30.0);
    video.write(flat(kColors[0], 32, 32));
    EXPECT_THROW(video.write(flat(kColors[1], 32, 48)), ConfigError);  // another size
    EXPECT_THROW(video.write(torch::zeros({32, 32, 3}, torch::kFloat)), ConfigError);
    // Destroyed without close(), as by an exception in the caller.
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "a writer that was not closed left a file";
  EXPECT_THROW(io::VideoWriter(dir + "/x.mp4", 0.0), ConfigError);
  io::VideoWriter empty(dir + "/e.mp4", 30.0);
  EXPECT_THROW(empty.close(), IoError);
}
