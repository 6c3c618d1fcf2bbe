// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Weak-perspective camera (SPEC.md §2, Eq. 3).
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace smplcap::camera {

/// Which reading of the weak-perspective camera to use (SPEC.md §2 **decision**).
enum class WeakPerspective {
  Paper,  ///< Eq. (3): x̂ = s·Π(X) + t
  Hmr,    ///< HMR's code: x̂ = s·(Π(X) + t)
};

/// The projection's one spelling in files, options, the CLI and Python: "paper" or "hmr".
const char* projection_name(WeakPerspective projection);
/// The projection named `name` ("paper" or "hmr"); ConfigError naming `what` otherwise.
WeakPerspective projection_from_name(const std::string& name, const std::string& what = "projection");

/// Projects `points` [B, P, 3] with `cam` [B, 3] = [s, tx, ty] to [B, P, 2] (drops z).
/// The points are expected already rotated by the global orientation (SMPL's joint 0 carries R).
at::Tensor weak_perspective_project(const at::Tensor& points, const at::Tensor& cam,
                                    WeakPerspective projection = WeakPerspective::Paper);

}  // namespace smplcap::camera
