// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/io/gltf.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"

namespace smplcap::io {

namespace {
constexpr int kFloat = 5126, kUShort = 5123, kUInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

struct Builder {
  std::string bin;
  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();

  // One bufferView + accessor over `count` elements of `type` from raw bytes; returns the accessor.
  int add(const void* data, size_t bytes, int component, const char* type, size_t count, int target,
          const nlohmann::json& min = nullptr, const nlohmann::json& max = nullptr) {
    while (bin.size() % 4) bin.push_back('\0');
    nlohmann::json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(v);
    nlohmann::json a = {{"bufferView", views.size() - 1}, {"componentType", component}, {"count", count}, {"type", type}};
    if (!min.is_null()) a["min"] = min;
    if (!max.is_null()) a["max"] = max;
    accessors.push_back(a);
    return static_cast<int>(accessors.size() - 1);
  }
  int floats(const std::vector<float>& x, const char* type, int width, int target, bool bounds) {
    nlohmann::json mn = nullptr, mx = nullptr;
    if (bounds) {
      std::vector<float> lo(static_cast<size_t>(width), std::numeric_limits<float>::infinity()),
          hi(static_cast<size_t>(width), -std::numeric_limits<float>::infinity());
      for (size_t i = 0; i < x.size(); ++i) {
        lo[i % width] = std::min(lo[i % width], x[i]);
        hi[i % width] = std::max(hi[i % width], x[i]);
      }
      mn = lo;
      mx = hi;
    }
    return add(x.data(), x.size() * sizeof(float), kFloat, type, x.size() / static_cast<size_t>(width), target, mn, mx);
  }
};

void put_u32(std::string& s, uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);  // GLB is little-endian, as every platform smplcap builds on
  s.append(b, 4);
}
}  // namespace

