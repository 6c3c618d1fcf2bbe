// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The body model on its own (`smplcap body-demo`): the model (a file, or the synthetic model
/// written beside the outputs) in its rest pose and in a fixed recognisable pose (arms raised a
/// little, one knee bent, the head turned), as meshes, joints and a picture.
///
/// Writes under `out`: rest.obj, posed.obj, posed_joints.json (`model`, `height_m`, `joints`: the 24
/// SMPL joints by name, metres), posed.png (rest and posed side by side, 1024 × 512), and with no
/// model given synthetic_smpl.h5. Every file atomically.
///
/// Example:
/// \code
///   auto r = smplcap::demo::run_body_demo(smplcap::demo::BodyDemoOptions().model("SMPL_NEUTRAL.pkl").out("o"));
///   r.height_m;  // the rest-pose stature
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

#include <cstdint>
#include <string>
#include <vector>

namespace smplcap::demo {

struct BodyDemoOptions {
  /// SMPL model file (.pkl, .npz, .h5); empty = the synthetic model, written to out/synthetic_smpl.h5.
  TORCH_ARG(std::string, model) = "";
  /// Output folder (created).
  TORCH_ARG(std::string, out) = "demo_out";
};

struct BodyDemoReport {
  std::string model;               ///< the model file used
  double height_m = 0;             ///< rest-pose stature (body::SMPL::height)
  int64_t num_vertices = 0;
  at::Tensor joints;               ///< [24, 3] float64, the posed joints (metres)
  std::vector<std::string> files;  ///< everything written, in order
};

/// The demo's pose: [1, 24, 3] axis-angle (radians), float64.
at::Tensor body_demo_pose();

/// Runs the body demo (file comment).
BodyDemoReport run_body_demo(const BodyDemoOptions& options = {});

}  // namespace smplcap::demo
