// SPDX-License-Identifier: BSD-3-Clause
// BVH forward kinematics (body/bvh_kinematics.h on geometry's chain) against a second, independent
// implementation: the plain-double per-frame loop io/bvh.cpp used before the maths moved to
// geometry (3 × 3 row-major products, channel by channel), on the three real files of
// tests/samples/bvh. Closed-form cases are in tests/io/bvh_test.cpp.
#include "smplcap/body/bvh_kinematics.h"

#include <gtest/gtest.h>
#include <torch/types.h>

#include <cmath>
#include <vector>

#include "smplcap/core/error.h"
#include "smplcap/geometry/kinematics.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/io/bvh.h"
#include "test_util.h"

using namespace smplcap;

namespace {

struct Rigid {
  double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double t[3] = {0, 0, 0};
};

void axis_rotation(int axis, double degrees, double* R) {
  const double a = degrees * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  const double X[9] = {1, 0, 0, 0, c, -s, 0, s, c};
  const double Y[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
  const double Z[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  const double* src = axis == 0 ? X : axis == 1 ? Y : Z;
  std::copy(src, src + 9, R);
}

void matmul3(const double* A, const double* B, double* out) {
  double r[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  std::copy(r, r + 9, out);
}

Rigid compose(const Rigid& a, const Rigid& b) {
  Rigid out;
  matmul3(a.R, b.R, out.R);
  for (int i = 0; i < 3; ++i) out.t[i] = a.R[3 * i] * b.t[0] + a.R[3 * i + 1] * b.t[1] + a.R[3 * i + 2] * b.t[2] + a.t[i];
  return out;
}

// The reference: global transforms frame-major, out[f * J + j].
std::vector<Rigid> reference_fk(const io::Bvh& bvh) {
  const int64_t F = bvh.num_frames, J = static_cast<int64_t>(bvh.joints.size()), C = bvh.num_channels();
  const std::vector<int64_t> first = bvh.channel_offsets();
  const at::Tensor motion = bvh.motion.to(torch::kDouble).contiguous();
  const double* m = motion.data_ptr<double>();
  std::vector<Rigid> out(static_cast<size_t>(F * J));
  double Rk[9];
  for (int64_t f = 0; f < F; ++f)
    for (int64_t j = 0; j < J; ++j) {
      const io::BvhJoint& joint = bvh.joints[static_cast<size_t>(j)];
      Rigid local;
      for (int k = 0; k < 3; ++k) local.t[k] = joint.offset[static_cast<size_t>(k)];
      for (size_t c = 0; c < joint.channels.size(); ++c) {
        const double v = m[f * C + first[static_cast<size_t>(j)] + static_cast<int64_t>(c)];
        const std::string& n = joint.channels[c];
        if (n.find("position") != std::string::npos) {
          local.t[n[0] - 'X'] += v;
        } else {
          axis_rotation(n[0] - 'X', v, Rk);
          matmul3(local.R, Rk, local.R);
        }
      }
      out[static_cast<size_t>(f * J + j)] =
          joint.parent < 0 ? local : compose(out[static_cast<size_t>(f * J + joint.parent)], local);
    }
  return out;
}

}  // namespace

TEST(BvhKinematics, RealFilesMatchThePlainLoop) {
  for (const char* name : {"bvh_test2.bvh", "bvh_test3.bvh", "cmu_12_01_walk.bvh"}) {
    const io::Bvh bvh = io::read_bvh(smplcap::testing::shared_data(std::string("bvh/") + name));
    const int64_t F = bvh.num_frames, J = static_cast<int64_t>(bvh.joints.size());
    const std::vector<Rigid> ref = reference_fk(bvh);
    at::Tensor want = torch::empty({F, J, 4, 4}, torch::kDouble);
    double* w = want.data_ptr<double>();
    for (size_t i = 0; i < ref.size(); ++i) {
      double* T = w + 16 * i;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) T[4 * r + c] = ref[i].R[3 * r + c];
        T[4 * r + 3] = ref[i].t[r];
      }
      T[12] = T[13] = T[14] = 0;
      T[15] = 1;
    }
    const at::Tensor got = body::bvh_global_transforms(bvh);
    ASSERT_EQ(got.sizes(), want.sizes()) << name;
    // Positions reach ~10^3 file units: 1e-9 relative to them.
    EXPECT_LT((got - want).abs().max().item<double>(), 1e-9 * std::max(1.0, want.abs().max().item<double>())) << name;
    EXPECT_TRUE(torch::equal(body::bvh_global_positions(bvh), got.narrow(-2, 0, 3).select(-1, 3))) << name;
    // End sites: the parent's global transform applied to the site's OFFSET.
    const at::Tensor e = body::bvh_end_site_positions(bvh);
    ASSERT_EQ(e.size(1), static_cast<int64_t>(bvh.end_sites.size()));
    for (size_t s = 0; s < bvh.end_sites.size(); ++s) {
      const Rigid& G = ref[static_cast<size_t>((F - 1) * J + bvh.end_sites[s].parent)];
      for (int i = 0; i < 3; ++i) {
        const auto& o = bvh.end_sites[s].offset;
        const double x = G.R[3 * i] * o[0] + G.R[3 * i + 1] * o[1] + G.R[3 * i + 2] * o[2] + G.t[i];
        EXPECT_NEAR(e[F - 1][static_cast<int64_t>(s)][i].item<double>(), x, 1e-9 * std::max(1.0, std::fabs(x))) << name;
      }
    }
  }
}

TEST(BvhKinematics, NoFramesGivesEmptyResults) {
  io::Bvh b = io::read_bvh(smplcap::testing::shared_data("bvh/bvh_test2.bvh"));
  b.num_frames = 0;
  b.motion = torch::zeros({0, b.num_channels()}, torch::kDouble);
  EXPECT_EQ(body::bvh_global_positions(b).sizes(), (std::vector<int64_t>{0, static_cast<int64_t>(b.joints.size()), 3}));
  EXPECT_EQ(body::bvh_end_site_positions(b).size(0), 0);
}

TEST(GeometryChain, ComposesAlongTheTreeAndChecksParents) {
  // Two roots and a child of the second: G2 = L1 · L2, G0 = L0.
  const at::Tensor R = geometry::axis_rotation(torch::tensor({30.0, 90.0, -45.0}, torch::kDouble), 'Z');
  const at::Tensor t = torch::tensor({{1.0, 0.0, 0.0}, {0.0, 2.0, 0.0}, {0.0, 0.0, 3.0}}, torch::kDouble);
  const at::Tensor L = geometry::rigid_transform(R, t);  // [3, 4, 4]
  const at::Tensor G = geometry::chain_transforms(L, {-1, -1, 1});
  EXPECT_TRUE(torch::equal(G[0], L[0]));
  EXPECT_TRUE(torch::equal(G[1], L[1]));
  EXPECT_TRUE(torch::allclose(G[2], L[1].matmul(L[2]), 0, 1e-15));
  // Rz(90)·(0, 0, 3) + (0, 2, 0) = (0, 2, 3); the rotation is Rz(45).
  EXPECT_TRUE(torch::allclose(G[2].narrow(0, 0, 3).select(1, 3), torch::tensor({0.0, 2.0, 3.0}, torch::kDouble), 0, 1e-12));
  EXPECT_TRUE(torch::allclose(G[2].narrow(0, 0, 3).narrow(1, 0, 3),
                              geometry::axis_rotation(torch::tensor(45.0, torch::kDouble), 'Z'), 0, 1e-12));
  EXPECT_THROW(geometry::chain_transforms(L, {-1, 2, 1}), ConfigError);  // a parent after its child
  EXPECT_THROW(geometry::chain_transforms(L, {-1, 0}), ConfigError);     // 2 parents for 3 joints
  EXPECT_THROW(geometry::axis_rotation(torch::tensor(1.0), 'W'), ConfigError);
  // Autograd flows to the local transforms.
  const at::Tensor Lg = L.clone().requires_grad_(true);
  geometry::chain_transforms(Lg, {-1, 0, 1}).sum().backward();
  EXPECT_TRUE(Lg.grad().defined());
  EXPECT_GT(Lg.grad().abs().sum().item<double>(), 0);
}
