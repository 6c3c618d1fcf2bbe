// SPDX-License-Identifier: BSD-3-Clause
// BVH: the three real files in tests/samples/bvh, round trips, forward kinematics
// (body/bvh_kinematics.h) against closed-form positions, and the errors of malformed files.
#include "smplcap/io/bvh.h"

#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>
#include <filesystem>

#include "smplcap/body/bvh_kinematics.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/core/fs.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::io;
using smplcap::body::bvh_end_site_positions;
using smplcap::body::bvh_global_positions;
using smplcap::body::bvh_global_transforms;

namespace {

std::string bvh_file(const std::string& name) { return smplcap::testing::shared_data("bvh/" + name); }

void expect_same(const Bvh& a, const Bvh& b) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (size_t j = 0; j < a.joints.size(); ++j) {
    EXPECT_EQ(a.joints[j].name, b.joints[j].name);
    EXPECT_EQ(a.joints[j].parent, b.joints[j].parent);
    EXPECT_EQ(a.joints[j].offset, b.joints[j].offset) << a.joints[j].name;
    EXPECT_EQ(a.joints[j].channels, b.joints[j].channels);
  }
  ASSERT_EQ(a.end_sites.size(), b.end_sites.size());
  for (size_t e = 0; e < a.end_sites.size(); ++e) {
    EXPECT_EQ(a.end_sites[e].parent, b.end_sites[e].parent);
    EXPECT_EQ(a.end_sites[e].offset, b.end_sites[e].offset);
  }
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_EQ(a.frame_time, b.frame_time);
  EXPECT_TRUE(torch::equal(a.motion, b.motion));
}

// A hand-built chain: root at OFFSET (1, 2, 3) with 6 channels, a child at (0, L, 0) rotating about
// z, and an End Site (L2, 0, 0) on the child.
Bvh chain(double L, double L2, const std::vector<double>& frame) {
  Bvh b;
  BvhJoint root;
  root.name = "Root";
  root.offset = {1, 2, 3};
  root.channels = {"Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"};
  BvhJoint child;
  child.name = "Child";
  child.parent = 0;
  child.offset = {0, L, 0};
  child.channels = {"Zrotation"};
  b.joints = {root, child};
  b.end_sites = {BvhEndSite{1, {L2, 0, 0}}};
  b.num_frames = 1;
  b.frame_time = 0.1;
  b.motion = torch::tensor(frame, torch::kDouble).view({1, 7});
  return b;
}

