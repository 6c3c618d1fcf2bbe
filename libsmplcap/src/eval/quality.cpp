// SPDX-License-Identifier: BSD-3-Clause
// Quality measures without ground truth (eval/quality.h).
#include "smplcap/eval/quality.h"

#include <torch/types.h>

#include <cmath>
#include <limits>

#include "smplcap/core/error.h"

namespace smplcap::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double jitter(const at::Tensor& joints, double fps) {
  SMPLCAP_CHECK(joints.defined() && joints.dim() == 3 && joints.size(2) == 3, ConfigError,
                "jitter: joints must be [T, J, 3], got ", joints.defined() ? smplcap::str(joints.sizes()) : std::string("none"));
  SMPLCAP_CHECK(std::isfinite(fps) && fps > 0, ConfigError, "jitter: fps must be > 0, got ", fps);
  const int64_t T = joints.size(0);
  if (T < 4 || joints.size(1) == 0) return kNaN;
  const at::Tensor x = joints.to(torch::kCPU, torch::kDouble);
  const at::Tensor d3 = x.narrow(0, 3, T - 3) - 3 * x.narrow(0, 2, T - 3) + 3 * x.narrow(0, 1, T - 3) - x.narrow(0, 0, T - 3);
  return d3.norm(2, -1).mean().item<double>() * fps * fps * fps;
}

double foot_sliding_mm(const at::Tensor& feet, const at::Tensor& contacts, const at::Tensor& up) {
  SMPLCAP_CHECK(feet.defined() && feet.dim() == 3 && feet.size(2) == 3 && contacts.defined() && contacts.dim() == 2 &&
                    contacts.size(0) == feet.size(0) && contacts.size(1) == feet.size(1),
                ConfigError, "foot_sliding_mm: feet [T, F, 3] and contacts [T, F] expected, got ",
                feet.defined() ? smplcap::str(feet.sizes()) : std::string("none"), " and ",
                contacts.defined() ? smplcap::str(contacts.sizes()) : std::string("none"));
  const int64_t T = feet.size(0);
  if (T < 2) return kNaN;
  const at::Tensor x = feet.to(torch::kCPU, torch::kDouble);
  at::Tensor n = up.defined() ? up.to(torch::kCPU, torch::kDouble).flatten() : torch::tensor({0.0, 1.0, 0.0}, torch::kDouble);
  SMPLCAP_CHECK(n.numel() == 3 && n.norm().item<double>() > 0, ConfigError, "foot_sliding_mm: up must be a non-zero [3]");
  n = n / n.norm();
  at::Tensor d = x.narrow(0, 1, T - 1) - x.narrow(0, 0, T - 1);  // [T-1, F, 3]
  d = d - (d * n).sum(-1, true) * n;                               // perpendicular to up
  const at::Tensor c = contacts.to(torch::kCPU) != 0;
  const at::Tensor both = c.narrow(0, 1, T - 1) & c.narrow(0, 0, T - 1);
  if (!both.any().item<bool>()) return kNaN;
  return 1000.0 * d.norm(2, -1).masked_select(both).mean().item<double>();
}

double below_floor_fraction(const at::Tensor& heights, const QualityOptions& o) {
  SMPLCAP_CHECK(heights.defined() && heights.dim() == 2, ConfigError, "below_floor_fraction: heights must be [T, F], got ",
                heights.defined() ? smplcap::str(heights.sizes()) : std::string("none"));
  if (heights.size(0) == 0) return kNaN;
  const at::Tensor below = (heights.to(torch::kCPU, torch::kDouble) < -o.below_floor_m()).any(1);
  return below.to(torch::kDouble).mean().item<double>();
}

}  // namespace smplcap::eval
