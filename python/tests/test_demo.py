# SPDX-License-Identifier: BSD-3-Clause
"""`smplcap demo --quick`: the whole pipeline on its rendered clip, at a reduced size.

The outputs exist and parse, the 2D keypoints came from the built-in detector, the T-pose was found
inside the clip's T-pose hold, and in the frontal view the refined fit is better than the
single-frame one on the paper's metric (right-wrist height error) and on MPJPE, measured against the rendered
ground truth by the demo itself (errors.json) and re-checked here from result.h5 and the
ground-truth BVH.
The run's generator is cached (~/.cache/smplcap/demo, or $SMPLCAP_CACHE/demo): the first run trains
it (about a minute), later runs reuse it.
"""
import json

import numpy as np
import pytest

import smplcap
from models_util import require_movenet
from cli_util import run


@pytest.fixture(scope="module")
def demo_out(tmp_path_factory):
    require_movenet("lightning")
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
    """In the frontal view (cam0, where the lateral raise lies in the image plane) the refined fit
    beats the single-frame one on the paper's metric (right-wrist height error) and on MPJPE. The side
    view (75°) is only held within 5 %: there the detections' left and right are ambiguous
    (docs/demo.md measures both views)."""
    out, _ = demo_out
    rows = {r["name"]: r for r in json.loads((out / "errors.json").read_text())["rows"]}
    single, refined = rows["cam0 single frame"], rows["cam0 refined"]
    assert refined["wrist_height_mean_cm"] < single["wrist_height_mean_cm"], (single, refined)
    assert refined["mpjpe_mm"] < single["mpjpe_mm"], (single, refined)
    assert refined["pa_mpjpe_mm"] < single["pa_mpjpe_mm"], (single, refined)
    single, refined = rows["cam1 single frame"], rows["cam1 refined"]
    assert refined["mpjpe_mm"] < 1.05 * single["mpjpe_mm"], (single, refined)
    assert refined["wrist_height_mean_cm"] < 1.05 * single["wrist_height_mean_cm"], (single, refined)
    for row in rows.values():
        assert np.isfinite([row["mpjpe_mm"], row["wrist_height_mean_cm"], row["accel_error_mm_per_frame2"]]).all()


def test_errors_recomputed_from_the_files(demo_out):
    """errors.json's MPJPE of cam0's refined fit equals compare's on the written files (a second path)."""
    out, _ = demo_out
    rows = {r["name"]: r for r in json.loads((out / "errors.json").read_text())["rows"]}
    cmp = smplcap.mocap.compare(str(out / "cam0" / "result.h5"), str(out / "clip" / "subject01" / "motion.bvh"),
                                time_offset=0.0, body=str(out / "synthetic_smpl.h5"))
    assert cmp["mpjpe_mm"] == pytest.approx(rows["cam0 refined"]["mpjpe_mm"], rel=1e-4)
    assert cmp["measures"]["height"]["mean"] == pytest.approx(rows["cam0 refined"]["wrist_height_mean_cm"], rel=1e-4)
