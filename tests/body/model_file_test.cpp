// SPDX-License-Identifier: BSD-3-Clause
// Model files: .pkl, .npz and .h5 hold the same model; bad files are clear errors naming file and key.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <filesystem>
#include <fstream>

#include "body/body_fixture.h"
#include "smplcap/body/model_data.h"
#include "smplcap/body/smpl.h"
#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/io/array_dict.h"
#include "test_util.h"

using namespace smplcap;
using smplcap::testing::synthetic_model;
using smplcap::testing::temp_dir;

namespace {

std::map<std::string, at::Tensor> model_arrays(const body::ModelData& m) {
  return {{"v_template", m.v_template}, {"shapedirs", m.shapedirs}, {"posedirs", m.posedirs},
          {"J_regressor", m.J_regressor}, {"weights", m.weights},   {"kintree_table", m.kintree_table},
          {"f", m.faces}};
}

template <typename Fn>
std::string error_of(Fn&& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ModelFile, SameModelInEveryFormatGivesIdenticalOutputs) {
  auto dir = temp_dir("formats");
  const auto& m = synthetic_model();
  std::vector<body::SMPLOutput> outs;
  auto pose = smplcap::testing::random_pose(2, 0.7, 21);
  auto betas = smplcap::testing::random_betas(2, 10, 22);
  for (const char* ext : {".h5", ".npz", ".pkl"}) {
    auto path = dir + "/model" + ext;
    body::save_model_data(m, path);
    auto loaded = body::load_model_data(path);
    EXPECT_TRUE(torch::equal(loaded.v_template, m.v_template)) << ext;
    EXPECT_TRUE(torch::equal(loaded.J_regressor, m.J_regressor)) << ext;
    EXPECT_TRUE(torch::equal(loaded.faces, m.faces)) << ext;
    EXPECT_EQ(loaded.parents(), m.parents()) << ext;
    body::SMPL smpl(path, 10, torch::kDouble);
    outs.push_back(smpl.forward({betas, {}, {}, {}, pose}));
  }
  for (size_t i = 1; i < outs.size(); ++i) {
    EXPECT_TRUE(torch::equal(outs[0].vertices, outs[i].vertices));
    EXPECT_TRUE(torch::equal(outs[0].keypoints, outs[i].keypoints));
  }
}

TEST(ModelFile, ConvertModelRoundTrips) {
  auto dir = temp_dir("convert");
  body::save_model_data(synthetic_model(), dir + "/a.pkl");
  body::convert_model(dir + "/a.pkl", dir + "/b.h5");
  body::convert_model(dir + "/b.h5", dir + "/c.npz");
  auto c = body::load_model_data(dir + "/c.npz");
  EXPECT_TRUE(torch::equal(c.posedirs, synthetic_model().posedirs));
  EXPECT_TRUE(torch::equal(c.cocoplus_regressor, synthetic_model().cocoplus_regressor));
}

TEST(ModelFileErrors, MissingFileAndUnknownExtension) {
  auto dir = temp_dir("errors_basic");
  auto msg = error_of([&] { body::load_model_data(dir + "/nope.pkl"); });
  EXPECT_NE(msg.find("nope.pkl"), std::string::npos) << msg;
  EXPECT_THROW(body::load_model_data(dir + "/nope.pkl"), IoError);
  write_file_atomically(dir + "/model.txt", "hello");
  msg = error_of([&] { body::load_model_data(dir + "/model.txt"); });
  EXPECT_NE(msg.find("model.txt"), std::string::npos) << msg;
}

TEST(ModelFileErrors, MissingKeyWrongShapeNaN) {
  auto dir = temp_dir("errors_keys");
  const auto& m = synthetic_model();
  for (const char* ext : {".h5", ".npz", ".pkl"}) {
    auto arrays = model_arrays(m);
    arrays.erase("posedirs");
    auto p1 = dir + "/missing" + ext;
    io::write_array_dict(p1, arrays);
    auto msg = error_of([&] { body::load_model_data(p1); });
    EXPECT_NE(msg.find("posedirs"), std::string::npos) << msg;
    EXPECT_NE(msg.find(p1), std::string::npos) << msg;

    arrays = model_arrays(m);
    arrays["weights"] = m.weights.narrow(0, 0, 100).contiguous();
    auto p2 = dir + "/shape" + ext;
    io::write_array_dict(p2, arrays);
    msg = error_of([&] { body::load_model_data(p2); });
    EXPECT_NE(msg.find("weights"), std::string::npos) << msg;

    arrays = model_arrays(m);
    auto vt = m.v_template.clone();
    vt[5][1] = std::nan("");
    arrays["v_template"] = vt;
    auto p3 = dir + "/nan" + ext;
    io::write_array_dict(p3, arrays);
    msg = error_of([&] { body::load_model_data(p3); });
    EXPECT_NE(msg.find("v_template"), std::string::npos) << msg;
    EXPECT_NE(msg.find("NaN"), std::string::npos) << msg;
  }
}

TEST(ModelFileErrors, TruncatedFilesNeverCrash) {
  auto dir = temp_dir("errors_trunc");
  for (const char* ext : {".h5", ".npz", ".pkl"}) {
    auto path = dir + "/full" + ext;
    body::save_model_data(synthetic_model(), path);
    auto bytes = read_file(path);
    for (double frac : {0.0, 0.001, 0.3, 0.7, 0.999}) {
      auto cut = dir + "/cut" + ext;
      write_file_atomically(cut, bytes.substr(0, static_cast<size_t>(bytes.size() * frac)));
      EXPECT_THROW(body::load_model_data(cut), Error) << ext << " cut at " << frac;
    }
  }
}

TEST(ModelFileErrors, MaliciousPickleIsRefused) {
  auto dir = temp_dir("errors_pickle");
  // protocol 2: GLOBAL 'os system', the argument tuple, REDUCE, STOP.
  static const char raw[] = "\x80\x02" "cos\nsystem\n" "q\x00" "X\x0c\x00\x00\x00" "touch /tmp/x" "\x85" "R.";
  std::string evil(raw, sizeof(raw) - 1);
  write_file_atomically(dir + "/evil.pkl", evil);
  auto msg = error_of([&] { body::load_model_data(dir + "/evil.pkl"); });
  EXPECT_NE(msg.find("evil.pkl"), std::string::npos) << msg;
  EXPECT_NE(msg.find("os"), std::string::npos) << msg;
  EXPECT_NE(msg.find("system"), std::string::npos) << msg;
}
