# SPDX-License-Identifier: BSD-3-Clause
"""The synthetic renders' face cue from Python (render/body_colors.h)."""
import pytest

smplcap = pytest.importorskip("smplcap")


def test_body_colors_are_part_colors_with_a_face_on_the_head(synthetic_model_path):
    body = smplcap.SMPL(synthetic_model_path)
    plain = smplcap.render.part_colors(body.lbs_weights, body.faces)
    cue = smplcap.render.body_colors(body)
    same = smplcap.render.face_cue_colors(plain, body.v_template, body.faces, body.lbs_weights)
    assert cue.shape == plain.shape and bool((cue == same).all())
    head = body.lbs_weights.argmax(1)[body.faces[:, 0]] == 15
    changed = (cue - plain).abs().sum(1) > 0
    assert bool(changed.any()) and not bool((changed & ~head).any())
    with pytest.raises(smplcap.ConfigError):
        smplcap.render.face_cue_colors(plain[:5], body.v_template, body.faces, body.lbs_weights)
