# SPDX-License-Identifier: BSD-3-Clause
"""The body in the world from Python (issue 28): the detection check, the floor and contacts, and the
quality measures, against closed forms and the C++ tests' synthetic clip (a few seconds)."""
import math

import pytest
import torch

import smplcap


@pytest.fixture(scope="module")
def body(synthetic_model_path):
    return smplcap.SMPL(synthetic_model_path, dtype="float64")


def test_quality_measures_closed_forms():
    fps, a = 25.0, 0.7
    t = torch.arange(12, dtype=torch.float64) / fps
    j = torch.zeros(12, 2, 3, dtype=torch.float64)
    j[:, :, 0] = (a * t**3)[:, None]
    assert smplcap.eval.jitter(j, fps) == pytest.approx(6 * a, abs=1e-6)
    feet = torch.zeros(6, 1, 3, dtype=torch.float64)
    feet[:, 0, 0] = 0.004 * torch.arange(6)
    contacts = torch.ones(6, 1, dtype=torch.long)
    assert smplcap.eval.foot_sliding_mm(feet, contacts) == pytest.approx(4.0)
    h = torch.zeros(4, 2)
    h[1, 0] = -0.05
    assert smplcap.eval.below_floor_fraction(h) == pytest.approx(0.25)


def test_detection_check_flags_and_repairs():
    k = torch.zeros(12, 19, 3)
    for i in range(12):
        k[i, :, 0] = torch.linspace(100 + 2 * i, 120 + 2 * i, 19)
        k[i, :, 1] = torch.linspace(100, 300, 19)
    k[:, :, 2] = 0.9
    bad = k.clone()
    bad[6, :, 0] += 300  # a jump
    c = smplcap.video.check_detections(bad)
    assert c["flagged"] == 1 and int(c["flags"][6]) == 4
    assert torch.allclose(c["keypoints"][6, :, :2], k[6, :, :2], atol=1e-3)


def test_tilted_floor_and_result_round_trip(body, tmp_path):
    T = 60
    f = torch.arange(T, dtype=torch.float64)
    transl = torch.zeros(T, 3, dtype=torch.float64)
    transl[:, 0] = 0.4 * torch.sin(f / 120)
    transl[:, 1] = 0.9
    transl[:, 2] = 0.4 * torch.sin(f / 100)
    r = smplcap.mocap.synthetic_result(body, torch.zeros(T, 72, dtype=torch.float64), torch.zeros(1, 10, dtype=torch.float64),
                                       transl, pitch_deg=6.0)
    out, floor = smplcap.mocap.assess_world(body, r, focal=1000.0)
    assert floor["found"] and floor["tilt_deg"] == pytest.approx(6.0, abs=1.0)
    assert out.contacts.shape == (T, 2) and out.report["contact_frames"] >= T - 2
    assert out.report["floor_tilt_deg"] == pytest.approx(floor["tilt_deg"])
    assert math.isfinite(out.report["jitter"])
    path = tmp_path / "r.h5"
    out.detection_flags = torch.zeros(T, dtype=torch.long)
    smplcap.io.write_capture_result(str(path), out)
    back = smplcap.io.read_capture_result(str(path))
    assert torch.equal(back.contacts, out.contacts) and back.contacts.dtype == torch.int64
    assert back.detection_flags.dtype == torch.int64
    assert back.report["floor_tilt_deg"] == pytest.approx(floor["tilt_deg"])
    # Nobody still: no floor, a message, no contacts.
    transl[:, 0] = 3.0 * f / 30
    run = smplcap.mocap.synthetic_result(body, torch.zeros(T, 72, dtype=torch.float64), torch.zeros(1, 10, dtype=torch.float64), transl)
    out, floor = smplcap.mocap.assess_world(body, run, focal=1000.0)
    assert not floor["found"] and "no foot rests" in floor["message"]
    assert out.contacts is None and any("no floor was found" in w for w in out.report["warnings"])
