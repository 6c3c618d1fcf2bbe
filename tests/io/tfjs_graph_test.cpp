// SPDX-License-Identifier: BSD-3-Clause
// TF.js graph-model reader: weight decoding (float32, int32, bool, float16, uint8/uint16 affine) against
// hand-computed values, shard concatenation, attributes, and the FormatErrors of malformed files.
#include "smplcap/io/tfjs_graph.h"

#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "smplcap/core/error.h"
#include "test_util.h"

using namespace smplcap;
using nlohmann::json;

namespace {

template <typename T>
std::string bytes_of(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

json weight(const std::string& name, std::vector<int64_t> shape, const std::string& dtype) {
  return {{"name", name}, {"shape", shape}, {"dtype", dtype}};
}

json model(const json& weights, const json& nodes = json::array()) {
  return {{"format", "graph-model"},
          {"modelTopology", {{"node", nodes}}},
          {"weightsManifest", json::array({{{"paths", {"w.bin"}}, {"weights", weights}}})}};
}

// The FormatError's message, or "" when none was thrown.
std::string format_error(const std::string& text, const std::string& bytes) {
  try {
    io::parse_tfjs_graph(text, bytes, "m.json");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(TfjsGraph, HalfToFloat) {
  EXPECT_EQ(io::half_to_float(0x3C00), 1.0f);
  EXPECT_EQ(io::half_to_float(0xC000), -2.0f);
  EXPECT_EQ(io::half_to_float(0x7BFF), 65504.0f);
  EXPECT_EQ(io::half_to_float(0x3555), 0.333251953125f);
  EXPECT_EQ(io::half_to_float(0x0001), std::ldexp(1.0f, -24));  // smallest subnormal
  EXPECT_EQ(io::half_to_float(0x03FF), 1023 * std::ldexp(1.0f, -24));
  EXPECT_EQ(io::half_to_float(0x8000), -0.0f);
  EXPECT_TRUE(std::isinf(io::half_to_float(0x7C00)));
  EXPECT_TRUE(std::isnan(io::half_to_float(0x7E00)));
}

TEST(TfjsGraph, DecodesEveryWeightKind) {
  json w = json::array();
  w.push_back(weight("f32", {2}, "float32"));
  w.push_back(weight("i32", {3}, "int32"));
  w.push_back(weight("b", {2}, "bool"));
  auto h = weight("f16", {2, 1}, "float32");
  h["quantization"] = {{"dtype", "float16"}, {"original_dtype", "float32"}};
  w.push_back(h);
  auto q8 = weight("u8", {3}, "float32");
  q8["quantization"] = {{"dtype", "uint8"}, {"scale", 0.5}, {"min", -1.0}};
  w.push_back(q8);
  auto q16 = weight("u16", {2}, "int32");
  q16["quantization"] = {{"dtype", "uint16"}, {"scale", 0.25}, {"min", 1.0}};
  w.push_back(q16);
  std::string bytes = bytes_of(std::vector<float>{1.5f, -2.f}) + bytes_of(std::vector<int32_t>{7, -8, 9}) +
                      std::string("\x01\x00", 2) + bytes_of(std::vector<uint16_t>{0x3C00, 0xC000}) +
                      bytes_of(std::vector<uint8_t>{0, 3, 255}) + bytes_of(std::vector<uint16_t>{2, 5});
  json nodes = json::array({{{"name", "x"}, {"op", "Placeholder"},
                             {"attr", {{"dtype", {{"type", "DT_INT32"}}},
                                       {"padding", {{"s", "U0FNRQ=="}}},
                                       {"strides", {{"list", {{"i", {"1", "2", "2", "1"}}}}}},
                                       {"shape", {{"shape", {{"dim", {{{"size", "1"}}, {{"size", "-1"}}}}}}}}}}}});
  auto g = io::parse_tfjs_graph(model(w, nodes).dump(), bytes, "m.json");
  EXPECT_TRUE(torch::equal(g.weights.at("f32"), torch::tensor({1.5f, -2.f})));
  EXPECT_TRUE(torch::equal(g.weights.at("i32"), torch::tensor({7, -8, 9}, torch::kInt32)));
  EXPECT_TRUE(torch::equal(g.weights.at("b"), torch::tensor({true, false})));
  EXPECT_TRUE(torch::equal(g.weights.at("f16"), torch::tensor({{1.f}, {-2.f}})));
  EXPECT_TRUE(torch::equal(g.weights.at("u8"), torch::tensor({-1.f, 0.5f, 126.5f})));
  // uint16 → int32: Math.round(q·scale + min): 2·0.25 + 1 = 1.5 → 2, 5·0.25 + 1 = 2.25 → 2.
  EXPECT_TRUE(torch::equal(g.weights.at("u16"), torch::tensor({2, 2}, torch::kInt32)));
  ASSERT_EQ(g.nodes.size(), 1u);
  const auto& n = g.nodes[0];
  EXPECT_EQ(n.find("padding")->s, "SAME");
  EXPECT_EQ(n.find("strides")->list_i, (std::vector<int64_t>{1, 2, 2, 1}));
  EXPECT_EQ(n.find("shape")->shape, (std::vector<int64_t>{1, -1}));
  EXPECT_EQ(n.find("dtype")->type, "DT_INT32");
  EXPECT_EQ(g.weight_bytes, static_cast<int64_t>(bytes.size()));
}

TEST(TfjsGraph, ConcatenatesShardsInOrder) {
  const auto dir = smplcap::testing::temp_dir("tfjs_shards");
  json m = {{"format", "graph-model"},
            {"modelTopology", {{"node", json::array()}}},
            {"weightsManifest", json::array({{{"paths", {"a.bin", "b.bin"}}, {"weights", json::array({weight("w", {3}, "float32")})}}})}};
  std::ofstream(dir + "/model.json") << m.dump();
  const std::string all = bytes_of(std::vector<float>{1.f, 2.f, 3.f});
  std::ofstream(dir + "/a.bin", std::ios::binary) << all.substr(0, 5);  // a shard boundary inside a value
  std::ofstream(dir + "/b.bin", std::ios::binary) << all.substr(5);
  auto g = io::read_tfjs_graph(dir + "/model.json");
  EXPECT_TRUE(torch::equal(g.weights.at("w"), torch::tensor({1.f, 2.f, 3.f})));
  std::filesystem::remove(dir + "/b.bin");
  EXPECT_THROW(io::read_tfjs_graph(dir + "/model.json"), IoError);
}

TEST(TfjsGraph, ValuesOfAnotherJsonTypeAreFormatErrors) {
  // fuzz_tfjs_graph (fuzz/regressions/tfjs_graph/): {"format": 444} let nlohmann's type_error
  // ("type must be string, but is number") escape parse_tfjs_graph.
  for (const char* text : {R"({"format": 444})", R"({"modelTopology": {"node": [{"name": 7}]}})"}) {
    const std::string e = format_error(text, "");
    EXPECT_NE(e.find("m.json: "), std::string::npos) << text << ": " << e;
  }
}

TEST(TfjsGraph, EmptyWeightsDecodeToEmptyTensors) {
  // fuzz_tfjs_graph (fuzz/regressions/tfjs_graph/empty_float32_weight.bin, CI run of 2026-12-22):
  // a float32 weight of shape [0] passed the null data pointer of an empty tensor to memcpy (UBSan).
  std::ifstream in(std::string(SMPLCAP_SAMPLES) + "/../../fuzz/regressions/tfjs_graph/empty_float32_weight.bin",
                   std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(all.size(), 4u);
  uint32_t n = 0;
  std::memcpy(&n, all.data(), 4);
  ASSERT_EQ(all.size(), 4u + n);
  auto g = io::parse_tfjs_graph(all.substr(4), "", "m.json");
  EXPECT_EQ(g.weights.at("e").sizes(), (std::vector<int64_t>{0}));
  EXPECT_EQ(g.weights.at("f").sizes(), (std::vector<int64_t>{2, 0}));
  EXPECT_EQ(g.weights.at("f").scalar_type(), torch::kInt32);
  // An empty weight whose strides would not fit int64 is refused.
  const std::string e = format_error(model(json::array({weight("h", {0, 100000000000000000, 100000000000000000}, "float32")})).dump(), "");
  EXPECT_NE(e.find("shape too large"), std::string::npos) << e;
}

TEST(TfjsGraph, ErrorsNameTheFileAndTheWeight) {
  const std::string four = bytes_of(std::vector<float>{1.f});
  // Manifest longer and shorter than the shards.
  auto e = format_error(model(json::array({weight("w", {2}, "float32")})).dump(), four);
  EXPECT_NE(e.find("m.json"), std::string::npos) << e;
  EXPECT_NE(e.find("'w'"), std::string::npos) << e;
  e = format_error(model(json::array({weight("w", {1}, "float32")})).dump(), four + four);
  EXPECT_NE(e.find("describes 4 bytes"), std::string::npos) << e;
  // Unknown dtype and quantisation.
  e = format_error(model(json::array({weight("s", {1}, "string")})).dump(), four);
  EXPECT_NE(e.find("'s'"), std::string::npos) << e;
  EXPECT_NE(e.find("string"), std::string::npos) << e;
  auto q = weight("q", {1}, "float32");
  q["quantization"] = {{"dtype", "int4"}};
  e = format_error(model(json::array({q})).dump(), four);
  EXPECT_NE(e.find("'q'"), std::string::npos) << e;
  EXPECT_NE(e.find("int4"), std::string::npos) << e;
  auto q2 = weight("q2", {1}, "float32");
  q2["quantization"] = {{"dtype", "uint8"}};  // no scale/min
  EXPECT_NE(format_error(model(json::array({q2})).dump(), std::string(1, '\0')).find("scale"), std::string::npos);
  // A huge declared shape is refused before anything is allocated.
  e = format_error(model(json::array({weight("big", {1 << 30, 1 << 30, 1 << 30}, "float32")})).dump(), four);
  EXPECT_NE(e.find("'big'"), std::string::npos) << e;
  EXPECT_NE(format_error(model(json::array({weight("neg", {-1}, "float32")})).dump(), four).find("'neg'"), std::string::npos);
  // Malformed JSON and structure.
  EXPECT_NE(format_error("{\"modelTopology\": [", "").find("not valid JSON"), std::string::npos);
  EXPECT_NE(format_error("{\"format\": \"graph-model\"}", "").find("modelTopology"), std::string::npos);
  EXPECT_NE(format_error("{\"format\": \"layers-model\", \"modelTopology\": {}}", "").find("layers"), std::string::npos);
  json bad_node = model(json::array(), json::array({{{"name", "n"}}}));
  e = format_error(bad_node.dump(), "");
  EXPECT_NE(e.find("'n'"), std::string::npos) << e;
  EXPECT_NE(e.find("no op"), std::string::npos) << e;
  json bad_attr = model(json::array(), json::array({{{"name", "n"}, {"op", "Mul"}, {"attr", {{"a", {{"i", "x1"}}}}}}}));
  e = format_error(bad_attr.dump(), "");
  EXPECT_NE(e.find("attribute 'a'"), std::string::npos) << e;
  json bad_b64 = model(json::array(), json::array({{{"name", "n"}, {"op", "Mul"}, {"attr", {{"a", {{"s", "@@"}}}}}}}));
  EXPECT_NE(format_error(bad_b64.dump(), "").find("base64"), std::string::npos);
}