// Message of the FormatError that parsing `text` throws ("" when none is thrown).
std::string parse_error(const std::string& text) {
  try {
    parse_bvh(text, "bad.bvh");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

const char* kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Spine\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 5 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.04\n"
    "0 0 0 0 0 0 0 0 0\n"
    "1 2 3 0 0 0 0 0 90\n";

}  // namespace

// Counts taken from the files themselves, independently of this reader:
//   grep -cE '^\s*(ROOT|JOINT)' f; grep -c 'End Site' f; grep Frames f; grep 'Frame Time' f;
//   awk '/Frame Time/{f=1;next} f{print NF}' f | sort | uniq -c   (values per frame line)
// bvh_test2.bvh: 23 joints, 5 End Sites, 61 frames x 72, 0.008333 s, CRLF, root YXZ;
// bvh_test3.bvh: 60 joints, 13 End Sites, 100 frames x 183, 0.008333 s, CRLF + tabs, XYZ (+ YXZ,
//   YZX, ZYX joints); cmu_12_01_walk.bvh: 31 joints, 7 End Sites, 524 frames x 96, .0083333 s,
//   CRLF and LF mixed, ZYX.
TEST(Bvh, RealFilesHaveTheirJointAndFrameCounts) {
  struct Expect {
    const char* file;
    size_t joints, end_sites;
    int64_t frames, channels;
    double frame_time;
  };
  for (const Expect& x :
       {Expect{"bvh_test2.bvh", 23, 5, 61, 72, 0.008333}, Expect{"bvh_test3.bvh", 60, 13, 100, 183, 0.008333},
        Expect{"cmu_12_01_walk.bvh", 31, 7, 524, 96, 0.0083333}}) {
    Bvh b = read_bvh(bvh_file(x.file));
    EXPECT_EQ(b.joints.size(), x.joints) << x.file;
    EXPECT_EQ(b.end_sites.size(), x.end_sites) << x.file;
    EXPECT_EQ(b.num_frames, x.frames) << x.file;
    EXPECT_EQ(b.num_channels(), x.channels) << x.file;
    EXPECT_EQ(b.motion.sizes(), (std::vector<int64_t>{x.frames, x.channels})) << x.file;
    EXPECT_DOUBLE_EQ(b.frame_time, x.frame_time) << x.file;
    EXPECT_EQ(b.joints[0].name, "Hips");
    EXPECT_EQ(b.joints[0].parent, -1);
  }
  // Values as the text has them (sed -n 140p bvh_test2.bvh: first frame line).
  Bvh t2 = read_bvh(bvh_file("bvh_test2.bvh"));
  EXPECT_EQ(t2.joints[0].channels,
            (std::vector<std::string>{"Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation"}));
  EXPECT_DOUBLE_EQ(t2.motion[0][0].item<double>(), 148.829378);
  EXPECT_DOUBLE_EQ(t2.motion[0][3].item<double>(), 160.138372);
  EXPECT_DOUBLE_EQ(t2.motion[2][1].item<double>(), 95.539532);
  // CMU (lines 84-90): Head OFFSET 0.06033 1.80858 -0.32888, ZYX, End Site 0.01403 1.85203 -0.12607.
  Bvh cmu = read_bvh(bvh_file("cmu_12_01_walk.bvh"));
  const int head = cmu.find_joint("Head");
  ASSERT_GE(head, 0);
  EXPECT_EQ(cmu.joints[static_cast<size_t>(cmu.joints[static_cast<size_t>(head)].parent)].name, "Neck1");
  EXPECT_EQ(cmu.joints[static_cast<size_t>(head)].offset, (std::array<double, 3>{0.06033, 1.80858, -0.32888}));
  EXPECT_EQ(cmu.joints[static_cast<size_t>(head)].channels,
            (std::vector<std::string>{"Zrotation", "Yrotation", "Xrotation"}));
  bool found = false;
  for (const auto& e : cmu.end_sites)
    if (e.parent == head) {
      found = true;
      EXPECT_EQ(e.offset, (std::array<double, 3>{0.01403, 1.85203, -0.12607}));
    }
  EXPECT_TRUE(found);
  // Names with the hierarchy the file declares (lines 2-22): Hips > LHipJoint > LeftUpLeg > LeftLeg.
  EXPECT_EQ(cmu.joints[1].name, "LHipJoint");
  EXPECT_EQ(cmu.joints[2].name, "LeftUpLeg");
  EXPECT_EQ(cmu.joints[2].parent, 1);
  EXPECT_EQ(cmu.joints[3].name, "LeftLeg");
  // Fingers file: the first JOINTs are Spine, Spine1 (tab-indented).
  Bvh t3 = read_bvh(bvh_file("bvh_test3.bvh"));
  EXPECT_EQ(t3.joints[1].name, "Spine");
  EXPECT_EQ(t3.joints[2].parent, 1);
}

TEST(Bvh, WriteReadRoundTripIsIdentical) {
  const std::string dir = smplcap::testing::temp_dir("bvh_rt");
  for (const char* f : {"bvh_test2.bvh", "bvh_test3.bvh", "cmu_12_01_walk.bvh"}) {
    Bvh a = read_bvh(bvh_file(f));
    const std::string out = dir + "/" + f;
    write_bvh(a, out);
    Bvh b = read_bvh(out);
    expect_same(a, b);
    EXPECT_EQ(read_file(out), format_bvh(b)) << "writing what was read back gives the same text";
    // With a fixed number of decimals the values agree to that precision.
    BvhWriteOptions o;
    o.precision(3);
    write_bvh(a, out, o);
    Bvh c = read_bvh(out);
    EXPECT_TRUE(torch::allclose(c.motion, a.motion, 0, 5.01e-4)) << f;
  }
  // Frames with no channels and zero frames.
  Bvh empty = parse_bvh("HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 0 } MOTION Frames: 0 Frame Time: 0.5", "mem");
  EXPECT_EQ(empty.num_frames, 0);
  expect_same(empty, parse_bvh(format_bvh(empty), "mem2"));
}

TEST(Bvh, ForwardKinematicsMatchesClosedForm) {
  const double L = 2.5, L2 = 1.5;
  // Root moved by (10, 0, 0) and turned 90° about z; the child turned another 90° about z.
  // Root at (1 + 10, 2, 3); Rz(90)·(0, L, 0) = (−L, 0, 0); the End Site: Rz(180)·(L2, 0, 0) = (−L2, 0, 0).
  Bvh b = chain(L, L2, {10, 0, 0, 90, 0, 0, 90});
  at::Tensor p = bvh_global_positions(b);
  ASSERT_EQ(p.sizes(), (std::vector<int64_t>{1, 2, 3}));
  EXPECT_TRUE(torch::allclose(p[0][0], torch::tensor({11.0, 2.0, 3.0}, torch::kDouble), 0, 1e-12));
  EXPECT_TRUE(torch::allclose(p[0][1], torch::tensor({11.0 - L, 2.0, 3.0}, torch::kDouble), 0, 1e-12));
  at::Tensor e = bvh_end_site_positions(b);
  EXPECT_TRUE(torch::allclose(e[0][0], torch::tensor({11.0 - L - L2, 2.0, 3.0}, torch::kDouble), 0, 1e-12));
  // Channel order is the multiplication order: "Zrotation Xrotation Yrotation" with Z = 90, X = 90
  // is Rz(90)·Rx(90): Rx(90)·(0, L, 0) = (0, 0, L), then Rz leaves it. (Rx·Rz would give (−L, 0, 0).)
  Bvh zx = chain(L, L2, {0, 0, 0, 90, 90, 0, 0});
  at::Tensor q = bvh_global_positions(zx);
  EXPECT_TRUE(torch::allclose(q[0][1], torch::tensor({1.0, 2.0, 3.0 + L}, torch::kDouble), 0, 1e-12));
  // Global transforms agree with the positions and hold rotations.
  at::Tensor T = bvh_global_transforms(zx);
  EXPECT_TRUE(torch::allclose(T[0][1].narrow(0, 0, 3).select(1, 3), q[0][1]));
  at::Tensor R = T[0][0].narrow(0, 0, 3).narrow(1, 0, 3);
  EXPECT_TRUE(torch::allclose(R.matmul(R.t()), torch::eye(3, torch::kDouble), 0, 1e-12));
}

TEST(Bvh, ZeroRotationFrameGivesCumulativeOffsets) {
  for (const char* f : {"cmu_12_01_walk.bvh", "bvh_test3.bvh"}) {
    Bvh b = read_bvh(bvh_file(f));
    b.motion = b.motion.narrow(0, 0, 2).clone();
    b.num_frames = 2;
    b.motion[0].zero_();
    at::Tensor p = bvh_global_positions(b);
    at::Tensor e = bvh_end_site_positions(b);
    for (size_t j = 0; j < b.joints.size(); ++j) {
      double sum[3] = {0, 0, 0};
      for (int a = static_cast<int>(j); a >= 0; a = b.joints[static_cast<size_t>(a)].parent)
        for (int k = 0; k < 3; ++k) sum[k] += b.joints[static_cast<size_t>(a)].offset[static_cast<size_t>(k)];
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(p[0][static_cast<int64_t>(j)][k].item<double>(), sum[k], 1e-9) << f << " " << j;
    }
    for (size_t s = 0; s < b.end_sites.size(); ++s) {
      const int j = b.end_sites[s].parent;
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(e[0][static_cast<int64_t>(s)][k].item<double>(),
                    p[0][j][k].item<double>() + b.end_sites[s].offset[static_cast<size_t>(k)], 1e-9);
    }
    // Frame 1 (real rotations): bone lengths are preserved.
    for (size_t j = 1; j < b.joints.size(); ++j) {
      const int a = b.joints[j].parent;
      const auto& o = b.joints[j].offset;
      const double len = std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
      EXPECT_NEAR((p[1][static_cast<int64_t>(j)] - p[1][a]).norm().item<double>(), len, 1e-9);
    }
  }
}

TEST(Bvh, SmallFileInlineAndPositions) {
  // Tabs, CRLF and LF mixed, braces touching names, lower-case keywords.
  std::string text = kSmall;
  std::string mixed;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n' && (i % 3 == 0))
      mixed += "\r\n";
    else if (text[i] == ' ' && i % 2 == 0)
      mixed += '\t';
    else
      mixed += text[i];
  }
  Bvh a = parse_bvh(kSmall, "small.bvh"), b = parse_bvh(mixed, "mixed.bvh");
  expect_same(a, b);
  Bvh c = parse_bvh(
      "hierarchy root Hips{ offset 0 0 0 channels 6 xposition Yposition Zposition zrotation Xrotation Yrotation "
      "joint Spine{offset 0 10 0 CHANNELS 3 Zrotation Xrotation Yrotation end site{OFFSET 0 5 0}}}\n"
      "motion\nframes: 2\nframe time: 0.04\n0 0 0 0 0 0 0 0 0\n1 2 3 0 0 0 0 0 90\n",
      "compact.bvh");
  expect_same(a, c);
  // Frame 1: root at (1, 2, 3); the spine turned 90° about y keeps (0, 10, 0) → (1, 12, 3).
  at::Tensor p = bvh_global_positions(a);
  EXPECT_TRUE(torch::allclose(p[1][1], torch::tensor({1.0, 12.0, 3.0}, torch::kDouble), 0, 1e-12));
  EXPECT_TRUE(
      torch::allclose(bvh_end_site_positions(a)[1][0], torch::tensor({1.0, 17.0, 3.0}, torch::kDouble), 0, 1e-12));
}

