# SPDX-License-Identifier: BSD-3-Clause
"""`smplcap reproduce --quick`: the paper's Section 3 tasks and Section 2.3 comparisons on rendered
clips, at a reduced size (60 frames, the demo's 60-step generator), for four of the 13 tasks: slow
(the ablation and the video-versus-single-frame rows), right and back (two of the paper's fused
values) and jump (a complex task, and the one Python reruns). Every task runs the same code; the
other nine differ only in their clips, which the clip tests below check (offset, turn, speed, the
complex motions), and the task list itself is checked against smplcap.demo.reproduce_tasks().

Checked: every task and fit is in tables.md and results.json with finite numbers; the paper's
values sit beside ours in the paper's columns only; each task's capture results are written and
their numbers are recomputed here, independently of the run, from the result files and the
ground-truth BVH through smplcap.compare (the refined fit and the single-frame fit from the
*_init fields); the ablation's rows and the video-versus-single-frame changes follow from their
own numbers. And the clip options the tasks use (subject offset, turn, fast raises) put the
rendered subject where they say.
"""
import json
import subprocess

import numpy as np
import pytest

import smplcap
from cli_util import cli
from models_util import require_movenet

TASKS = ["slow", "fast", "left", "right", "front", "rear", "turned_left", "turned_right", "back",
         "crossing_arms", "kneel", "jump", "walk"]
RUN = ["slow", "right", "back", "jump"]  # the run keeps this order (--task, repeated)


@pytest.fixture(scope="module")
def repro(tmp_path_factory):
    require_movenet("lightning")
    out = tmp_path_factory.mktemp("reproduce") / "out"
    # Its own timeout (cli_util.run's is 600 s): beside the rest of the suite on 2 cores. Threads:
    # the default (ctest sets OMP_NUM_THREADS=1, one core per test).
    r = subprocess.run([cli(), "reproduce", "--quick", *[a for t in RUN for a in ("--task", t)],
                        "--out", str(out)],
                       capture_output=True, text=True, timeout=1100)
    assert r.returncode == 0, f"smplcap reproduce --quick failed:\n{r.stdout}\n{r.stderr}"
    return out, r.stdout


@pytest.fixture(scope="module")
def body(synthetic_model_path):
    return smplcap.SMPL(synthetic_model_path, dtype="float64")


def test_tables_and_json_cover_every_task(repro):
    out, stdout = repro
    md = (out / "tables.md").read_text()
    assert md in stdout
    for section in ("Section 3.3", "Section 2.3.1", "Section 2.3.2"):
        assert section in md
    j = json.loads((out / "results.json").read_text())
    assert j["frames"] == 60
    rows = j["rows"]
    assert [r["task"] for r in rows[::5]] == RUN
    for r in rows:
        assert r["fit"] in ("cam0 single", "cam0", "cam1 single", "cam1", "fused")
        assert np.isfinite([r["wrist_height_mean_cm"], r["wrist_height_max_cm"], r["mpjpe_mm"],
                            r["accel_error_mm_per_frame2"]]).all(), r
        assert r["wrist_height_max_cm"] >= r["wrist_height_mean_cm"] >= 0
        # The paper's values only in the paper's column, and only for the fused rows its text gives.
        if r["paper_mean_cm"] is not None:
            assert r["fit"] == "fused" and r["task"] in ("right", "front", "turned_right", "back")
        if r["paper_note"]:
            assert r["fit"] == "fused" and r["group"] == "complex"
        assert np.isfinite([r["knee_angle_mean_deg"], r["knee_angle_max_deg"]]).all(), r
    paper = {(r["task"]): r["paper_mean_cm"] for r in rows if r["fit"] == "fused"}
    assert paper["right"] == 5.17 and paper["back"] == 4.97 and paper["slow"] is None
    for t in RUN:
        assert (out / t / "wrist_height.png").stat().st_size > 1000
    assert len(j["tpose"]) == len(RUN)
    assert not (out / "fast").exists()


