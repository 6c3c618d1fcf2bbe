// SPDX-License-Identifier: BSD-3-Clause
/// \file
/// The colours of the synthetic renders (data/synthetic.h): part_colors (render/rasterizer.h), one
/// colour per body part, left and right apart, plus a face cue on the head so that its front and
/// back differ: hair on the back and top of the head, dark eyes and brows and a mouth on its
/// front. Without it the head is one colour all round, and a detector cannot tell a frontal view
/// from a back view: MoveNet lightning labelled the synthetic body's left as right in 81 % of
/// frontal frames of the arm-raise poses, 0 % with the cue (and 0 % of back views either way;
/// docs/render.md, issue 27).
///
/// Example:
/// \code
///   smplcap::body::SMPL body(smplcap::body::make_synthetic_model());
///   at::Tensor colors = smplcap::render::body_colors(body);  // [F, 3] float32 in [0, 1]
///   auto out = smplcap::render::render_mesh(bg, vertices_cam, body.faces(), colors, cam);
/// \endcode
#pragma once

#include <ATen/core/Tensor.h>

#include "smplcap/body/smpl.h"

namespace smplcap::render {

/// `colors` [F, 3] with the face cue painted on the head's faces: the faces whose first vertex is
/// dominated by joint `head_joint` in `weights` [V, J] (part_colors' rule), located on the rest
/// mesh `rest_vertices` [V, 3] (y up, the body facing +z, metres: SMPL's rest pose). Hair: the
/// head's back half (behind the middle of its depth) and its top 15 %; eyes: 1.8 cm patches 3.2 cm
/// either side of the midline at 62 % of the head's height on its front third; brows 3 cm above
/// them; a mouth at 33 %. Other faces keep their colour. ConfigError on mismatched shapes.
at::Tensor face_cue_colors(const at::Tensor& colors, const at::Tensor& rest_vertices, const at::Tensor& faces,
                           const at::Tensor& weights, int64_t head_joint = 15);

/// part_colors of `model` with its face cue: the colours every synthetic render uses.
at::Tensor body_colors(const body::SMPL& model);

}  // namespace smplcap::render
