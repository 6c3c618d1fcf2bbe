// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// Mesh output for looking at bodies in any 3D viewer.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace smplcap::io {

/// Writes a Wavefront OBJ: `vertices` [N, 3], `faces` [F, 3] (0-based; written 1-based). Atomic.
void write_obj(const std::string& path, const at::Tensor& vertices, const at::Tensor& faces);

}  // namespace smplcap::io
