// SPDX-License-Identifier: BSD-3-Clause
#pragma once
#include <string>

#include "smplcap/core/version_config.h"

namespace smplcap {
/// The library version, "MAJOR.MINOR.PATCH".
std::string version();
}  // namespace smplcap
