// SPDX-License-Identifier: BSD-3-Clause
// The face cue of the synthetic renders (render/body_colors.h): only the head changes, and its
// front and back now look different.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "smplcap/body/synthetic.h"
#include "smplcap/core/error.h"
#include "smplcap/render/body_colors.h"
#include "smplcap/render/rasterizer.h"

using namespace smplcap;

namespace {
// Mean colour (RGB, 0..255) of the head's pixels seen from the front (yaw 0) or the back (180).
at::Tensor head_colour(const body::SMPL& m, const at::Tensor& colors, double yaw_deg) {
  const int W = 160, H = 160;
  const render::PinholeCamera cam{400, 400, 0.5 * (W - 1), 0.5 * (H - 1)};
  body::SMPLInput in;
  in.pose = torch::zeros({1, 72});
  in.pose[0][1] = yaw_deg * M_PI / 180.0;
  const auto o = m.forward(in);
  // Camera looking at the head from 1.2 m in front of the body (y down in the camera).
  const at::Tensor Rx = torch::tensor({1.f, 0.f, 0.f, 0.f, -1.f, 0.f, 0.f, 0.f, -1.f}).view({3, 3});
  const at::Tensor head = o.joints[0][15];
  const at::Tensor v = torch::matmul(o.vertices[0] - head, Rx.t()) + torch::tensor({0.f, 0.f, 1.2f});
  const auto r = render::render_mesh(torch::zeros({H, W, 3}, torch::kUInt8), v.to(torch::kDouble), m.faces(), colors, cam);
  // The head's pixels: a 30 × 30 window about the head joint's image, not the black background.
  const at::Tensor px = r.image.narrow(0, 50, 30).narrow(1, 65, 30).to(torch::kFloat).reshape({-1, 3});
  return px.index({px.sum(1) > 0}).mean(0);
}
}  // namespace

TEST(BodyColors, FaceCuePaintsOnlyTheHead) {
  const body::SMPL m(body::make_synthetic_model());
  const at::Tensor plain = render::part_colors(m.lbs_weights(), m.faces());
  const at::Tensor cue = render::body_colors(m);
  ASSERT_EQ(cue.sizes(), plain.sizes());
  const at::Tensor head = m.lbs_weights().argmax(1).index_select(0, m.faces().select(1, 0).to(torch::kLong)) == 15;
  const at::Tensor changed = (cue - plain).abs().sum(1) > 0;
  EXPECT_TRUE(torch::equal(changed & ~head, torch::zeros_like(changed)));  // nothing off the head
  EXPECT_GT(changed.sum().item<int64_t>(), head.sum().item<int64_t>() / 3);
  EXPECT_THROW(render::face_cue_colors(plain.narrow(0, 0, 5), m.v_template(), m.faces(), m.lbs_weights()), ConfigError);
}

TEST(BodyColors, FrontAndBackOfTheHeadDiffer) {
  const body::SMPL m(body::make_synthetic_model());
  const at::Tensor plain = render::part_colors(m.lbs_weights(), m.faces());
  const at::Tensor cue = render::body_colors(m);
  const at::Tensor pf = head_colour(m, plain, 0), pb = head_colour(m, plain, 180);
  const at::Tensor cf = head_colour(m, cue, 0), cb = head_colour(m, cue, 180);
  // Without the cue the head is one colour all round: front and back alike.
  EXPECT_LT((pf - pb).abs().max().item<double>(), 15.0);
  // With it the back is hair (dark brown), the front mostly skin.
  EXPECT_GT((cf - cb).abs().max().item<double>(), 60.0);
  EXPECT_LT(cb.max().item<double>(), 110.0);
  EXPECT_GT(cf.max().item<double>(), 150.0);
}