void GltfScene::validate(const std::string& what) const {
  const int n = static_cast<int>(nodes.size());
  SMPLCAP_CHECK(n > 0, ConfigError, what, ": a glTF scene needs at least one node");
  for (int i = 0; i < n; ++i) {
    const auto& nd = nodes[static_cast<size_t>(i)];
    SMPLCAP_CHECK(nd.parent >= -1 && nd.parent < i, ConfigError, what, ": node ", i, " (", nd.name, ") has parent ",
                  nd.parent, "; parents must come before their children");
    for (float x : nd.translation) SMPLCAP_CHECK(std::isfinite(x), ConfigError, what, ": node ", nd.name, " translation is not finite");
  }
  const size_t nv = mesh.positions.size() / 3;
  if (!mesh.positions.empty()) {
    SMPLCAP_CHECK(mesh.positions.size() % 3 == 0, ConfigError, what, ": mesh positions should be N·3 floats");
    SMPLCAP_CHECK(mesh.normals.empty() || mesh.normals.size() == nv * 3, ConfigError, what, ": mesh normals should be N·3 floats");
    SMPLCAP_CHECK(!mesh.indices.empty() && mesh.indices.size() % 3 == 0, ConfigError, what, ": mesh indices should be F·3");
    for (uint32_t i : mesh.indices) SMPLCAP_CHECK(i < nv, ConfigError, what, ": mesh index ", i, " out of range (", nv, " vertices)");
    SMPLCAP_CHECK(mesh.joints.size() == nv * 4 && mesh.weights.size() == nv * 4, ConfigError, what,
                  ": mesh joints and weights should be N·4 (N = ", nv, "), got ", mesh.joints.size(), " and ",
                  mesh.weights.size());
    for (uint16_t j : mesh.joints)
      SMPLCAP_CHECK(j < skin_joints.size(), ConfigError, what, ": mesh joint ", j, " is not a skin joint (", skin_joints.size(), ")");
    for (float x : mesh.positions) SMPLCAP_CHECK(std::isfinite(x), ConfigError, what, ": mesh positions are not finite");
    for (size_t t = 0; t < mesh.morph_targets.size(); ++t) {
      SMPLCAP_CHECK(mesh.morph_targets[t].size() == nv * 3, ConfigError, what, ": morph target ", t, " should be N·3 floats (N = ",
                    nv, "), got ", mesh.morph_targets[t].size());
      for (float x : mesh.morph_targets[t]) SMPLCAP_CHECK(std::isfinite(x), ConfigError, what, ": morph target ", t, " is not finite");
    }
    SMPLCAP_CHECK(!skin_joints.empty(), ConfigError, what, ": a skinned mesh needs skin joints");
  }
  for (int j : skin_joints) SMPLCAP_CHECK(j >= 0 && j < n, ConfigError, what, ": skin joint node ", j, " out of range");
  SMPLCAP_CHECK(inverse_bind_matrices.size() == skin_joints.size() * 16, ConfigError, what,
                ": inverse_bind_matrices should be 16 floats per skin joint (", skin_joints.size(), "), got ",
                inverse_bind_matrices.size());
  for (size_t k = 1; k < times.size(); ++k)
    SMPLCAP_CHECK(times[k] > times[k - 1], ConfigError, what, ": animation times must increase (key ", k, ")");
  SMPLCAP_CHECK(times.empty() || times[0] >= 0, ConfigError, what, ": animation times must not be negative");
  for (const auto& c : channels) {
    SMPLCAP_CHECK(c.path == "weights" || (c.node >= 0 && c.node < n), ConfigError, what, ": animation channel node ", c.node,
                  " out of range");
    const size_t w = c.path == "rotation" ? 4 : c.path == "translation" ? 3 : c.path == "weights" ? mesh.morph_targets.size() : 0;
    SMPLCAP_CHECK(c.path == "rotation" || c.path == "translation" || c.path == "weights", ConfigError, what,
                  ": animation channel path should be rotation, translation or weights, got \"", c.path, "\"");
    SMPLCAP_CHECK(c.path != "weights" || (w > 0 && !mesh.positions.empty()), ConfigError, what,
                  ": a weights channel needs a mesh with morph targets");
    SMPLCAP_CHECK(c.values.size() == w * times.size(), ConfigError, what, ": channel ", c.path, " of node ", c.node,
                  " should have ", w * times.size(), " values, got ", c.values.size());
    for (float x : c.values) SMPLCAP_CHECK(std::isfinite(x), ConfigError, what, ": animation values are not finite");
  }
}

