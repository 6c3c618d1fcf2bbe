// SPDX-License-Identifier: BSD-3-Clause
// The synthetic renders' colours with a face cue (render/body_colors.h).
#include "smplcap/render/body_colors.h"

#include <torch/torch.h>

#include "smplcap/core/error.h"
#include "smplcap/render/rasterizer.h"

namespace smplcap::render {

at::Tensor face_cue_colors(const at::Tensor& colors, const at::Tensor& rest_vertices, const at::Tensor& faces_in,
                           const at::Tensor& weights, int64_t head_joint) {
  SMPLCAP_CHECK(faces_in.dim() == 2 && faces_in.size(1) == 3 && colors.dim() == 2 && colors.size(1) == 3 &&
                    colors.size(0) == faces_in.size(0) && rest_vertices.dim() == 2 && rest_vertices.size(1) == 3 &&
                    weights.dim() == 2 && weights.size(0) == rest_vertices.size(0) && head_joint >= 0 &&
                    head_joint < weights.size(1),
                ConfigError, "face_cue_colors: colors [F, 3], rest_vertices [V, 3], faces [F, 3] and weights [V, J] ",
                "with a head joint below J expected");
  const at::Tensor v = rest_vertices.to(torch::kCPU, torch::kFloat);
  const at::Tensor F = faces_in.to(torch::kCPU, torch::kLong);
  const at::Tensor c =
      (v.index_select(0, F.select(1, 0)) + v.index_select(0, F.select(1, 1)) + v.index_select(0, F.select(1, 2))) / 3;
  const at::Tensor head = weights.to(torch::kCPU).argmax(1).index_select(0, F.select(1, 0)) == head_joint;
  at::Tensor out = colors.to(torch::kCPU, torch::kFloat).clone();
  if (!head.any().item<bool>()) return out;
  const at::Tensor hc = c.index({head});
  const float zmax = hc.select(1, 2).max().item<float>(), zmin = hc.select(1, 2).min().item<float>();
  const float ymax = hc.select(1, 1).max().item<float>(), ymin = hc.select(1, 1).min().item<float>();
  const float zmid = 0.5f * (zmax + zmin), H = ymax - ymin;
  const at::Tensor x = c.select(1, 0), y = c.select(1, 1), z = c.select(1, 2);
  const at::Tensor hair_rgb = torch::tensor({0.22f, 0.13f, 0.08f});
  out.index_put_({head & ((z < zmid) | (y > ymin + 0.85f * H))}, hair_rgb);
  const at::Tensor front = head & (z > zmax - 0.35f * (zmax - zmin));
  const float ye = ymin + 0.62f * H;
  out.index_put_({front & ((y - ye).abs() < 0.018f) & ((x.abs() - 0.032f).abs() < 0.018f)},
                 torch::tensor({0.05f, 0.05f, 0.08f}));
  out.index_put_({front & ((y - (ye + 0.03f)).abs() < 0.007f) & ((x.abs() - 0.032f).abs() < 0.022f)}, hair_rgb);
  out.index_put_({front & ((y - (ymin + 0.33f * H)).abs() < 0.008f) & (x.abs() < 0.025f)},
                 torch::tensor({0.60f, 0.15f, 0.15f}));
  return out;
}

at::Tensor body_colors(const body::SMPL& model) {
  const at::Tensor w = model.lbs_weights().to(torch::kCPU), f = model.faces().to(torch::kCPU);
  return face_cue_colors(part_colors(w, f), model.v_template(), f, w);
}

}  // namespace smplcap::render
