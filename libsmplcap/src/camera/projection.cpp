// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/camera/projection.h"

#include <torch/types.h>

#include "smplcap/core/error.h"

namespace smplcap::camera {

const char* projection_name(WeakPerspective projection) {
  return projection == WeakPerspective::Hmr ? "hmr" : "paper";
}

WeakPerspective projection_from_name(const std::string& name, const std::string& what) {
  if (name == "paper") return WeakPerspective::Paper;
  if (name == "hmr") return WeakPerspective::Hmr;
  throw ConfigError(smplcap::str(what, ": must be \"paper\" (Eq. 3: s*X + t) or \"hmr\" (s*(X + t)), got \"", name, "\""));
}

at::Tensor weak_perspective_project(const at::Tensor& points, const at::Tensor& cam, WeakPerspective projection) {
  SMPLCAP_CHECK(points.dim() == 3 && points.size(-1) == 3, ConfigError,
                "weak_perspective_project: points must be [B, P, 3], got ", points.sizes());
  SMPLCAP_CHECK(cam.dim() == 2 && cam.size(-1) == 3 && cam.size(0) == points.size(0), ConfigError,
                "weak_perspective_project: cam must be [B, 3] = [s, tx, ty] with B = ", points.size(0),
                ", got ", cam.sizes());
  auto s = cam.narrow(1, 0, 1).unsqueeze(-1);  // [B, 1, 1]
  auto t = cam.narrow(1, 1, 2).unsqueeze(1);   // [B, 1, 2]
  auto xy = points.narrow(-1, 0, 2);           // Π: orthographic, drop z
  if (projection == WeakPerspective::Paper) return s * xy + t;  // Eq. (3)
  return s * (xy + t);                                     // HMR's code
}

}  // namespace smplcap::camera
