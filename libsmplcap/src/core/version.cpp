// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/core/version.h"

namespace smplcap {
std::string version() { return SMPLCAP_VERSION_STRING; }
}  // namespace smplcap
