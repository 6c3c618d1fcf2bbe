// SPDX-License-Identifier: BSD-3-Clause
// Readers against the real sample files (tests/samples; LSP-ext from SMPLCAP_EXTERNAL_DATA, else
// the test skips naming the file) and synthetic round trips.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <set>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/data/readers.h"
#include "test_util.h"

using namespace smplcap;
using namespace smplcap::data;
namespace fs = std::filesystem;

TEST(Joints, LspFromSmplByName) {
  // Independently of the table: each LSP joint but the head top is the SMPL joint of the same name.
  for (int k = 0; k < body::kNumLsp; ++k) {
    const int j = body::kLspFromSmpl[static_cast<size_t>(k)];
    if (k == body::keypoint::kHeadTop) {
      EXPECT_EQ(j, -1);
      continue;
    }
    ASSERT_GE(j, 0) << k;
    EXPECT_EQ(body::smpl_joint_names()[static_cast<size_t>(j)], body::keypoint_names()[static_cast<size_t>(k)]);
  }
  const at::Tensor joints = torch::randn({5, 24, 3}), kp = torch::randn({5, 19, 3});
  const at::Tensor lsp = body::lsp14_from_smpl(joints, kp);
  ASSERT_EQ(lsp.sizes(), (std::vector<int64_t>{5, 14, 3}));
  EXPECT_TRUE(torch::equal(lsp.select(1, body::keypoint::kLeftWrist), joints.select(1, 20)));  // SMPL left_wrist
  EXPECT_TRUE(torch::equal(lsp.select(1, body::keypoint::kHeadTop), kp.select(1, 13)));
  EXPECT_THROW(body::lsp14_from_smpl(joints.narrow(1, 0, 22), kp), ConfigError);
}

TEST(Joints, MapsAndFlip) {
  EXPECT_EQ(body::keypoint_names().size(), 19u);
  for (const auto& name : body::joint_map_names()) {
    const auto& m = body::joint_map(name);
    for (int i : m.index) EXPECT_LT(i, m.num_source_joints);
  }
  // Flip permutation is an involution.
  const auto& p = body::keypoint_flip_permutation();
  for (int i = 0; i < body::kNumKeypoints; ++i) EXPECT_EQ(p[p[i]], i);
  // Independently of the tables: a flip swaps "left_" and "right_" in the one spelling of the names.
  auto mirror = [](std::string n) {
    if (n.rfind("left_", 0) == 0) return "right_" + n.substr(5);
    if (n.rfind("right_", 0) == 0) return "left_" + n.substr(6);
    return n;
  };
  for (auto [names, perm] : {std::make_pair(&body::keypoint_names(), &body::keypoint_flip_permutation()),
                             std::make_pair(&body::smpl_joint_names(), &body::smpl_flip_permutation())})
    for (size_t i = 0; i < names->size(); ++i)
      EXPECT_EQ((*names)[static_cast<size_t>((*perm)[i])], mirror((*names)[i])) << (*names)[i];
  at::Tensor pose = torch::randn({2, 72});
  EXPECT_TRUE(torch::allclose(body::flip_smpl_pose(body::flip_smpl_pose(pose)), pose));
  at::Tensor kp = torch::rand({19, 3}) * 100;
  kp[13].zero_();
  at::Tensor f = body::flip_keypoints(kp, 200);
  EXPECT_FLOAT_EQ(f[5][0].item<float>(), 199 - kp[0][0].item<float>());
  EXPECT_EQ(f[13].abs().sum().item<float>(), 0);
  EXPECT_THROW(body::joint_map("nope"), ConfigError);
  // The named indices spell the same joints as the name tables.
  namespace sj = body::smpl_joint;
  namespace kp19 = body::keypoint;
  for (auto [i, name] : {std::pair<int, const char*>{sj::kPelvis, "pelvis"}, {sj::kLeftKnee, "left_knee"},
                         {sj::kRightAnkle, "right_ankle"}, {sj::kNeck, "neck"}, {sj::kHead, "head"},
                         {sj::kLeftWrist, "left_wrist"}, {sj::kRightHand, "right_hand"}})
    EXPECT_EQ(body::smpl_joint_names()[static_cast<size_t>(i)], name);
  for (auto [i, name] : {std::pair<int, const char*>{kp19::kRightAnkle, "right_ankle"}, {kp19::kLeftHip, "left_hip"},
                         {kp19::kHeadTop, "head_top"}, {kp19::kRightEar, "right_ear"}})
    EXPECT_EQ(body::keypoint_names()[static_cast<size_t>(i)], name);
  // OpenPose's COCO-18 is BODY_25 without the mid-hip (8) and the feet (19..24).
  const auto& b25 = body::joint_map("body25");
  const auto& c18 = body::joint_map("coco18");
  for (int k = 0; k < body::kNumKeypoints; ++k)
    EXPECT_EQ(c18.index[static_cast<size_t>(k)], b25.index[static_cast<size_t>(k)] > 8 ? b25.index[static_cast<size_t>(k)] - 1
                                                                                       : b25.index[static_cast<size_t>(k)]);
}