std::string format_glb(const GltfScene& s) {
  s.validate("glTF export");
  Builder b;
  nlohmann::json nodes = nlohmann::json::array();
  std::vector<std::vector<int>> children(s.nodes.size());
  std::vector<int> roots;
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    if (s.nodes[i].parent < 0) roots.push_back(static_cast<int>(i));
    else children[static_cast<size_t>(s.nodes[i].parent)].push_back(static_cast<int>(i));
  }
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    const auto& nd = s.nodes[i];
    nlohmann::json j = {{"name", nd.name}, {"translation", nd.translation}};
    if (!(nd.rotation[0] == 0 && nd.rotation[1] == 0 && nd.rotation[2] == 0 && nd.rotation[3] == 1)) j["rotation"] = nd.rotation;
    if (!children[i].empty()) j["children"] = children[i];
    nodes.push_back(j);
  }
  nlohmann::json doc = {{"asset", {{"version", "2.0"}, {"generator", s.generator}}}};
  if (!s.mesh.positions.empty()) {
    const auto& m = s.mesh;
    nlohmann::json attr;
    attr["POSITION"] = b.floats(m.positions, "VEC3", 3, kArrayBuffer, true);
    if (!m.normals.empty()) attr["NORMAL"] = b.floats(m.normals, "VEC3", 3, kArrayBuffer, false);
    attr["JOINTS_0"] = b.add(m.joints.data(), m.joints.size() * 2, kUShort, "VEC4", m.joints.size() / 4, kArrayBuffer);
    attr["WEIGHTS_0"] = b.floats(m.weights, "VEC4", 4, kArrayBuffer, false);
    const int idx = b.add(m.indices.data(), m.indices.size() * 4, kUInt, "SCALAR", m.indices.size(), kElementArrayBuffer);
    nlohmann::json targets = nlohmann::json::array();
    for (const auto& t : m.morph_targets) targets.push_back({{"POSITION", b.floats(t, "VEC3", 3, kArrayBuffer, true)}});
    doc["materials"] = {{{"name", "body"},
                         {"pbrMetallicRoughness", {{"baseColorFactor", m.color}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.8}}},
                         {"doubleSided", true}}};
    nlohmann::json prim = {{"attributes", attr}, {"indices", idx}, {"material", 0}, {"mode", 4}};
    nlohmann::json mesh = {{"name", m.name}};
    if (!targets.empty()) {
      prim["targets"] = targets;
      mesh["weights"] = std::vector<float>(m.morph_targets.size(), 0.0f);
    }
    mesh["primitives"] = nlohmann::json::array({prim});
    doc["meshes"] = nlohmann::json::array({mesh});
    const int ibm = b.floats(s.inverse_bind_matrices, "MAT4", 16, 0, false);
    nlohmann::json skin = {{"joints", s.skin_joints}, {"inverseBindMatrices", ibm}};
    if (!roots.empty()) skin["skeleton"] = roots[0];
    // json::array, not `= {skin}`: a one-element braced list of a json is a copy under clang
    // (CWG 1467) and an array under GCC.
    doc["skins"] = nlohmann::json::array({skin});
    nodes.push_back({{"name", m.name}, {"mesh", 0}, {"skin", 0}});
    roots.push_back(static_cast<int>(nodes.size() - 1));
  }
  doc["nodes"] = nodes;
  doc["scenes"] = {{{"nodes", roots}}};
  doc["scene"] = 0;
  if (!s.times.empty() && !s.channels.empty()) {
    const int in = b.floats(s.times, "SCALAR", 1, 0, true);
    nlohmann::json samplers = nlohmann::json::array(), channels = nlohmann::json::array();
    const int mesh_node = static_cast<int>(s.nodes.size());
    for (const auto& c : s.channels) {
      const bool rot = c.path == "rotation", weights = c.path == "weights";
      const int out = weights ? b.floats(c.values, "SCALAR", 1, 0, false)
                              : b.floats(c.values, rot ? "VEC4" : "VEC3", rot ? 4 : 3, 0, false);
      samplers.push_back({{"input", in}, {"output", out}, {"interpolation", "LINEAR"}});
      channels.push_back(
          {{"sampler", samplers.size() - 1}, {"target", {{"node", weights ? mesh_node : c.node}, {"path", c.path}}}});
    }
    doc["animations"] = {{{"name", s.animation_name}, {"samplers", samplers}, {"channels", channels}}};
  }
  while (b.bin.size() % 4) b.bin.push_back('\0');
  doc["buffers"] = {{{"byteLength", b.bin.size()}}};
  doc["bufferViews"] = b.views;
  doc["accessors"] = b.accessors;
  std::string json = doc.dump();
  while (json.size() % 4) json.push_back(' ');
  std::string out;
  out.reserve(12 + 8 + json.size() + 8 + b.bin.size());
  put_u32(out, 0x46546C67u);  // "glTF"
  put_u32(out, 2);
  put_u32(out, static_cast<uint32_t>(12 + 8 + json.size() + 8 + b.bin.size()));
  put_u32(out, static_cast<uint32_t>(json.size()));
  put_u32(out, 0x4E4F534Au);  // "JSON"
  out += json;
  put_u32(out, static_cast<uint32_t>(b.bin.size()));
  put_u32(out, 0x004E4942u);  // "BIN\0"
  out += b.bin;
  return out;
}

void write_glb(const GltfScene& scene, const std::string& path) { write_file_atomically(path, format_glb(scene)); }

}  // namespace smplcap::io
