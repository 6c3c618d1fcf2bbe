// SPDX-License-Identifier: BSD-3-Clause
// Θ's mean values, the regressor's starting point (nets/theta.h; Θ's layout: camera/theta.h).
#include "smplcap/nets/theta.h"

#include <torch/torch.h>

#include <cmath>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/io/hdf5.h"
#include "smplcap/io/npy.h"

namespace smplcap::nets {

at::Tensor load_mean_theta(const std::string& path) {
  auto theta = torch::zeros({camera::kThetaDim}, torch::kFloat);
  theta[0] = 0.9;
  theta[camera::kPoseOffset] = M_PI;
  if (path.empty()) return theta;
  const auto ext = file_extension(path);
  auto flat = [&](const at::Tensor& t, const char* key) {
    return t.to(torch::kFloat).reshape({-1});
  };
  if (ext == ".npz") {
    auto arrays = io::read_npz(path);
    auto get = [&](const std::string& key) -> at::Tensor {
      auto it = arrays.find(key);
      SMPLCAP_CHECK(it != arrays.end() && !it->second.is_string(), FormatError, path,
                    ": mean parameters need a numeric array '", key, "'");
      return flat(it->second.tensor, key.c_str());
    };
    auto pose = get("pose");
    if (pose.numel() == 144) {
      pose = geometry::rotation_matrix_to_axis_angle(geometry::rot6d_to_rotmat(pose.view({24, 6}))).reshape({72});
    }
    SMPLCAP_CHECK(pose.numel() == 72, FormatError, path, ": 'pose' must have 144 (24 × 6D) or 72 values, has ",
                  pose.numel());
    auto shape = get("shape");
    SMPLCAP_CHECK(shape.numel() == camera::kBetasDim, FormatError, path, ": 'shape' must have 10 values, has ",
                  shape.numel());
    theta.narrow(0, camera::kPoseOffset, camera::kPoseDim).copy_(pose);
    theta.narrow(0, camera::kBetasOffset, camera::kBetasDim).copy_(shape);
    if (arrays.count("cam")) {
      auto cam = get("cam");
      SMPLCAP_CHECK(cam.numel() == 3, FormatError, path, ": 'cam' must have 3 values, has ", cam.numel());
      theta.narrow(0, camera::kCamOffset, camera::kCamDim).copy_(cam);
    }
    return theta;
  }
  if (ext == ".h5" || ext == ".hdf5") {
    io::H5File file(path);
    auto pose = flat(file.read("pose"), "pose");
    auto shape = flat(file.read("shape"), "shape");
    SMPLCAP_CHECK(pose.numel() == 72, FormatError, path, ": 'pose' must have 72 values, has ", pose.numel());
    SMPLCAP_CHECK(shape.numel() == camera::kBetasDim, FormatError, path, ": 'shape' must have 10 values, has ",
                  shape.numel());
    theta.narrow(0, camera::kPoseOffset + 3, camera::kBodyPoseDim).copy_(pose.narrow(0, 3, camera::kBodyPoseDim));
    theta.narrow(0, camera::kBetasOffset, camera::kBetasDim).copy_(shape);
    return theta;
  }
  throw ConfigError(str(path, ": mean parameters must be .npz (SPIN) or .h5 (HMR)"));
}

}  // namespace smplcap::nets