namespace {
// tests/samples/lsp_ext_format/joints.mat: written by scipy (make_joints.py there), not by smplcap,
// in lspet's format (MATLAB 5.0 compressed, 'joints' 14 x 3 x 40, 1 = visible); the values follow
// make_joints.py's formula, recomputed here.
constexpr int64_t kLspFormatCount = 40;
bool lsp_format_visible(int j, int i) { return (3 * j + i) % 7 != 0; }
double lsp_format_x(int j, int i) { return (lsp_format_visible(j, i) ? 1 : -1) * (20 + 8.5 * j + 0.75 * i); }
double lsp_format_y(int j, int i) { return 150 - 6.25 * j + 0.5 * i; }
const char* const kLspFormatFile = "lsp_ext_format/joints.mat";
}  // namespace

TEST(Readers, LspExtendedFile) {
  SMPLCAP_REQUIRE_SAMPLE(kLspFormatFile);
  const auto path = smplcap::testing::shared_data(kLspFormatFile);
  auto ann = read_lsp(path);
  ASSERT_EQ(ann.size(), kLspFormatCount);
  EXPECT_EQ(ann.dataset, "lsp_ext");  // 14 x 3 x N: the extended set's layout
  int64_t visible = 0;
  for (int i = 0; i < kLspFormatCount; ++i)
    for (int j = 0; j < 14; ++j) {
      ASSERT_NEAR(ann.keypoints2d[i][j][0].item<double>(), lsp_format_x(j, i), 1e-4) << i << " " << j;
      ASSERT_NEAR(ann.keypoints2d[i][j][1].item<double>(), lsp_format_y(j, i), 1e-4) << i << " " << j;
      ASSERT_EQ(ann.keypoints2d[i][j][2].item<double>(), lsp_format_visible(j, i) ? 1.0 : 0.0) << i << " " << j;
      visible += lsp_format_visible(j, i);
    }
  EXPECT_EQ(ann.keypoints2d.narrow(1, 0, 14).select(-1, 2).sum().item<double>(), double(visible));
  EXPECT_EQ(ann.keypoints2d.narrow(1, 14, 5).abs().sum().item<double>(), 0);
  EXPECT_EQ(ann.image_paths[0], "images/im00001.jpg");
  EXPECT_EQ(ann.image_paths[39], "images/im00040.jpg");
  EXPECT_GT(ann.scale[0].item<float>(), 0);
  // Giving the folder finds joints.mat in it.
  EXPECT_EQ(read_lsp(std::filesystem::path(path).parent_path().string()).size(), kLspFormatCount);

  // The real lspet file (research-only, not shipped) when SMPLCAP_EXTERNAL_DATA holds it.
  const auto real = smplcap::testing::shared_data("lsp_ext/joints.mat");
  if (!std::filesystem::exists(real)) return;
  auto r = read_lsp(real);
  ASSERT_EQ(r.size(), 10000);
  EXPECT_EQ(r.dataset, "lsp_ext");
  // 1 = visible in LSP-ext: 123213 ones, 16787 zeros (FORMATS.md §1).
  EXPECT_EQ(r.keypoints2d.narrow(1, 0, 14).select(-1, 2).sum().item<double>(), 123213);
  // First sample, joint 1 (R knee): (26.03094352, 86.41022512, 1).
  EXPECT_NEAR(r.keypoints2d[0][1][0].item<float>(), 26.03094352, 1e-4);
  EXPECT_NEAR(r.keypoints2d[0][1][1].item<float>(), 86.41022512, 1e-4);
  EXPECT_NEAR(r.keypoints2d[0][0][1].item<float>(), -26.10911452, 1e-4);
  EXPECT_EQ(r.keypoints2d[0][0][2].item<float>(), 0);
  EXPECT_EQ(r.image_paths[9999], "images/im10000.jpg");
}