TEST(Bvh, EulerConversions) {
  // Rz(90) alone: x → y.
  at::Tensor R = geometry::euler_to_matrix(torch::tensor({90.0, 0.0, 0.0}, torch::kDouble), "ZXY");
  at::Tensor expect = torch::tensor({0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0}, torch::kDouble).view({3, 3});
  EXPECT_TRUE(torch::allclose(R, expect, 0, 1e-12));
  // Same angles, different orders, different matrices; each order inverts.
  torch::manual_seed(3);
  at::Tensor ang = (torch::rand({50, 3}, torch::kDouble) - 0.5) * torch::tensor({340.0, 170.0, 340.0}, torch::kDouble);
  for (const char* order : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}) {
    at::Tensor M = geometry::euler_to_matrix(ang, order);
    at::Tensor back = geometry::matrix_to_euler(M, order);
    EXPECT_TRUE(torch::allclose(back, ang, 0, 1e-9)) << order;
    EXPECT_TRUE(torch::allclose(geometry::euler_to_matrix(back, order), M, 0, 1e-12)) << order;
  }
  EXPECT_FALSE(torch::allclose(geometry::euler_to_matrix(ang, "XYZ"), geometry::euler_to_matrix(ang, "ZYX")));
  // Gimbal lock: middle angle 90°; the angles differ but the rotation is the same.
  at::Tensor lock = torch::tensor({30.0, 90.0, 20.0}, torch::kDouble);
  at::Tensor M = geometry::euler_to_matrix(lock, "ZXY");
  EXPECT_TRUE(torch::allclose(geometry::euler_to_matrix(geometry::matrix_to_euler(M, "ZXY"), "ZXY"), M, 0, 1e-9));
  // Agrees with the forward kinematics' own rotation order.
  Bvh b = chain(1, 1, {0, 0, 0, 25, -40, 70, 0});
  at::Tensor T = bvh_global_transforms(b)[0][0].narrow(0, 0, 3).narrow(1, 0, 3);
  EXPECT_TRUE(
      torch::allclose(T, geometry::euler_to_matrix(torch::tensor({25.0, -40.0, 70.0}, torch::kDouble), "ZXY"), 0, 1e-12));
  EXPECT_THROW(geometry::matrix_to_euler(M, "ZZY"), ConfigError);
  EXPECT_THROW(geometry::euler_to_matrix(lock, "ZXQ"), ConfigError);
}

