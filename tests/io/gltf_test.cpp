// SPDX-License-Identifier: BSD-3-Clause
// glTF binary writer (io/gltf.h): the GLB container (header, chunk lengths and 4-byte alignment),
// the JSON it declares against the arrays given (counts, bounds, byte lengths), the binary data read
// back through the declared accessors, and the errors of inconsistent scenes. The Khronos validator
// and three.js check the files smplcap exports in python/tests/test_export.py.
#include "smplcap/io/gltf.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <string>

#include "smplcap/core/error.h"

using namespace smplcap;
using namespace smplcap::io;

namespace {
uint32_t u32(const std::string& s, size_t at) {
  uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

// Two bones, one triangle skinned to both, two keys.
GltfScene two_bones() {
  GltfScene s;
  s.nodes = {{"root", -1, {{0, 1, 0}}, {{0, 0, 0, 1}}}, {"tip", 0, {{0, 0.5f, 0}}, {{0, 0, 0, 1}}}};
  s.mesh.positions = {0, 1, 0, 0.1f, 1.5f, 0, -0.1f, 1.5f, 0.2f};
  s.mesh.indices = {0, 1, 2};
  s.mesh.joints = {0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0};
  s.mesh.weights = {1, 0, 0, 0, 0.25f, 0.75f, 0, 0, 0.5f, 0.5f, 0, 0};
  s.skin_joints = {0, 1};
  s.inverse_bind_matrices = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1,     // module-deps: not a joint table (matrices)
                             1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1.5f, 0, 1};  // module-deps: not a joint table (matrices)
  s.times = {0, 0.5f};
  s.channels = {{1, "rotation", {0, 0, 0, 1, 0, 0, 0.70710677f, 0.70710677f}}, {0, "translation", {0, 1, 0, 1, 1, 0}}};
  return s;
}
}  // namespace

TEST(Gltf, GlbContainerAndAccessorsMatchTheArrays) {
  const GltfScene s = two_bones();
  const std::string b = format_glb(s);
  ASSERT_GE(b.size(), 28u);
  EXPECT_EQ(u32(b, 0), 0x46546C67u);  // "glTF"
  EXPECT_EQ(u32(b, 4), 2u);
  EXPECT_EQ(u32(b, 8), b.size());
  const uint32_t jlen = u32(b, 12);
  EXPECT_EQ(u32(b, 16), 0x4E4F534Au);
  EXPECT_EQ(jlen % 4, 0u);
  const auto j = nlohmann::json::parse(b.substr(20, jlen));
  const size_t bin_at = 20 + jlen;
  const uint32_t blen = u32(b, bin_at);
  EXPECT_EQ(u32(b, bin_at + 4), 0x004E4942u);
  EXPECT_EQ(blen % 4, 0u);
  EXPECT_EQ(bin_at + 8 + blen, b.size());
  EXPECT_EQ(j["buffers"][0]["byteLength"].get<uint32_t>(), blen);
  EXPECT_EQ(j["asset"]["version"], "2.0");
  // Nodes: the skeleton, then the mesh node as a scene root; children from the parents.
  ASSERT_EQ(j["nodes"].size(), 3u);
  EXPECT_EQ(j["nodes"][0]["children"], nlohmann::json::array({1}));
  EXPECT_EQ(j["nodes"][2]["mesh"], 0);
  EXPECT_EQ(j["scenes"][0]["nodes"], nlohmann::json::array({0, 2}));
  EXPECT_EQ(j["skins"][0]["joints"], nlohmann::json::array({0, 1}));
  // Every accessor: its view lies in the buffer, is 4-byte aligned and as long as count × element.
  const std::string bin = b.substr(bin_at + 8, blen);
  auto floats = [&](int acc) {
    const auto& a = j["accessors"][acc];
    const auto& v = j["bufferViews"][a["bufferView"].get<int>()];
    std::vector<float> out(v["byteLength"].get<size_t>() / 4);
    std::memcpy(out.data(), bin.data() + v["byteOffset"].get<size_t>(), out.size() * 4);
    return out;
  };
  for (const auto& v : j["bufferViews"]) {
    EXPECT_EQ(v["byteOffset"].get<size_t>() % 4, 0u);
    EXPECT_LE(v["byteOffset"].get<size_t>() + v["byteLength"].get<size_t>(), blen);
  }
  const auto& prim = j["meshes"][0]["primitives"][0];
  const int pos = prim["attributes"]["POSITION"];
  EXPECT_EQ(j["accessors"][pos]["count"], 3);
  EXPECT_EQ(j["accessors"][pos]["min"], nlohmann::json::array({-0.1f, 1.0f, 0.0f}));
  EXPECT_EQ(j["accessors"][pos]["max"], nlohmann::json::array({0.1f, 1.5f, 0.2f}));
  EXPECT_EQ(floats(pos), s.mesh.positions);
  EXPECT_EQ(floats(prim["attributes"]["WEIGHTS_0"]), s.mesh.weights);
  EXPECT_EQ(j["accessors"][prim["attributes"]["JOINTS_0"].get<int>()]["componentType"], 5123);
  EXPECT_EQ(j["accessors"][prim["indices"].get<int>()]["componentType"], 5125);
  EXPECT_EQ(floats(j["skins"][0]["inverseBindMatrices"]), s.inverse_bind_matrices);
  // The animation: one clock (with its bounds), one LINEAR sampler per channel.
  const auto& an = j["animations"][0];
  ASSERT_EQ(an["channels"].size(), 2u);
  EXPECT_EQ(an["channels"][0]["target"]["node"], 1);
  EXPECT_EQ(an["channels"][0]["target"]["path"], "rotation");
  const int in = an["samplers"][0]["input"];
  EXPECT_EQ(j["accessors"][in]["max"], nlohmann::json::array({0.5f}));
  EXPECT_EQ(an["samplers"][1]["input"], in);
  EXPECT_EQ(floats(an["samplers"][0]["output"].get<int>()), s.channels[0].values);
  EXPECT_EQ(an["samplers"][0]["interpolation"], "LINEAR");
}

TEST(Gltf, InconsistentScenesAreRefused) {
  auto refused = [](GltfScene s, const char* what) {
    try {
      (void)format_glb(s);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  GltfScene s = two_bones();
  s.nodes[0].parent = 1;
  refused(s, "parents must come before");
  s = two_bones();
  s.mesh.weights.pop_back();
  refused(s, "joints and weights should be N·4");
  s = two_bones();
  s.mesh.joints[4] = 7;
  refused(s, "is not a skin joint");
  s = two_bones();
  s.mesh.indices[2] = 3;
  refused(s, "out of range");
  s = two_bones();
  s.times = {0.5f, 0.5f};
  refused(s, "times must increase");
  s = two_bones();
  s.channels[0].path = "scale";
  refused(s, "rotation, translation or weights");
  s = two_bones();
  s.channels[1].values.pop_back();
  refused(s, "should have 6 values");
  s = two_bones();
  s.inverse_bind_matrices.resize(16);
  refused(s, "16 floats per skin joint");
}
