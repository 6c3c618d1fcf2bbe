// SPDX-License-Identifier: BSD-3-Clause
// Writes the seed corpora of the fuzz targets with the library's own writers, so that no binary
// seed is committed: fuzz_make_seeds OUT_DIR writes OUT_DIR/<target>/<seed> for pickle, model_pkl,
// npy, npz, hdf5, mat, openpose, bvh, tfjs_graph, coco,
// datasets, config and checkpoint. tools/fuzz.sh adds the sample files of tests/samples and
// and the numpy/scipy pickles of tests/io/make_pickles.py.
#include <matio.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "smplcap/io/array_dict.h"
#include "smplcap/io/bvh.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/mat.h"
#include "smplcap/io/npy.h"
#include "smplcap/io/pickle.h"
#include "smplcap/data/readers.h"
#include "smplcap/nets/checkpoint.h"
#include "smplcap/nets/weights.h"
#include "smplcap/train/config.h"

namespace fs = std::filesystem;
using namespace smplcap::io;

namespace {

void put(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

/// A tiny SMPL-like model: every key read_array_dict and the body model look at, a few vertices.
std::map<std::string, at::Tensor> tiny_model() {
  torch::manual_seed(0);
  std::map<std::string, at::Tensor> m;
  m["v_template"] = torch::randn({6, 3}, torch::kDouble);
  m["shapedirs"] = torch::randn({6, 3, 2}, torch::kDouble);
  m["posedirs"] = torch::randn({6, 3, 4}, torch::kDouble);
  m["J_regressor"] = (torch::rand({3, 6}, torch::kDouble) > 0.5).to(torch::kDouble);
  m["weights"] = torch::rand({6, 3}, torch::kFloat);
  m["kintree_table"] = torch::tensor({-1, 0, 1, 0, 1, 2}, torch::kLong).view({2, 3});
  m["f"] = torch::tensor({0, 1, 2, 3, 4, 5}, torch::kInt).view({2, 3});
  return m;
}

void mat_struct_seed(const fs::path& p) {
  // An MPII-like struct array with a numeric field, a char field and a cell field.
  fs::create_directories(p.parent_path());
  mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT5);
  if (!mat) throw std::runtime_error("cannot create " + p.string());
  size_t sdims[2] = {1, 2};
  const char* fields[3] = {"x", "name", "annorect"};
  matvar_t* s = Mat_VarCreateStruct("annolist", 2, sdims, fields, 3);
  for (size_t i = 0; i < 2; ++i) {
    double xs[3] = {1.0 + i, 2.0, 3.0};
    size_t d3[2] = {1, 3};
    Mat_VarSetStructFieldByName(s, "x", i, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d3, xs, 0));
    const char* txt = i ? "im2.jpg" : "im1.jpg";
    size_t dc[2] = {1, 7};
    Mat_VarSetStructFieldByName(s, "name", i, Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, dc, (void*)txt, 0));
    size_t dcell[2] = {1, 1};
    matvar_t* cell = Mat_VarCreate(nullptr, MAT_C_CELL, MAT_T_CELL, 2, dcell, nullptr, 0);
    int32_t v[2] = {7, 8};
    size_t dv[2] = {1, 2};
    Mat_VarSetCell(cell, 0, Mat_VarCreate(nullptr, MAT_C_INT32, MAT_T_INT32, 2, dv, v, 0));
    Mat_VarSetStructFieldByName(s, "annorect", i, cell);
  }
  Mat_VarWrite(mat, s, MAT_COMPRESSION_NONE);
  Mat_VarFree(s);
  Mat_Close(mat);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds OUT_DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  const auto model = tiny_model();

  // Pickles: the writer's model pickle (chumpy + scipy sparse + numpy), and plain values.
  write_array_dict((out / "model_pkl" / "tiny_model.pkl").string(), model);
  put(out / "pickle" / "tiny_model.pkl", slurp(out / "model_pkl" / "tiny_model.pkl"));
  put(out / "pickle" / "values.pkl",
      pickle_dumps(PyValue::dict({{PyValue::from_string("l"), PyValue::list({PyValue::from_int(1), PyValue::from_float(2.5),
                                                                           PyValue::none(), PyValue::from_bool(true)})},
                                  {PyValue::from_string("b"), PyValue::from_bytes(std::string("\x00\xff", 2))},
                                  {PyValue::from_string("t"), PyValue::tuple({PyValue::from_int(1LL << 40)})},
                                  {PyValue::from_string("s"), PyValue::set({PyValue::from_string("x")})},
                                  {PyValue::from_string("u"), PyValue::string_array({"ab", "c"}, {2})}})));
  put(out / "pickle" / "csc.pkl", pickle_dumps(make_csc_matrix(torch::eye(3, torch::kDouble))));

  // .npy: every dtype the writer has, strings, a 0-d and an empty array.
  int k = 0;
  for (auto dt : {torch::kBool, torch::kByte, torch::kChar, torch::kShort, torch::kInt, torch::kLong, torch::kHalf,
                  torch::kFloat, torch::kDouble, torch::kComplexFloat})
    put(out / "npy" / ("dtype" + std::to_string(k++) + ".npy"), format_npy(torch::arange(6).view({2, 3}).to(dt)));
  put(out / "npy" / "scalar.npy", format_npy(torch::tensor(3.5, torch::kDouble)));
  put(out / "npy" / "empty.npy", format_npy(torch::zeros({0, 4})));
  put(out / "npy" / "strings.npy", format_npy_strings({"lbs", "lrotmin"}, {2}));

  // .npz: stored and deflated, with a string member (as np.savez(bs_style='lbs') writes).
  write_array_dict((out / "npz" / "tiny_model.npz").string(), model);
  ArrayDictWriteOptions deflate;
  deflate.compress(true);
  write_array_dict((out / "npz" / "tiny_model_deflate.npz").string(), {{"v", torch::arange(4.0)}}, deflate);

  // HDF5: the model through the writer (plain and gzip), strings and attributes.
  write_array_dict((out / "hdf5" / "tiny_model.h5").string(), {{"v_template", model.at("v_template")}, {"f", model.at("f")}});
  write_array_dict((out / "hdf5" / "tiny_gzip.h5").string(), {{"v", torch::arange(6.0).view({2, 3})}}, deflate);
  H5File::create_atomic((out / "hdf5" / "attrs.h5").string(), [](H5File& f) {
    f.write("g/x", torch::ones({2}, torch::kFloat));
    f.write_strings("names", {"a", "bc"});
    f.write_strings("fixed", {"abc", "d"}, {2}, 4);
    f.write_attribute("/", "version", std::string("0.1.0"));
    f.write_attribute("/", "n", int64_t(3));
    f.write_attribute("/", "v", std::vector<double>{1.5, 2.5});
  });

  // .mat: the writer's numeric array (zlib-compressed) and an MPII-like struct (uncompressed).
  write_mat_array((out / "mat" / "joints.mat").string(), "joints", torch::arange(24.0).view({2, 4, 3}));
  mat_struct_seed(out / "mat" / "struct.mat");

  // BVH: a small skeleton through the writer (the samples of tests/samples come from tools/fuzz.sh).
  Bvh b;
  b.joints.push_back({"Hips", -1, {{0, 0, 0}}, {"Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"}});
  b.joints.push_back({"Spine", 0, {{0, 10, 0}}, {"Zrotation", "Xrotation", "Yrotation"}});
  b.end_sites.push_back({1, {{0, 5, 0}}});
  b.num_frames = 2;
  b.frame_time = 1.0 / 30;
  b.motion = torch::arange(18.0, torch::kDouble).view({2, 9});
  put(out / "bvh" / "tiny.bvh", format_bvh(b));

  // OpenPose JSON: BODY_25 with two people, COCO-18 under the old key, nobody, an empty person.
  auto person = [](int J, double x0, const char* key) {
    std::string s = std::string("{\"person_id\":[-1],\"") + key + "\":[";
    for (int j = 0; j < J; ++j)
      s += (j ? "," : "") + std::to_string(x0 + 3 * j) + "," + std::to_string(100 + 2 * j) + "," + std::to_string(0.5 + 0.01 * j);
    return s + "],\"face_keypoints_2d\":[]}";
  };
  put(out / "openpose" / "body25_two.json", "{\"version\":1.3,\"people\":[" + person(25, 10, "pose_keypoints_2d") + "," +
                                                person(25, 200, "pose_keypoints_2d") + "]}");
  put(out / "openpose" / "coco18_old_key.json", "{\"version\":1.1,\"people\":[" + person(18, 50, "pose_keypoints") + "]}");
  put(out / "openpose" / "no_people.json", "{\"version\":1.3,\"people\":[]}");
  put(out / "openpose" / "empty_and_one.json",
      "{\"people\":[{\"pose_keypoints_2d\":[]}," + person(25, 5, "pose_keypoints_2d") + "]}");
  // TF.js graph model (fuzz/targets/tfjs_graph.cpp's layout: 4-byte length, model.json, shards):
  // every weight kind the reader decodes and a node with each attribute kind.
  auto tfjs = [&](const std::string& name, const std::string& json_text, const std::string& shards) {
    const uint32_t n = static_cast<uint32_t>(json_text.size());
    std::string head(4, '\0');
    for (int b = 0; b < 4; ++b) head[size_t(b)] = static_cast<char>((n >> (8 * b)) & 0xFF);
    put(out / "tfjs_graph" / name, head + json_text + shards);
  };
  const std::string manifest =
      R"({"format":"graph-model","generatedBy":"2.x","convertedBy":"fuzz_make_seeds",)"
      R"("modelTopology":{"node":[{"name":"input","op":"Placeholder","attr":{"dtype":{"type":"DT_INT32"},)"
      R"("shape":{"shape":{"dim":[{"size":"1"},{"size":"-1"}]}}}},)"
      R"({"name":"conv","op":"_FusedConv2D","input":["input","w:0","^input"],"attr":{"padding":{"s":"U0FNRQ=="},)"
      R"("strides":{"list":{"i":["1","2","2","1"]}},"epsilon":{"f":0.001},"T":{"type":"DT_FLOAT"},)"
      R"("fused_ops":{"list":{"s":["Qmlhc0FkZA=="]}},"use_cudnn_on_gpu":{"b":true}}}]},)"
      R"("signature":{"inputs":{"input:0":{"name":"input:0"}},"outputs":{"Identity:0":{"name":"Identity:0"}}},)"
      R"("weightsManifest":[{"paths":["group1-shard1of1.bin"],"weights":[)"
      R"({"name":"f32","shape":[2],"dtype":"float32"},{"name":"i32","shape":[3],"dtype":"int32"},)"
      R"({"name":"b","shape":[2],"dtype":"bool"},)"
      R"({"name":"f16","shape":[2,1],"dtype":"float32","quantization":{"dtype":"float16","original_dtype":"float32"}},)"
      R"({"name":"u8","shape":[3],"dtype":"float32","quantization":{"dtype":"uint8","scale":0.5,"min":-1.0}},)"
      R"({"name":"u16","shape":[2],"dtype":"int32","quantization":{"dtype":"uint16","scale":0.25,"min":1.0}}]}]})";
  auto raw = [](const auto& v) { return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0])); };
  tfjs("every_kind", manifest,
       raw(std::vector<float>{1.5f, -2.f}) + raw(std::vector<int32_t>{7, -8, 9}) + std::string("\x01\x00", 2) +
           raw(std::vector<uint16_t>{0x3C00, 0xC000}) + raw(std::vector<uint8_t>{0, 3, 255}) + raw(std::vector<uint16_t>{2, 5}));
  tfjs("empty_graph", R"({"format":"graph-model","modelTopology":{"node":[]},"weightsManifest":[]})", "");
  // Datasets: a small labelled set through each dataset writer; fuzz/targets/datasets.cpp takes a
  // first byte that picks the reader, coco.cpp the JSON alone.
  auto ann = smplcap::data::Annotations::zeros(3);
  ann.dataset = "fuzz";
  ann.image_paths = {"a.jpg", "b/c.jpg", "d.png"};
  ann.keypoints2d = torch::rand({3, 19, 3}) * 100;
  ann.keypoints2d.select(2, 2).fill_(1);
  ann.keypoints3d = torch::rand({3, 19, 4});
  ann.keypoints3d.select(2, 3).fill_(1);
  ann.pose = torch::randn({3, 72}) * 0.1;
  ann.betas = torch::randn({3, 10});
  ann.center = torch::rand({3, 2}) * 100;
  ann.scale = torch::rand({3}) + 0.5;
  ann.has_2d.fill_(true);
  ann.has_3d.fill_(true);
  ann.has_smpl.fill_(true);
  const fs::path tmp = out / "tmp";
  fs::create_directories(tmp);
  smplcap::data::write_coco(ann, (out / "coco" / "three.json").string(), {640, 480, 320, 240, 100, 100});
  put(out / "coco" / "crowd_and_empty.json",
      R"({"images":[{"id":1,"file_name":"x.jpg","width":10,"height":10}],"annotations":[)"
      R"({"id":1,"image_id":1,"category_id":1,"iscrowd":1,"num_keypoints":0,"bbox":[0,0,5,5],"keypoints":[]},)"
      R"({"id":2,"image_id":1,"category_id":1,"iscrowd":0,"num_keypoints":1,"bbox":[1,1,4,4],)"
      R"("keypoints":[1,2,2,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]}],)"
      R"("categories":[{"id":1,"name":"person"}]})");
  auto dataset_seed = [&](const std::string& name, uint8_t which, const fs::path& file) {
    put(out / "datasets" / name, std::string(1, char(which)) + slurp(file));
  };
  smplcap::data::write_lsp(ann, (tmp / "lsp.mat").string(), false);
  dataset_seed("lsp", 0, tmp / "lsp.mat");
  smplcap::data::write_lsp(ann, (tmp / "lsp_ext.mat").string(), true);
  dataset_seed("lsp_ext", 0, tmp / "lsp_ext.mat");
  smplcap::data::write_mpii_h5(ann, (tmp / "mpii.h5").string());
  dataset_seed("mpii_h5", 1, tmp / "mpii.h5");
  dataset_seed("mpii_release_like", 2, out / "mat" / "struct.mat");
  smplcap::data::write_spin_npz(ann, (tmp / "spin.npz").string());
  dataset_seed("spin", 3, tmp / "spin.npz");
  smplcap::data::write_h36m_h5(ann, (tmp / "h36m.h5").string());
  dataset_seed("h36m", 4, tmp / "h36m.h5");
  std::string calib = "Skeletool Camera Calibration File V1.0\n";
  for (int c = 0; c < 2; ++c)
    calib += "name          " + std::to_string(c) +
             "\n  sensor      10 10\n  size        2048 2048\n  animated    0\n"
             "  intrinsic   1500 0 1024 0 0 1500 1024 0 0 0 1 0 0 0 0 1\n"
             "  extrinsic   1 0 0 0 0 1 0 0 0 0 1 3000 0 0 0 1\n  radial      0\n";
  put(tmp / "camera.calibration", calib);
  dataset_seed("calibration", 5, tmp / "camera.calibration");
  smplcap::data::MocapSet mocap;
  mocap.source = "fuzz";
  mocap.pose = torch::randn({4, 72}) * 0.1;
  mocap.betas = torch::randn({4, 10});
  smplcap::data::write_mocap(mocap, (tmp / "mocap.npz").string());
  dataset_seed("mocap_npz", 6, tmp / "mocap.npz");
  smplcap::data::write_mocap(mocap, (tmp / "mocap.h5").string());
  dataset_seed("mocap_h5", 7, tmp / "mocap.h5");

  // Training configs: the defaults as config_to_yaml writes them (tools/fuzz.sh adds configs/*.yaml).
  put(out / "config" / "defaults.yaml", smplcap::train::config_to_yaml(smplcap::train::parse_config("")));

  // Weights and checkpoints (fuzz/targets/checkpoint.cpp: first byte 0 .pth, 1 .npz, 2 checkpoint).
  smplcap::nets::StateDict sd = {{"conv1.weight", torch::randn({2, 3, 1, 1})}, {"bn1.running_mean", torch::zeros({2})},
                                 {"bn1.num_batches_tracked", torch::tensor(int64_t(3))}};
  smplcap::nets::save_state_dict((tmp / "weights.pt").string(), sd);
  put(out / "checkpoint" / "state_dict_archive", std::string(1, '\0') + slurp(tmp / "weights.pt"));
  smplcap::nets::save_state_dict((tmp / "weights.npz").string(), sd);
  put(out / "checkpoint" / "state_dict_npz", std::string(1, '\1') + slurp(tmp / "weights.npz"));
  {
    // The checkpoint's header records without the (large) generator: what read_checkpoint_info reads.
    torch::serialize::OutputArchive ar;
    ar.write("format", c10::IValue(std::string("smplcap-hmr-checkpoint")));
    ar.write("format_version", c10::IValue(smplcap::nets::kCheckpointVersion));
    ar.write("hmr_options", c10::IValue(smplcap::nets::hmr_options_to_json(smplcap::nets::HmrOptions().depth(18))));
    ar.write("epoch", c10::IValue(int64_t(2)));
    ar.write("step", c10::IValue(int64_t(40)));
    ar.write("extra", c10::IValue(std::string("{}")));
    ar.write("discriminator_options", c10::IValue(std::string(
        R"({"num_joints":23,"num_betas":10,"joint_hidden":32,"pose_hidden":1024,"sigmoid":false})")));
    ar.save_to((tmp / "header.pt").string());
    put(out / "checkpoint" / "checkpoint_header", std::string(1, '\2') + slurp(tmp / "header.pt"));
  }
  fs::remove_all(tmp);
  return 0;
}