TEST(Readers, LspRoundTripBothPolarities) {
  SMPLCAP_REQUIRE_SAMPLE(kLspFormatFile);
  auto src = read_lsp(smplcap::testing::shared_data(kLspFormatFile)).select(torch::arange(30));
  std::string dir = smplcap::testing::temp_dir("lsp_rt");
  for (bool ext : {false, true}) {
    std::string p = dir + (ext ? "/ext/joints.mat" : "/lsp/joints.mat");
    write_lsp(src, p, ext);
    auto back = read_lsp(p);
    EXPECT_EQ(back.dataset, ext ? "lsp_ext" : "lsp");
    ASSERT_EQ(back.size(), 30);
    EXPECT_TRUE(torch::allclose(back.keypoints2d, src.keypoints2d, 0, 1e-4));
  }
}

TEST(Readers, MissingImagesNameFileAndSample) {
  SMPLCAP_REQUIRE_SAMPLE(kLspFormatFile);
  ReaderOptions opt;
  opt.check_images(true);
  try {
    read_lsp(smplcap::testing::shared_data(kLspFormatFile), opt);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("im00001.jpg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sample 0"), std::string::npos) << e.what();
  }
  opt.skip_bad(true);
  auto ann = read_lsp(smplcap::testing::shared_data(kLspFormatFile), opt);
  EXPECT_EQ(ann.size(), 0);
  EXPECT_EQ(ann.skipped, kLspFormatCount);
}

TEST(Readers, CorruptFilesNameTheFile) {
  std::string dir = smplcap::testing::temp_dir("corrupt");
  std::string bad = dir + "/joints.mat";
  smplcap::write_file_atomically(bad, "MATLAB 5.0 garbage");
  EXPECT_THROW(read_lsp(bad), Error);
  std::string js = dir + "/coco.json";
  smplcap::write_file_atomically(js, "{\"images\": [");
  try {
    read_coco(js);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("coco.json"), std::string::npos);
  }
  EXPECT_THROW(read_lsp(dir + "/nothing.mat"), IoError);
}

