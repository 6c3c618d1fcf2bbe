// SPDX-License-Identifier: BSD-3-Clause
// The bindings' precompiled header: pybind11 and torch's tensor types, not all of torch/torch.h
// (a 570 MB PCH costs more to load than it saves in the light units; docs/build.md measures it).
#pragma once
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <torch/types.h>
#include <torch/csrc/utils/pybind.h>
