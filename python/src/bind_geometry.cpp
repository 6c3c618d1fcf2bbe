// SPDX-License-Identifier: BSD-3-Clause
#include <torch/types.h>

#include "bind.h"
#include "smplcap/body/lbs.h"
#include "smplcap/core/error.h"
#include "smplcap/camera/projection.h"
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
  auto b = m.def_submodule("lbs", "smplx-style LBS building blocks (reference implementation).");
  b.def("blend_shapes", &body::blend_shapes, py::arg("coeffs"), py::arg("dirs"));
  b.def("vertices2joints", &body::vertices2joints, py::arg("J_regressor"), py::arg("vertices"));
  b.def("batch_rigid_transform", &body::batch_rigid_transform, py::arg("rot_mats"), py::arg("joints"),
        py::arg("parents"));
  b.def("lbs", &body::lbs, py::arg("betas"), py::arg("rot_mats"), py::arg("v_template"), py::arg("shapedirs"),
        py::arg("posedirs"), py::arg("J_regressor"), py::arg("parents"), py::arg("lbs_weights"));
}

void bind_camera(py::module_& m) {
  auto c = m.def_submodule("camera", "Weak-perspective camera (Eq. 3).");
  c.def(
      "weak_perspective_project",
      [](py::object pts, py::object cam, const std::string& form) {
        auto f = form == "hmr" ? camera::WeakPerspective::Hmr : camera::WeakPerspective::Paper;
        if (form != "hmr" && form != "paper") throw ConfigError("form must be 'paper' (Eq. 3) or 'hmr'");
        return camera::weak_perspective_project(to_tensor(pts, "points"), to_tensor(cam, "cam"), f);
      },
      py::arg("points"), py::arg("cam"), py::arg("form") = "paper",
      "points [B,P,3], cam [B,3]=[s,tx,ty] -> [B,P,2]. form='paper': s*X+t (Eq. 3); 'hmr': s*(X+t).");
}

}  // namespace smplcap::python