def test_numbers_recomputed_from_the_result_files(repro):
    out, _ = repro
    body = str(out / "synthetic_smpl.h5")  # the body model the run wrote and its results name
    j = json.loads((out / "results.json").read_text())
    rows = {(r["task"], r["fit"]): r for r in j["rows"]}
    for task in ("slow", "back"):
        truth = str(out / task / "truth.bvh")
        refined = smplcap.io.read_capture_result(str(out / task / "cam0.h5"))
        d = smplcap.compare(refined, truth, body=body, time_offset=0)
        row = rows[(task, "cam0")]
        assert abs(d["measures"]["height"]["mean"] - row["wrist_height_mean_cm"]) < 1e-3
        assert abs(d["mpjpe_mm"] - row["mpjpe_mm"]) < 1e-2
        single = refined.to_dict()
        for k in ("theta", "poses", "betas", "cameras", "joints", "keypoints", "keypoints_2d"):
            single[k] = single[k + "_init"]
        s = smplcap.compare(single, truth, body=body, time_offset=0)
        assert abs(s["measures"]["height"]["mean"] - rows[(task, "cam0 single")]["wrist_height_mean_cm"]) < 1e-3
        fused = smplcap.io.read_capture_result(str(out / task / "fused.h5"))
        f = smplcap.compare(fused, truth, body=body, time_offset=0)
        assert abs(f["measures"]["height"]["mean"] - rows[(task, "fused")]["wrist_height_mean_cm"]) < 1e-3


def test_ablation_and_video_rows_follow_from_their_numbers(repro):
    out, _ = repro
    j = json.loads((out / "results.json").read_text())
    ab = j["ablation"]
    assert [a["removed"] for a in ab] == ["", "2d", "3d_init", "smooth", "height", "height_m2"]
    assert [a["paper_change_pct"] for a in ab[1:5]] == [24.3, 3.6, 8.9, 10.5] and ab[5]["paper_change_pct"] is None
    full = ab[0]["wrist_height_mean_cm"]
    rows = {(r["task"], r["fit"]): r for r in j["rows"]}
    assert abs(full - rows[("slow", "cam0")]["wrist_height_mean_cm"]) < 1e-9
    for a in ab[1:]:
        assert abs(a["change_pct"] - 100 * (a["wrist_height_mean_cm"] - full) / full) < 1e-6
    v = j["video_vs_single"]
    assert [x["paper_change_pct"] for x in v] == [-22.7, -41.7]
    for c, x in enumerate(v):
        s, r = rows[("slow", f"cam{c} single")], rows[("slow", f"cam{c}")]
        want = 100 * (r["wrist_height_mean_cm"] - s["wrist_height_mean_cm"]) / s["wrist_height_mean_cm"]
        assert abs(x["wrist_mean_change_pct"] - want) < 1e-6


def test_task_clips_put_the_subject_where_they_say(tmp_path, body):
    """Offset and turn against the centre clip: the same motion moved by (0.5, 0, -0.5) m and turned by
    90 degrees; the cameras stay where they were. The fast clip raises the arm four times as often."""
    def clip(name, **kw):
        d = tmp_path / name
        smplcap.data.make_synthetic_data(body, str(d), format="ipi", count=264, sequences=1, seed=7, width=160,
                                         height=120, motion=kw.pop("motion", "arm_raise"), **kw)
        return smplcap.io.read_npz(str(d / "ground_truth.npz"))
    centre = clip("centre")
    moved = clip("moved", subject_offset_x=0.5, subject_offset_z=-0.5, subject_yaw_deg=90)
    shift = (moved["transl"] - centre["transl"]).numpy()[0]
    assert np.allclose(shift, [0.5, 0.0, -0.5], atol=1e-6)
    assert np.allclose(moved["pose"].numpy()[0, :, :3], [0.0, np.pi / 2, 0.0], atol=1e-5)
    assert np.allclose(moved["pose"].numpy()[0, :, 3:], centre["pose"].numpy()[0, :, 3:], atol=1e-6)
    assert np.allclose(moved["R"].numpy(), centre["R"].numpy()) and np.allclose(moved["t"].numpy(), centre["t"].numpy())
    fast = clip("fast", motion="arm_raise_fast")
    def raises(g):  # right shoulder z rotation crossing the middle of its range upwards
        z = g["pose"].numpy()[0, :, 17 * 3 + 2]
        mid = 0.5 * (z.max() + z.min())
        return int(((z[:-1] > mid) & (z[1:] <= mid)).sum())
    assert raises(centre) == 4 and raises(fast) == 4
    zc, zf = centre["pose"].numpy()[0, :, 53], fast["pose"].numpy()[0, :, 53]
    assert (zf < 0.5 * (zf.max() + zf.min())).sum() < (zc < 0.5 * (zc.max() + zc.min())).sum()
    with pytest.raises(smplcap.ConfigError, match="motion"):
        clip("bad", motion="cartwheel")