TEST(Readers, CocoNumbersOutOfRangeAreFormatErrors) {
  // fuzz_coco (fuzz/regressions/coco/): nlohmann's get<int64_t>() of a 59-digit integer was undefined
  // behaviour (a float cast out of range); ids, counts, keypoints and boxes are checked first.
  const std::string dir = smplcap::testing::temp_dir("coco_range");
  const std::string person = R"({"image_id": 1, "category_id": 1, "keypoints": [)" + [] {
    std::string s;
    for (int i = 0; i < 51; ++i) s += i ? ", 1" : "1";
    return s;
  }() + "]";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"images": [{"id": 1.96e59, "file_name": "a.jpg"}], "annotations": []})", "id must be an integer, got 1.96e+59"},
      {R"({"images": [{"id": 1, "file_name": "a.jpg"}], "annotations": [)" + person + R"(, "iscrowd": 1e300}]})",
       "iscrowd must be an integer"},
      {R"({"images": [{"id": 1, "file_name": "a.jpg"}], "annotations": [)" + person + R"(, "bbox": [0, 0, 1e300, 1]}]})",
       "a bbox value must be a number within float range"},
      {R"({"images": [{"id": 1, "file_name": "a.jpg"}], "annotations": [{"image_id": 2.5, "keypoints": [)" +
           person.substr(person.find('[') + 1) + "}]}",
       "image_id must be an integer, got 2.5"},
  };
  for (const auto& [text, want] : cases) {
    const std::string js = dir + "/coco.json";
    smplcap::write_file_atomically(js, text);
    try {
      read_coco(js);
      ADD_FAILURE() << "expected a FormatError for " << text;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(js + ": "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
  // The committed reproducer gives a FormatError too (never the undefined cast).
  const std::string rep = (std::filesystem::path(SMPLCAP_SAMPLES) / ".." / ".." / "fuzz" / "regressions" / "coco" /
                           "integer_of_59_digits.json").lexically_normal().string();
  ASSERT_TRUE(std::filesystem::is_regular_file(rep)) << rep;
  EXPECT_THROW(read_coco(rep), FormatError);
}

TEST(Readers, MpiiValidH5RealFile) {
  auto ann = read_mpii_h5(smplcap::testing::shared_data("mpii/valid.h5"));
  ASSERT_EQ(ann.size(), 2958);
  EXPECT_EQ(ann.image_paths[0], "images/005808361.jpg");
  EXPECT_NEAR(ann.center[0][0].item<float>(), 966, 1e-3);
  EXPECT_NEAR(ann.center[0][1].item<float>(), 410.78, 1e-2);
  EXPECT_NEAR(ann.scale[0].item<float>(), 5.898, 1e-3);
  // 38430 annotated joints among the 14 that map to LSP (h5py count; 44240 over all 16).
  EXPECT_EQ(ann.keypoints2d.narrow(1, 0, 14).select(-1, 2).sum().item<double>(), 38430);
  // First person: MPII 9 (head top) = (962, 80) → LSP 13; MPII 10 (R wrist) = (869, 214) → LSP 6.
  EXPECT_FLOAT_EQ(ann.keypoints2d[0][13][0].item<float>(), 962);
  EXPECT_FLOAT_EQ(ann.keypoints2d[0][13][1].item<float>(), 80);
  EXPECT_FLOAT_EQ(ann.keypoints2d[0][6][0].item<float>(), 869);
  EXPECT_FLOAT_EQ(ann.keypoints2d[0][12][1].item<float>(), 235);
  EXPECT_EQ(ann.keypoints2d.narrow(1, 14, 5).abs().sum().item<double>(), 0);
}

TEST(Readers, MpiiH5RoundTrip) {
  auto src = read_mpii_h5(smplcap::testing::shared_data("mpii/valid.h5")).select(torch::arange(20));
  std::string p = smplcap::testing::temp_dir("mpii_rt") + "/annot/valid.h5";
  write_mpii_h5(src, p);
  auto back = read_mpii_h5(p);
  ASSERT_EQ(back.size(), 20);
  EXPECT_EQ(back.image_paths, src.image_paths);
  EXPECT_TRUE(torch::allclose(back.keypoints2d, src.keypoints2d));
  EXPECT_TRUE(torch::allclose(back.center, src.center));
}

// center and scale: one finite row per row of 'part' (docs/bad_input.md, MPII .h5 NaN/Inf and
// mismatched rows), with the file, the key and the sample named.
TEST(Readers, MpiiH5CenterAndScaleAreCheckedRowsAndFiniteness) {
  const Annotations src = read_mpii_h5(smplcap::testing::shared_data("mpii/valid.h5")).select(torch::arange(4));
  const std::string dir = smplcap::testing::temp_dir("mpii_center_scale");
  auto error_of = [&](const std::string& name, const std::function<void(Annotations&)>& change) {
    Annotations a = src;
    a.center = src.center.clone();
    a.scale = src.scale.clone();
    change(a);
    const std::string p = dir + "/" + name;
    write_mpii_h5(a, p);
    try {
      read_mpii_h5(p);
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string img1 = src.image_paths[1];
  std::string m = error_of("center_inf.h5", [](Annotations& a) { a.center[1][0] = INFINITY; });
  EXPECT_NE(m.find(dir + "/center_inf.h5: 'center' row 1 (" + img1 + ") is (inf, "), std::string::npos) << m;
  EXPECT_NE(m.find("; expected finite numbers (1 of 4 rows are not)"), std::string::npos) << m;
  m = error_of("scale_nan.h5", [](Annotations& a) {
    a.scale[1] = NAN;
    a.scale[3] = NAN;
  });
  EXPECT_NE(m.find("scale_nan.h5: 'scale' row 1 (" + img1 + ") is nan; expected finite numbers (2 of 4 rows are not)"),
            std::string::npos)
      << m;
  m = error_of("center_rows.h5", [](Annotations& a) { a.center = a.center.narrow(0, 0, 3).contiguous(); });
  EXPECT_NE(m.find("center_rows.h5: 'center' has shape [3, 2], expected [N, 2] with N = 4 (the rows of 'part')"),
            std::string::npos)
      << m;
  m = error_of("scale_rows.h5", [](Annotations& a) { a.scale = torch::ones({5}); });
  EXPECT_NE(m.find("scale_rows.h5: 'scale' has shape [5], expected [N] with N = 4 (the rows of 'part')"),
            std::string::npos)
      << m;
  m = error_of("center_t.h5", [](Annotations& a) { a.center = a.center.t().contiguous(); });  // [2, 4]: 8 values
  EXPECT_NE(m.find("center_t.h5: 'center' has shape [2, 4], expected [N, 2]"), std::string::npos) << m;
}

TEST(Readers, CocoRealFile) {
  auto ann = read_coco(smplcap::testing::shared_data("coco/test_coco.json"));
  ASSERT_EQ(ann.size(), 14);
  std::set<std::string> images(ann.image_paths.begin(), ann.image_paths.end());
  EXPECT_EQ(images.size(), 4u);
  EXPECT_EQ(ann.image_paths[0], "000000000785.jpg");
  // Neck and head top do not exist in COCO.
  EXPECT_EQ(ann.keypoints2d.narrow(1, 12, 2).abs().sum().item<double>(), 0);
  // Per-person labelled counts equal num_keypoints: 17, 14, 15, 0, ...
  at::Tensor labelled = ann.keypoints2d.select(-1, 2).sum(1);
  EXPECT_EQ(labelled[0].item<float>(), 17);
  EXPECT_EQ(labelled[1].item<float>(), 14);
  EXPECT_EQ(labelled[3].item<float>(), 0);
  EXPECT_FALSE(ann.has_2d[3].item<bool>());
  EXPECT_EQ(read_coco(smplcap::testing::shared_data("coco/test_coco.json"), {}, 1).size(), 12);
}

TEST(Readers, CocoRoundTrip) {
  auto src = read_coco(smplcap::testing::shared_data("coco/test_coco.json"));
  std::string p = smplcap::testing::temp_dir("coco_rt") + "/coco.json";
  write_coco(src, p);
  auto back = read_coco(p);
  ASSERT_EQ(back.size(), 14);
  EXPECT_EQ(back.image_paths, src.image_paths);
  EXPECT_TRUE(torch::allclose(back.keypoints2d, src.keypoints2d));
}
