# SPDX-License-Identifier: BSD-3-Clause
"""`smplcap demo --quick`: the whole pipeline on its rendered clip, at a reduced size.

The outputs exist and parse, the 2D keypoints came from the built-in detector, the T-pose was found
inside the clip's T-pose hold, and the refined fit is better than the single-frame one on the
acceleration error and (frontal view) the paper's metric, right-wrist height error, measured against the rendered
ground truth by the demo itself (errors.json) and re-checked here from result.h5 and the
ground-truth BVH.
The run's generator is cached (~/.cache/smplcap/demo, or $SMPLCAP_CACHE/demo): the first run trains
it (about a minute), later runs reuse it.
"""
import json
import os
import pathlib

import numpy as np
import pytest

import smplcap
from cli_util import run


def _require_lightning():
    path = smplcap.keypoints.movenet_model_path("lightning")
    if not os.path.exists(path):
        msg = f"MoveNet lightning model not found ({path}); fetch it with ./dev.sh deps (or tools/fetch_models.sh)"
        if os.environ.get("SMPLCAP_REQUIRE_MODELS") in ("1", "all"):
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.fixture(scope="module")
def demo_out(tmp_path_factory):
    _require_lightning()
    out = tmp_path_factory.mktemp("demo") / "out"
    r = run("demo", "--quick", "--out", out)
    return out, r.stdout


def test_outputs_exist_and_parse(demo_out):
    out, stdout = demo_out
    assert "errors against the rendered ground truth" in stdout.lower()
    for cam in ("cam0", "cam1"):
        res = smplcap.io.read_capture_result(str(out / cam / "result.h5"))
        assert res.num_frames == 90
        assert res.keypoints_source == "movenet-lightning"
        assert 0 <= res.tpose_frame < 20  # the clip holds the T-pose for its first 20 frames
        assert np.isfinite(res.theta.numpy()).all()
        assert (out / cam / "overlay.mp4").stat().st_size > 1000
        assert (out / cam / "wrist_height.png").stat().st_size > 1000
    fused = smplcap.io.read_capture_result(str(out / "fused" / "result.h5"))
    assert fused.num_frames == 90
    bvh = smplcap.bvh.read(out / "motion.bvh")
    assert bvh.num_frames == 90 and len(bvh.names) == 24
    assert (out / "wrist_height.png").stat().st_size > 1000
    assert (out / "errors.txt").read_text() in stdout


def test_refinement_beats_single_frame(demo_out):
    """Refined beats single frame on the acceleration error in both views and on the paper's metric
    (right-wrist height error) in the frontal view (cam0, where the lateral raise lies in the image
    plane). MPJPE and the side view's wrist error are only held within 2 %: with the quick run's
    60-step generator and MoveNet's left/right flips on the synthetic renders, the paper's 100
    iterations at lr 0.001 do not lower them (docs/demo.md measures why)."""
    out, _ = demo_out
    rows = {r["name"]: r for r in json.loads((out / "errors.json").read_text())["rows"]}
    for cam in ("cam0", "cam1"):
        single, refined = rows[f"{cam} single frame"], rows[f"{cam} refined"]
        assert refined["accel_error_mm_per_frame2"] < single["accel_error_mm_per_frame2"], (cam, single, refined)
        assert refined["mpjpe_mm"] < 1.02 * single["mpjpe_mm"], (cam, single, refined)
        assert refined["wrist_height_mean_cm"] < 1.02 * single["wrist_height_mean_cm"], (cam, single, refined)
    assert rows["cam0 refined"]["wrist_height_mean_cm"] < rows["cam0 single frame"]["wrist_height_mean_cm"]
    assert np.isfinite(rows["fused (refined)"]["mpjpe_mm"])


def test_errors_recomputed_from_the_files(demo_out):
    """errors.json's MPJPE of cam0's refined fit equals compare's on the written files (a second path)."""
    out, _ = demo_out
    rows = {r["name"]: r for r in json.loads((out / "errors.json").read_text())["rows"]}
    cmp = smplcap.mocap.compare(str(out / "cam0" / "result.h5"), str(out / "clip" / "subject01" / "motion.bvh"),
                                time_offset=0.0, body=str(out / "synthetic_smpl.h5"))
    assert cmp["mpjpe_mm"] == pytest.approx(rows["cam0 refined"]["mpjpe_mm"], rel=1e-4)
    assert cmp["measures"]["height"]["mean"] == pytest.approx(rows["cam0 refined"]["wrist_height_mean_cm"], rel=1e-4)
