// SPDX-License-Identifier: BSD-3-Clause
// Downstream use through the Eigen face only (no torch header in this file): pose the synthetic body
// and check what the app sees with closed forms: a pure translation moves every vertex by it, and
// a 90-degree turn of the root about y maps each rest joint (x, y, z) about the pelvis to (z, y, -x).
#include <smplcap/core/version.h>
#include <smplcap/eigen/eigen.h>

#include <cmath>
#include <iostream>

int main() {
  smplcap::eigen::BodyModel body("synthetic");
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(72), betas = Eigen::VectorXd::Zero(10);
  const auto at_rest = body.forward(rest, betas);
  const auto moved = body.forward(rest, betas, Eigen::Vector3d(0.5, -1.0, 2.0));
  const double shift_err =
      ((moved.vertices - at_rest.vertices).rowwise() - Eigen::RowVector3d(0.5, -1.0, 2.0)).cwiseAbs().maxCoeff();
  Eigen::VectorXd turned = rest;
  turned[1] = M_PI / 2;  // global orientation about y
  const auto t = body.forward(turned, betas, Eigen::Vector3d::Zero(), false);
  const Eigen::RowVector3d pelvis = at_rest.joints.row(0);
  double turn_err = 0;
  for (int j = 0; j < 24; ++j) {
    const Eigen::RowVector3d d = at_rest.joints.row(j) - pelvis;
    const Eigen::RowVector3d want = pelvis + Eigen::RowVector3d(d.z(), d.y(), -d.x());
    turn_err = std::max(turn_err, (t.joints.row(j) - want).cwiseAbs().maxCoeff());
  }
  std::cout << "smplcap " << smplcap::version() << " (Eigen face): " << at_rest.vertices.rows() << " vertices, "
            << body.faces().rows() << " faces, height " << body.height(betas) << " m, shift error " << shift_err
            << ", turn error " << turn_err << "\n";
  if (shift_err > 1e-9 || turn_err > 1e-9 || body.faces().rows() < 1000 || !(body.height(betas) > 1.0)) return 1;
  std::cout << "consumer eigen ok\n";
  return 0;
}
