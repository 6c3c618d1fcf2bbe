// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// glTF 2.0 binary (.glb) writing from plain arrays: one skinned triangle mesh, its skeleton of
/// nodes, the skin (joints, inverse bind matrices) and one animation of node rotations and
/// translations on a shared clock. A file format only: it knows no body model (mocap/export.h
/// assembles SMPL's mesh, skin and motion into a GltfScene).
///
/// Layout written (glTF 2.0 §5): one buffer (the GLB's BIN chunk), one bufferView per accessor
/// (offsets 4-byte aligned), accessors with min/max where the spec requires them (POSITION and
/// animation inputs), JOINTS_0 as UNSIGNED_SHORT VEC4, WEIGHTS_0 FLOAT VEC4, indices UNSIGNED_INT,
/// inverse bind matrices FLOAT MAT4 (column-major), morph targets FLOAT VEC3 (with min/max), one
/// PBR material of a base colour, animation samplers LINEAR (slerp for rotations). Node 0.. are the skeleton (parents before children), then
/// the mesh node (a scene root without a transform, as the spec asks of skinned meshes). Units are
/// the caller's (glTF means metres, y up).
///
/// Example:
/// \code
///   smplcap::io::GltfScene s;
///   s.nodes = {{"root", -1, {0, 1, 0}}, {"tip", 0, {0, 0.5f, 0}}};
///   s.mesh.positions = {...};  s.mesh.indices = {...};  s.mesh.joints = {...};  s.mesh.weights = {...};
///   s.skin_joints = {0, 1};  s.inverse_bind_matrices = {...};  // 16 floats per joint
///   s.times = {0, 1 / 30.f};  s.channels = {{0, "rotation", {0, 0, 0, 1, 0, 0, 0, 1}}};
///   smplcap::io::write_glb(s, "out.glb");
/// \endcode
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::io {

/// A node of the skeleton: its parent (index into GltfScene::nodes, -1 = a scene root) and its rest
/// transform relative to the parent.
struct GltfNode {
  std::string name;
  int parent = -1;
  std::array<float, 3> translation{{0, 0, 0}};
  std::array<float, 4> rotation{{0, 0, 0, 1}};  ///< quaternion x, y, z, w
};

/// One skinned triangle mesh (flat arrays, N vertices, F triangles).
struct GltfMesh {
  std::string name = "mesh";
  std::vector<float> positions;   ///< [N·3]
  std::vector<float> normals;     ///< [N·3] unit length, or empty
  std::vector<uint32_t> indices;  ///< [F·3]
  std::vector<uint16_t> joints;   ///< [N·4] indices into GltfScene::skin_joints
  std::vector<float> weights;     ///< [N·4] each row sums to 1
  std::array<float, 4> color{{0.55f, 0.75f, 0.95f, 1.0f}};  ///< base colour, linear RGBA
  /// Morph targets: per target N·3 position displacements (added before skinning, glTF §3.7.2.2),
  /// animated by a "weights" channel.
  std::vector<std::vector<float>> morph_targets;
};

/// An animated property of a node over GltfScene::times.
struct GltfChannel {
  int node = 0;               ///< a skeleton node; ignored for "weights" (the mesh node)
  /// "rotation" (4 floats per key, x y z w), "translation" (3) or "weights" (one per morph target)
  std::string path;
  std::vector<float> values;  ///< [K·4], [K·3] or [K·M], K = times.size(), M morph targets
};

struct GltfScene {
  std::vector<GltfNode> nodes;
  GltfMesh mesh;                            ///< no positions = no mesh (skeleton and animation only)
  std::vector<int> skin_joints;             ///< node index of each skin joint
  std::vector<float> inverse_bind_matrices;  ///< [J·16] column-major, J = skin_joints.size()
  std::string animation_name = "motion";
  std::vector<float> times;                 ///< [K] seconds, increasing (empty = no animation)
  std::vector<GltfChannel> channels;
  std::string generator = "smplcap";
  /// Checks sizes and indices; ConfigError naming `what` and the field otherwise.
  void validate(const std::string& what) const;
};

/// The .glb bytes of `scene` (validate() first).
std::string format_glb(const GltfScene& scene);
/// Writes `scene` to `path` atomically.
void write_glb(const GltfScene& scene, const std::string& path);

}  // namespace smplcap::io