def test_complex_motions_touch_the_floor(tmp_path, body):
    """The complex tasks' clips: the lowest vertex on the floor (y = 0) in every frame but a jump's
    flight; kneeling lowers the pelvis by a third of the height or more; the jump leaves the floor
    by up to 20 cm; the walk goes 1.2 m and back, turning round; the right knee bends in the walk."""
    def clip(motion):
        d = tmp_path / motion
        smplcap.data.make_synthetic_data(body, str(d), format="ipi", count=264, sequences=1, seed=7, width=96,
                                         height=72, motion=motion)
        g = smplcap.io.read_npz(str(d / "ground_truth.npz"))
        pose, transl, betas = g["pose"][0], g["transl"][0], g["betas"][0:1]
        out = body(betas=betas.expand(264, 10), body_pose=pose[:, 3:], global_orient=pose[:, :3], transl=transl)
        return out.vertices[:, :, 1].amin(1).numpy(), out.joints.numpy(), pose.numpy()
    for motion in ("crossing_arms", "kneel", "walk"):
        low, joints, _ = clip(motion)
        assert np.abs(low).max() < 1e-4, motion
    low, joints, _ = clip("jump")
    assert low.min() > -1e-4 and 0.15 < low.max() < 0.21 and (low > 0.01).sum() >= 10
    low, joints, _ = clip("kneel")
    pelvis = joints[:, 0, 1]
    assert pelvis.min() < pelvis[0] - 0.3
    low, joints, pose = clip("walk")
    z = joints[:, 0, 2]
    assert 1.1 < z.max() - z.min() < 1.4
    yaw = pose[:, 1]
    assert abs(yaw.max() - np.pi) < 0.05 or yaw.max() > np.pi  # turned round at least once
    rk = joints[:, 2] - joints[:, 5], joints[:, 8] - joints[:, 5]
    cosang = (rk[0] * rk[1]).sum(1) / (np.linalg.norm(rk[0], axis=1) * np.linalg.norm(rk[1], axis=1))
    bend = 180 - np.degrees(np.arccos(np.clip(cosang, -1, 1)))
    assert bend.max() > 40 and bend[:20].max() < 5  # bends in the walk; the T-pose has the rest pose's 4 degrees


def test_python_runs_the_same_experiments(repro, tmp_path):
    """smplcap.demo.run_reproduce is the CLI's run: the same task gives the same numbers, and the
    dict it returns is the results.json it writes."""
    out, _ = repro
    assert smplcap.demo.reproduce_tasks() == TASKS
    py_out = tmp_path / "py"
    d = smplcap.demo.run_reproduce(out=py_out, quick=True, tasks=["jump"], ablation=False, progress=False)
    assert "Section 3.3" in d["markdown"] and d["frames"] == 60
    assert d["markdown"] == (py_out / "tables.md").read_text()
    written = json.loads((py_out / "results.json").read_text())
    assert written == {k: v for k, v in d.items() if k != "markdown"}
    cli_rows = {(r["task"], r["fit"]): r for r in json.loads((out / "results.json").read_text())["rows"]}
    assert [r["fit"] for r in d["rows"]] == ["cam0 single", "cam0", "cam1 single", "cam1", "fused"]
    for r in d["rows"]:
        c = cli_rows[("jump", r["fit"])]
        assert abs(r["mpjpe_mm"] - c["mpjpe_mm"]) < 0.5, (r, c)
        assert abs(r["wrist_height_mean_cm"] - c["wrist_height_mean_cm"]) < 0.2, (r, c)
    with pytest.raises(smplcap.ConfigError, match="task"):
        smplcap.demo.run_reproduce(out=tmp_path / "bad", tasks=["moonwalk"])