TEST(Bvh, MalformedFilesNameFileAndLine) {
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  std::string m;
  m = parse_error(replace(kSmall, "CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Zrotation Wrotation"));
  EXPECT_NE(m.find("bad.bvh:9:"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown channel 'Wrotation'"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "1 2 3 0 0 0 0 0 90", "1 2 3 0 0 0 0 90"));
  EXPECT_NE(m.find("bad.bvh:20:"), std::string::npos) << m;
  EXPECT_NE(m.find("8 values, expected 9"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "Frames: 2", "Frames: 3"));
  EXPECT_NE(m.find("'Frames: 3' but the file ends after 2 frame lines"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "Frames: 2", "Frames: 1"));
  EXPECT_NE(m.find("bad.bvh:20:"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "0 0 0 0 0 0 0 0 0", "0 0 0 0 x 0 0 0 0"));
  EXPECT_NE(m.find("bad.bvh:19:"), std::string::npos) << m;
  EXPECT_NE(m.find("not a number: 'x'"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "    OFFSET 0 10 0\n", "    OFFSET 0 10\n"));
  EXPECT_NE(m.find("bad.bvh:9:"), std::string::npos) << m;
  EXPECT_NE(m.find("OFFSET"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "    }\n  }\n}\n", "    }\n  }\n"));
  EXPECT_NE(m.find("bad.bvh:15: joint 'Hips': expected OFFSET, CHANNELS, JOINT, End Site or '}', got 'MOTION'"),
            std::string::npos)
      << m;
  const std::string small(kSmall);
  m = parse_error(small.substr(0, small.find("    CHANNELS 3")));  // file cut inside Spine
  EXPECT_NE(m.find("unexpected end of file, expected '}' closing joint 'Spine'"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "CHANNELS 3", "CHANNELS 7"));
  EXPECT_NE(m.find("bad.bvh:9:"), std::string::npos) << m;
  m = parse_error(replace(kSmall, "HIERARCHY", "HIERARCHIE"));
  EXPECT_NE(m.find("bad.bvh:1: expected HIERARCHY"), std::string::npos) << m;
  m = parse_error("");
  EXPECT_NE(m.find("bad.bvh:1: unexpected end of file"), std::string::npos) << m;
  // Through a file: the path is named; a missing file is an IoError.
  const std::string dir = smplcap::testing::temp_dir("bvh_bad");
  write_file_atomically(dir + "/broken.bvh", replace(kSmall, "Frame Time: 0.04", "Frame Time: fast"));
  try {
    read_bvh(dir + "/broken.bvh");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.bvh:18:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_bvh(dir + "/missing.bvh"), IoError);
}

// NaN and infinity parse as numbers (std::from_chars reads "nan", "inf"): they are refused with the
// frame and the joint's channel, and a frame time must be a positive finite number.
TEST(Bvh, NonFiniteValuesAndFrameTimeAreRefused) {
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  std::string m;
  m = parse_error(replace(kSmall, "1 2 3 0 0 0 0 0 90", "1 2 3 0 0 0 0 0 nan"));
  EXPECT_NE(m.find("bad.bvh:20: frame 1, channel 8 (Spine Yrotation): not a finite number: 'nan'"), std::string::npos)
      << m;
  m = parse_error(replace(kSmall, "0 0 0 0 0 0 0 0 0", "0 -inf 0 0 0 0 0 0 0"));
  EXPECT_NE(m.find("bad.bvh:19: frame 0, channel 1 (Hips Yposition): not a finite number: '-inf'"), std::string::npos)
      << m;
  m = parse_error(replace(kSmall, "1 2 3 0 0 0 0 0 90", "1 2 3 0 INF 0 0 0 90"));
  EXPECT_NE(m.find("frame 1, channel 4 (Hips Xrotation): not a finite number: 'INF'"), std::string::npos) << m;
  for (const char* t : {"0", "0.0", "-0.04", "nan", "inf"}) {
    m = parse_error(replace(kSmall, "Frame Time: 0.04", std::string("Frame Time: ") + t));
    EXPECT_NE(m.find("bad.bvh:18:"), std::string::npos) << t << ": " << m;
    EXPECT_TRUE(m.find("must be > 0 seconds, got '" + std::string(t) + "'") != std::string::npos ||
                m.find("got '" + std::string(t) + "' (not a finite number)") != std::string::npos)
        << t << ": " << m;
  }
  m = parse_error(replace(kSmall, "    OFFSET 0 10 0\n", "    OFFSET 0 nan 0\n"));
  EXPECT_NE(m.find("bad.bvh:8: expected 3 OFFSET values of joint 'Spine', got 'nan' (not a finite number)"),
            std::string::npos)
      << m;
  // Through a file, the path is named.
  const std::string dir = smplcap::testing::temp_dir("bvh_nonfinite");
  write_file_atomically(dir + "/nan.bvh", replace(kSmall, "1 2 3 0 0 0 0 0 90", "1 2 nan 0 0 0 0 0 90"));
  try {
    read_bvh(dir + "/nan.bvh");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("nan.bvh:20: frame 1, channel 2 (Hips Zposition)"), std::string::npos)
        << e.what();
  }
}

TEST(Bvh, WriterChecksTheStructure) {
  const std::string dir = smplcap::testing::temp_dir("bvh_write");
  Bvh b = chain(1, 1, {0, 0, 0, 0, 0, 0, 0});
  b.motion = torch::zeros({1, 6}, torch::kDouble);
  EXPECT_THROW(write_bvh(b, dir + "/a.bvh"), ConfigError);  // motion [1, 6] but 7 channels
  b = chain(1, 1, {0, 0, 0, 0, 0, 0, 0});
  b.joints[1].channels = {"Zrotation", "Zrotation"};
  EXPECT_THROW(write_bvh(b, dir + "/a.bvh"), ConfigError);
  // Not depth-first: C's parent A is not an ancestor of B.
  Bvh d = chain(1, 1, {0, 0, 0, 0, 0, 0, 0});
  BvhJoint x;
  x.name = "B2";
  x.parent = 1;
  BvhJoint y;
  y.name = "C";
  y.parent = 0;
  BvhJoint z;
  z.name = "D";
  z.parent = 2;
  d.joints = {d.joints[0], d.joints[1], x, y, z};
  d.motion = torch::zeros({1, 7}, torch::kDouble);
  EXPECT_THROW(write_bvh(d, dir + "/a.bvh"), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(dir + "/a.bvh"));
}
