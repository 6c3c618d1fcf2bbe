// SPDX-License-Identifier: BSD-3-Clause
// The synthetic data's motions (data/synthetic.h): plausible random poses, the paper's arm raise and
// the complex motions. The scenes and the writers of the eight formats are synthetic.cpp.
#include "smplcap/data/synthetic.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "smplcap/core/error.h"
#include "smplcap/geometry/rotation.h"

namespace smplcap::data {

at::Tensor sample_plausible_poses(int64_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  at::Tensor pose = torch::zeros({n, 24, 3}, torch::kDouble);
  auto p = pose.accessor<double, 3>();
  for (int64_t i = 0; i < n; ++i) {
    // Generic joints: small twists and bends everywhere (radians).
    for (int j = 1; j < 24; ++j)
      for (int c = 0; c < 3; ++c) p[i][j][c] = 0.12 * u(rng);
    // Hips: flexion about x, some abduction; knees bend one way only (SMPL: +x).
    for (int j : {1, 2}) p[i][j][0] = -0.55 + 0.55 * u(rng), p[i][j][2] = 0.2 * u(rng);
    for (int j : {4, 5}) p[i][j][0] = 0.6 + 0.6 * u(rng), p[i][j][1] = p[i][j][2] = 0;
    // Shoulders: from T-pose (0) down to the side (left −z, right +z), some forward swing.
    const double ldown = 0.65 + 0.6 * u(rng), rdown = 0.65 + 0.6 * u(rng);
    p[i][16][2] = -ldown, p[i][17][2] = rdown;
    p[i][16][1] = 0.45 * u(rng), p[i][17][1] = 0.45 * u(rng);
    // Elbows bend about y (left −y, right +y).
    p[i][18][1] = -0.8 - 0.8 * u(rng), p[i][19][1] = 0.8 + 0.8 * u(rng);
    // Spine and neck: mild.
    for (int j : {3, 6, 9, 12, 15}) p[i][j][0] = 0.15 * u(rng);
  }
  return pose.reshape({n, 72}).to(torch::kFloat);
}

at::Tensor arm_raise_motion(int64_t T, bool fast_only) {
  SMPLCAP_CHECK(T >= 60, ConfigError, "arm_raise motion: needs at least 60 frames, got ", T);
  const double k = static_cast<double>(T) / 264.0;  // the full script is 264 frames at 30 fps
  const int64_t hold = std::max<int64_t>(20, std::llround(30 * k)), lower = std::max<int64_t>(6, std::llround(15 * k));
  const int64_t fast = std::max<int64_t>(8, std::llround(24 * k));
  const int64_t rest = std::max<int64_t>(4, std::llround(15 * k));
  const int64_t slow = fast_only ? fast : std::max<int64_t>(12, (T - hold - lower - fast - rest) / 3);
  constexpr double kDown = 1.2, kUp = -0.35;  // shoulder z rotation (rad): arm at the side, 20° above horizontal
  at::Tensor pose = torch::zeros({T, 24, 3});
  auto p = pose.accessor<float, 3>();
  auto ease = [](double a) { return 0.5 - 0.5 * std::cos(M_PI * std::clamp(a, 0.0, 1.0)); };
  for (int64_t t = 0; t < T; ++t) {
    double left = kDown, right = kDown;
    if (t < hold) {
      left = right = 0;
    } else if (t < hold + lower) {
      left = right = kDown * ease(static_cast<double>(t - hold) / static_cast<double>(lower));
    } else {
      const int64_t u = t - hold - lower;
      double phase = -1;  // 0..1 within a raise (up and down again), −1 = at rest
      if (u < 3 * slow) phase = static_cast<double>(u % slow) / static_cast<double>(slow);
      else if (u < 3 * slow + fast) phase = static_cast<double>(u - 3 * slow) / static_cast<double>(fast);
      if (phase >= 0) right = kDown + (kUp - kDown) * (0.5 - 0.5 * std::cos(2 * M_PI * phase));
    }
    p[t][16][2] = static_cast<float>(-left);  // left shoulder lowers about −z, right about +z
    p[t][17][2] = static_cast<float>(right);
    // A slight natural bend of the elbows once the arms are down, and a small sway of the spine.
    const double down = std::clamp(left / kDown, 0.0, 1.0);
    p[t][18][1] = static_cast<float>(-0.15 * down);
    p[t][19][1] = static_cast<float>(0.15 * std::clamp(right / kDown, 0.0, 1.0));
    p[t][3][2] = static_cast<float>(0.03 * std::sin(0.07 * static_cast<double>(t)));
  }
  return pose.reshape({T, 72});
}

const std::vector<std::string>& complex_motions() {
  static const std::vector<std::string> names{"crossing_arms", "kneel", "jump", "walk"};
  return names;
}

ScriptedMotion complex_motion(const std::string& name, int64_t T) {
  SMPLCAP_CHECK(T >= 60, ConfigError, "complex motion: needs at least 60 frames, got ", T);
  const auto& names = complex_motions();
  SMPLCAP_CHECK(std::find(names.begin(), names.end(), name) != names.end(), ConfigError, "complex motion: unknown \"",
                name, "\" (expected crossing_arms, kneel, jump or walk)");
  const double k = static_cast<double>(T) / 264.0;
  auto frames = [&](double seconds, int64_t at_least) { return std::max<int64_t>(at_least, std::llround(30.0 * seconds * k)); };
  const int64_t hold = frames(1.0, 20), lower = frames(0.5, 6);
  constexpr double kDown = 1.2;
  auto ease = [](double a) { return 0.5 - 0.5 * std::cos(M_PI * std::clamp(a, 0.0, 1.0)); };
  const auto f64 = torch::kDouble;
  // A joint's local rotation as axis-angle from a product of rotations about x, y and z (applied right to left).
  auto rot = [&](char axis, double a) {
    at::Tensor v = torch::zeros({3}, f64);
    v[axis - 'x'] = a;
    return geometry::batch_rodrigues(v);
  };
  auto aa = [](const at::Tensor& R) { return geometry::rotation_matrix_to_axis_angle(R); };
  ScriptedMotion m;
  at::Tensor pose = torch::zeros({T, 24, 3}, f64);
  m.path = torch::zeros({T, 3}, f64);
  m.lift = torch::zeros({T}, f64);
  // Arms: `down` in [0, 1] lowers both from the T-pose (about z), as in the arm raise.
  auto arms_down = [&](int64_t t, double down, double swing_r = 0, double swing_l = 0) {
    pose[t][17].copy_(aa(torch::matmul(rot('x', swing_r), rot('z', kDown * down))));
    pose[t][16].copy_(aa(torch::matmul(rot('x', swing_l), rot('z', -kDown * down))));
    pose[t][19][1] = 0.15 * down;
    pose[t][18][1] = -0.15 * down;
  };
  for (int64_t t = 0; t < T; ++t) {
    if (t < hold) continue;  // the T-pose
    if (t < hold + lower) {
      arms_down(t, ease(static_cast<double>(t - hold) / static_cast<double>(lower)));
      continue;
    }
    const int64_t u = t - hold - lower;
    if (name == "crossing_arms") {
      const int64_t move = frames(1.0, 8), keep = frames(1.0, 8), cycle = 3 * move;
      double c = 0;  // 0 = arms down, 1 = crossed
      if (u < 3 * cycle) {
        const int64_t v = u % cycle;
        c = v < move ? ease(static_cast<double>(v) / move) : v < move + keep ? 1.0 : 1.0 - ease(static_cast<double>(v - move - keep) / move);
      }
      // Crossed: the upper arm forward and a little down (z, then a swing about the vertical), the
      // forearm folded across the chest (elbow about y); the right arm above the left.
      auto arm = [&](double sign, double drop, double swing, double fold) {
        at::Tensor down = rot('z', sign * kDown), crossed = torch::matmul(rot('y', sign * swing), rot('z', sign * drop));
        // Blend the two by slerp on the axis-angle of down⁻¹·crossed.
        at::Tensor rel = aa(torch::matmul(down.t(), crossed));
        return std::make_pair(aa(torch::matmul(down, geometry::batch_rodrigues(c * rel))), sign * (0.15 + c * (fold - 0.15)));
      };
      auto [r, re] = arm(1.0, 0.35, 1.3, 1.6);
      auto [l, le] = arm(-1.0, 0.5, 1.3, 1.6);
      pose[t][17].copy_(r);
      pose[t][16].copy_(l);
      pose[t][19][1] = re;
      pose[t][18][1] = le;
    } else if (name == "kneel") {
      const int64_t go = frames(1.0, 8), stay = frames(2.0, 12);
      const double c = u < go ? ease(static_cast<double>(u) / go)
                       : u < go + stay ? 1.0
                       : 1.0 - ease(static_cast<double>(u - go - stay) / go);
      pose[t][2][0] = -1.7 * c;  // right hip: thigh forward, horizontal
      pose[t][5][0] = 1.9 * c;   // right knee: shank down, the foot flat in front
      pose[t][1][0] = -0.15 * c; // left hip: thigh nearly vertical
      pose[t][4][0] = 1.65 * c;  // left knee on the floor, the shank back
      pose[t][7][0] = 0.6 * c;   // left ankle: toes on the floor
      pose[t][3][0] = 0.45 * c;  // spine bent forward
      pose[t][6][0] = 0.3 * c;
      pose[t][9][0] = 0.2 * c;
      // The arms hang, swung forward towards the right foot.
      arms_down(t, 1.0, -1.1 * c, -0.6 * c);
    } else if (name == "jump") {
      const int64_t squat = frames(0.4, 4), air = frames(0.4, 4), land = frames(0.3, 3), stand = frames(0.4, 4);
      const int64_t cycle = squat + air + land + stand;
      double bend = 0;
      if (u < 2 * cycle) {
        const int64_t v = u % cycle;
        if (v < squat) {
          bend = std::sin(M_PI * static_cast<double>(v) / squat);  // down and up again into the push-off
        } else if (v < squat + air) {
          const double a = static_cast<double>(v - squat) / air;
          m.lift[t] = 4 * 0.2 * a * (1 - a);
          bend = 0.1;
        } else if (v < squat + air + land) {
          bend = std::sin(M_PI * static_cast<double>(v - squat - air) / land);
        }
      }
      for (int side : {1, 2}) pose[t][side][0] = -0.9 * bend;  // hips
      for (int side : {4, 5}) pose[t][side][0] = 1.5 * bend;   // knees
      for (int side : {7, 8}) pose[t][side][0] = -0.5 * bend;  // ankles
      pose[t][3][0] = 0.35 * bend;
      arms_down(t, 1.0, 0.6 * bend, 0.6 * bend);  // the arms swing back into the squat
    } else {  // walk
      const int64_t walk = frames(2.0, 16), turn = frames(0.8, 6);
      const double step = 1.2 / static_cast<double>(walk);  // m per frame: 0.6 m/s at T = 264
      // Phases: walk +z, turn, walk −z, turn, walk +z (until the end).
      int64_t v = u;
      double z = 0, yaw = 0, dir = 1;
      bool walking = true;
      double phase_time = 0;
      for (;;) {
        if (v < walk) {
          z += dir * step * static_cast<double>(v);
          phase_time = static_cast<double>(v);
          walking = true;
          break;
        }
        z += dir * step * static_cast<double>(walk);
        v -= walk;
        if (v < turn) {
          yaw += M_PI * ease(static_cast<double>(v) / turn);
          walking = false;
          break;
        }
        v -= turn;
        yaw += M_PI;
        dir = -dir;
      }
      m.path[t][2] = z;
      pose[t][0][1] = yaw;
      if (walking) {
        // Gait: a cycle of 1 s (0.6 m); right hip flexes while sin φ > 0, its knee bends in swing.
        const double phi = 2 * M_PI * phase_time / (30.0 * k);
        const double sr = std::sin(phi), sl = -sr;
        pose[t][2][0] = -0.45 * sr;
        pose[t][1][0] = -0.45 * sl;
        pose[t][5][0] = 0.1 + 0.9 * std::pow(std::max(0.0, std::sin(phi + 0.5)), 2.0);
        pose[t][4][0] = 0.1 + 0.9 * std::pow(std::max(0.0, std::sin(phi + 0.5 + M_PI)), 2.0);
        arms_down(t, 1.0, 0.35 * sr, 0.35 * sl);
      } else {
        arms_down(t, 1.0);
      }
    }
  }
  m.pose = pose.reshape({T, 72});
  return m;
}

}  // namespace smplcap::data
