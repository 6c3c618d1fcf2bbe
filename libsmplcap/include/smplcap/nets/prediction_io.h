// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Files of a single-image prediction (what `smplcap predict` writes): `<base>_smpl.json` (one
/// person: Θ, camera, pose, shape, joints, keypoints, crop; human-readable) and `<base>_smpl.h5`
/// (the same as datasets, plus vertices when predicted; readable by h5py). Both written
/// atomically. Layout: docs/networks.md.
///
/// Example:
/// \code
///   auto p = hmr->predict({image}, {hint}, &smpl);
///   smplcap::nets::write_prediction(p, 0, "out/frame0001", "frame0001.jpg");
///   // out/frame0001_smpl.json, out/frame0001_smpl.h5
/// \endcode
#pragma once

#include <cstdint>
#include <string>

#include "smplcap/nets/hmr.h"

namespace smplcap::nets {

/// Writes sample `index` of `p` to `<base>_smpl.json` and `<base>_smpl.h5` (datasets theta [1, 85],
/// cam [1, 3], pose [1, 72], betas [1, 10], joints [1, 24, 3], keypoints3d [1, 19, 3],
/// keypoints2d [1, 19, 2], crop_center [1, 2], crop_scale [1], crop_to_image [1, 2, 3], vertices
/// [1, N, 3] when present). `image` is recorded as the source image's name. ConfigError when
/// `index` is out of range or `p` has no body-model outputs (predict() without a model).
void write_prediction(const Prediction& p, int64_t index, const std::string& base, const std::string& image = "");

}  // namespace smplcap::nets
