// SPDX-License-Identifier: BSD-3-Clause
// BVH export through Euler-angle trouble: a root that turns 720° about the vertical while its pitch
// passes through ±90° (gimbal lock of ZXY's middle axis). The channels must stay continuous (no
// 360° jumps, no flips at the singularity) and the BVH's joints must equal SMPL's.
#include <gtest/gtest.h>
#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "smplcap/body/bvh_kinematics.h"
#include "smplcap/body/joint_sets.h"
#include "smplcap/body/smpl.h"
#include "smplcap/body/synthetic.h"
#include "smplcap/geometry/rotation.h"
#include "smplcap/io/bvh.h"
#include "smplcap/mocap/motion.h"

using namespace smplcap;

TEST(BvhExport, YawOf720DegreesWithPitchThrough90IsContinuousAndExact) {
  const body::SMPL smpl(body::make_synthetic_model(), 10, torch::kDouble);
  const int64_t T = 241;
  // Root: yaw 0 → 720° about y, pitch about x swinging through ±100° (so through ±90°), then the
  // body joints bending slowly.
  auto t = torch::linspace(0, 1, T, torch::kDouble);
  auto yaw = t * (4 * M_PI), pitch = torch::sin(t * (2 * M_PI)) * (100.0 * M_PI / 180);
  auto Ry = geometry::batch_rodrigues(torch::stack({torch::zeros_like(yaw), yaw, torch::zeros_like(yaw)}, 1));
  auto Rx = geometry::batch_rodrigues(torch::stack({pitch, torch::zeros_like(pitch), torch::zeros_like(pitch)}, 1));
  auto root = geometry::rotation_matrix_to_axis_angle(Ry.matmul(Rx));  // [T, 3]
  auto body_pose = torch::sin(t.view({T, 1}) * 3 + torch::arange(69, torch::kDouble).view({1, 69})) * 0.3;
  auto poses = torch::cat({root, body_pose}, 1);
  auto betas = torch::zeros({1, 10}, torch::kDouble);
  auto transl = torch::stack({t * 0.5, torch::zeros_like(t), torch::zeros_like(t)}, 1);
  for (const char* order : {"ZXY", "YXZ", "XYZ"}) {
    mocap::BvhExportOptions o;
    o.order(order).unit("m").fps(30);
    const io::Bvh bvh = mocap::smpl_motion_to_bvh(smpl, betas, poses, transl, o);
    // Continuous channels: the root's rotation channels (after its 3 positions) never jump. The
    // motion's largest true per-frame change is ~3° in yaw and ~5° near the singularity; a wrap
    // or a branch flip would be 180–360°.
    const auto rot = bvh.motion.narrow(1, 3, 3);
    const double step = (rot.narrow(0, 1, T - 1) - rot.narrow(0, 0, T - 1)).abs().max().item<double>();
    EXPECT_LT(step, 60.0) << order << ": a root channel jumps by " << step << " degrees";
    // The unwrapped angles leave [-180, 180] (they are not folded back each frame).
    EXPECT_GE(rot.abs().max().item<double>(), 359.0) << order;
    // Joints equal SMPL's joints (the BVH's forward kinematics of the same motion).
    body::SMPLInput in;
    in.pose = poses;
    in.betas = betas.expand({T, 10});
    in.transl = transl;
    const auto joints = smpl.forward(in).joints;  // [T, 24, 3]
    // The BVH's joints are in depth-first file order: match them to SMPL's by name.
    const auto& names = body::smpl_joint_names();
    std::vector<int64_t> index;
    for (const auto& j : bvh.joints)
      index.push_back(std::find(names.begin(), names.end(), j.name) - names.begin());
    ASSERT_EQ(index.size(), names.size()) << order;
    const auto got = body::bvh_global_positions(bvh);  // [T, 24, 3] (metres), file order
    const auto want = joints.index_select(1, torch::tensor(index, torch::kLong));
    ASSERT_EQ(got.sizes(), want.sizes()) << order;
    EXPECT_LT((got - want).abs().max().item<double>(), 1e-6) << order;
  }
}
