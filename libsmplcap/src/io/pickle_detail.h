// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// What the pickle sources share (not installed): pickle_value.cpp defines these.
#pragma once

#include <c10/core/ScalarType.h>

#include <cstdint>
#include <string>
#include <vector>

#include "smplcap/io/pickle.h"

namespace smplcap::io::detail {

/// The refusal's hint, in every message about a global outside the allowlist.
inline constexpr const char* kRefusalHint = "only numpy/scipy/chumpy/torch data classes are allowed";

/// numpy's dtype string ("<f8", "|b1", ...) of a tensor dtype; ConfigError for one numpy lacks.
std::string numpy_descr(c10::ScalarType t);

/// An ndarray shape (a tuple or list of non-negative ints); FormatError naming `what` otherwise.
std::vector<int64_t> pickle_shape(const PyValuePtr& v, const std::string& what);

}  // namespace smplcap::io::detail
