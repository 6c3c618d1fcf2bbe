// SPDX-License-Identifier: BSD-3-Clause
// smplcap._smplcap.geometry: rotations and the similarity alignment (smplcap::geometry).
#include <torch/types.h>

#include "bind.h"
#include "smplcap/core/error.h"
#include "smplcap/geometry/kinematics.h"
#include "smplcap/geometry/procrustes.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::python {

void bind_geometry(py::module_& m) {
  auto g = m.def_submodule("geometry", "Rotation and alignment helpers (pure tensor functions).");
  g.def(
      "batch_rodrigues", [](py::object v) { return geometry::batch_rodrigues(to_tensor(v, "rot_vecs")); },
      py::arg("rot_vecs"), "Axis-angle [..., 3] -> rotation matrices [..., 3, 3]; stable at 0.");
  g.def(
      "rotation_matrix_to_axis_angle",
      [](py::object r) { return geometry::rotation_matrix_to_axis_angle(to_tensor(r, "rot_mats")); },
      py::arg("rot_mats"), "Rotation matrices [..., 3, 3] -> axis-angle [..., 3] (angle in [0, pi]).");
  g.def(
      "rot6d_to_rotmat", [](py::object x) { return geometry::rot6d_to_rotmat(to_tensor(x, "x")); }, py::arg("x"),
      "SPIN's 6D rotations [..., 6] (the first two columns of R) -> rotation matrices [..., 3, 3] (Gram-Schmidt).");
  g.def(
      "axis_rotation",
      [](py::object d, const std::string& axis) {
        if (axis.size() != 1) throw ConfigError("axis_rotation: the axis must be one letter X, Y or Z, got '" + axis + "'");
        return geometry::axis_rotation(to_tensor(d, "degrees"), axis[0]);
      },
      py::arg("degrees"), py::arg("axis"), "Rotations by degrees [...] about axis 'X', 'Y' or 'Z' -> [..., 3, 3] float64.");
  g.def(
      "rigid_transform",
      [](py::object R, py::object t) { return geometry::rigid_transform(to_tensor(R, "R"), to_tensor(t, "t")); },
      py::arg("R"), py::arg("t"), "Rotations [..., 3, 3] and translations [..., 3] -> rigid transforms [..., 4, 4].");
  g.def(
      "chain_transforms",
      [](py::object local, const std::vector<int64_t>& parents) {
        return geometry::chain_transforms(to_tensor(local, "local"), parents);
      },
      py::arg("local"), py::arg("parents"),
      "Global transforms of a kinematic tree: local [..., J, 4, 4], parents[j] < j (-1: a root) -> G_j = G_parent(j) @ L_j.");
  g.def(
      "euler_to_matrix",
      [](py::object d, const std::string& axes) { return geometry::euler_to_matrix(to_tensor(d, "degrees"), axes); },
      py::arg("degrees"), py::arg("axes"), "Euler angles in degrees [..., 3], intrinsic ('ZXY': Rz Rx Ry) -> [..., 3, 3] float64.");
  g.def(
      "matrix_to_euler",
      [](py::object r, const std::string& axes) { return geometry::matrix_to_euler(to_tensor(r, "rotations"), axes); },
      py::arg("rotations"), py::arg("axes"),
      "Rotation matrices [..., 3, 3] -> Euler degrees [..., 3] for three distinct axes (middle angle in [-90, 90]).");
  g.def("unwrap_euler", [](py::object d) { return geometry::unwrap_euler(to_tensor(d, "degrees")); }, py::arg("degrees"),
        "Euler angles [T, 3] (degrees) made continuous across frames (the same rotations, no 360-degree jumps).");
  g.def(
      "rotation_average",
      [](py::object R, py::object w) { return geometry::rotation_average(to_tensor(R, "rotations"), to_tensor(w, "weights")); },
      py::arg("rotations"), py::arg("weights"), "Weighted chordal L2 mean: [K, ..., 3, 3], [K] -> [..., 3, 3] float64.");
  g.def(
      "relative_rotation",
      [](py::object a, py::object b) { return geometry::relative_rotation(to_tensor(a, "a"), to_tensor(b, "b")); },
      py::arg("a"), py::arg("b"), "The rotation R minimising sum_t ||R B_t - A_t||^2 for a, b [T, 3, 3].");
  g.def(
      "procrustes_align",
      [](py::object s, py::object t) {
        auto r = geometry::procrustes_align(to_tensor(s, "source"), to_tensor(t, "target"));
        py::dict d;
        d["scale"] = r.scale;
        d["rotation"] = r.rotation;
        d["translation"] = r.translation;
        d["aligned"] = r.aligned;
        return d;
      },
      py::arg("source"), py::arg("target"),
      "Similarity transform aligning source [B,P,3] onto target; returns dict(scale, rotation, translation, aligned).");
}

}  // namespace smplcap::python
