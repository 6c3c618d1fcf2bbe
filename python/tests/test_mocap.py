# SPDX-License-Identifier: BSD-3-Clause
"""Motion outputs from Python and the CLI: BVH export checked against the SMPL forward and,
when node + three.js are available, against three.js's BVHLoader (an independent reader); capture
results written here with h5py by the dataset names of docs/video.md; fusion; the comparison; motion
outputs."""
import json
import math
import os
import pathlib
import shutil
import subprocess

import h5py
import numpy as np
import pytest
import torch

import smplcap
from cli_util import cli, run  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent






@pytest.fixture(scope="module")
def body(synthetic_model_path):
    return smplcap.SMPL(synthetic_model_path, dtype="float64")


def motion(T, fps=30.0, shift=0.0):
    """A smooth motion: right arm raise, right knee bend, walk forward; poses [T,72], transl [T,3]."""
    t = torch.arange(T, dtype=torch.float64) / fps - shift
    pose = torch.zeros(T, 24, 3, dtype=torch.float64)
    pose[:, 0, 1] = 0.4 * torch.sin(0.7 * t)
    pose[:, 17, 2] = 0.3 + 0.9 * torch.sin(2.1 * t)
    pose[:, 19, 1] = -0.4 * (1 + torch.sin(1.3 * t))
    pose[:, 5, 0] = 0.35 * (1 + torch.sin(1.7 * t + 0.5))
    transl = torch.stack([0.2 * torch.sin(0.5 * t), torch.full_like(t, 0.9), 0.3 * t], 1)
    return pose.view(T, 72), transl


def write_result_h5(path, r, fps=30.0, height=float("nan")):
    """A capture result by the dataset names of docs/video.md ("Capture result file"), written with
    h5py (not by smplcap)."""
    n = r.poses.shape[0]
    with h5py.File(path, "w") as f:
        theta = torch.cat([r.cameras, r.poses, r.betas.expand(n, 10)], 1)
        f["theta"] = theta.float().numpy()
        f["poses"] = r.poses.float().numpy()
        f["betas"] = r.betas.expand(n, 10).float().numpy()
        f["cameras"] = r.cameras.float().numpy()
        f["joints"] = r.joints.float().numpy()
        f["keypoints"] = r.keypoints.float().numpy()
        f["keypoints_2d"] = r.keypoints_2d.float().numpy()
        f["crop_to_image"] = r.crop_to_image.numpy()
        f["frame_index"] = np.arange(n, dtype=np.int64)
        f.attrs["fps"] = float(fps)
        f.attrs["image_width"] = np.int64(r.image_width)
        f.attrs["image_height"] = np.int64(r.image_height)
        f.attrs["height"] = float(height)
        f.attrs["tpose_frame"] = np.int64(-1)
        f.attrs["projection"] = "paper"
        f.attrs["model"] = "<synthetic>"
        f.attrs["smplcap_version"] = smplcap.version()


def test_bvh_write_read_equals_smpl_joints(tmp_path, body):
    g = torch.Generator().manual_seed(0)
    T = 8
    poses = (torch.rand(T, 72, generator=g, dtype=torch.float64) * 2 - 1) * 0.7
    betas = torch.randn(1, 10, generator=g, dtype=torch.float64)
    transl = torch.randn(T, 3, generator=g, dtype=torch.float64)
    path = smplcap.bvh.write(tmp_path / "m.bvh", body=body, betas=betas, poses=poses, transl=transl, fps=25, unit="m")
    m = smplcap.bvh.read(path)
    names = smplcap.smpl_joint_names()
    assert sorted(m.names) == sorted(names) and m.names[0] == "pelvis"  # depth-first order
    idx = [names.index(n) for n in m.names]
    assert m.positions.shape == (T, 24, 3)
    assert abs(m.frame_time - 1 / 25) < 1e-9
    joints = body(betas=betas.expand(T, 10), pose=poses, transl=transl).joints.numpy()[:, idx]
    size = np.ptp(joints[0], axis=0).max()
    assert np.abs(m.positions - joints).max() < 1e-4 * size
    assert [m.names[p] if p >= 0 else None for p in m.parents] == \
        [names[smplcap.smpl_parents()[i]] if i else None for i in idx]
    with pytest.raises(TypeError):
        smplcap.bvh.write(tmp_path / "x.bvh", body=body, poses=poses)
    with pytest.raises(ValueError, match="order"):
        smplcap.bvh.write(tmp_path / "x.bvh", body=body, betas=betas, poses=poses, order="XXY")


def test_capture_result_to_bvh_python_and_cli(tmp_path, body):
    poses, transl = motion(30)
    betas = torch.zeros(1, 10, dtype=torch.float64)
    r = smplcap.mocap.synthetic_result(body, poses, betas, transl, focal=800)
    write_result_h5(tmp_path / "result.h5", r, fps=24, height=1.7)
    smplcap.bvh.write(tmp_path / "py.bvh", str(tmp_path / "result.h5"), focal=800)
    run("export-bvh", tmp_path / "result.h5", tmp_path / "cli.bvh", "--focal", 800, "--unit", "cm")
    a, b = smplcap.bvh.read(tmp_path / "py.bvh"), smplcap.bvh.read(tmp_path / "cli.bvh")
    assert a.num_frames == 30 and abs(a.frame_time - 1 / 24) < 1e-9
    assert np.abs(a.positions - b.positions).max() < 1e-3
    # Metric root motion: the world joints move as the ground truth does (cm).
    names = smplcap.smpl_joint_names()
    idx = [names.index(n) for n in a.names]
    gt = body(betas=betas.expand(30, 10), pose=poses, transl=transl).joints.numpy()[:, idx] * 100
    d = a.positions - gt
    assert np.abs(d - d[0, 0]).max() < 0.05
    # A result object works as well as a path.
    smplcap.bvh.write(tmp_path / "obj.bvh", r, focal=800)
    assert smplcap.bvh.read(tmp_path / "obj.bvh").num_frames == 30
    with pytest.raises(OSError):
        smplcap.bvh.write(tmp_path / "none.bvh", str(tmp_path / "missing.h5"))


def three_dir():
    """The folder holding node_modules/three: ./dev.sh deps installs the pinned version there
    (SMPLCAP_NPM_DIR, default ~/.cache/smplcap/npm). None when node or the package is missing."""
    if not shutil.which("node"):
        return None
    d = pathlib.Path(os.environ.get("SMPLCAP_NPM_DIR", pathlib.Path.home() / ".cache" / "smplcap" / "npm"))
    return d if (d / "node_modules" / "three" / "examples" / "jsm" / "loaders" / "BVHLoader.js").exists() else None


def test_bvh_parses_in_threejs_bvhloader(tmp_path, body):
    d = three_dir()
    if d is None:
        pytest.skip("node or three.js missing (./dev.sh deps installs nodejs and the pinned three into "
                    "SMPLCAP_NPM_DIR): the independent BVH reader check did not run")
    poses, transl = motion(20)
    betas = torch.randn(1, 10, generator=torch.Generator().manual_seed(3), dtype=torch.float64) * 0.5
    path = smplcap.bvh.write(tmp_path / "m.bvh", body=body, betas=betas, poses=poses, transl=transl, fps=30)
    script = tmp_path / "positions.mjs"
    script.write_text((HERE / "three_bvh_positions.mjs").read_text())
    r = subprocess.run(["node", str(script), str(d), str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    ours = smplcap.bvh.read(path)
    assert out["names"] == ours.names
    assert out["frames"] == 20
    assert abs(out["frame_time"] - 1 / 30) < 1e-6
    theirs = np.array(out["positions"])
    assert theirs.shape == ours.positions.shape
    assert np.abs(theirs - ours.positions).max() < 1e-3  # cm; float32 in three.js


def test_fuse_lowers_the_error(tmp_path, body):
    T = 40
    poses, transl = motion(T)
    betas = torch.zeros(1, 10, dtype=torch.float64)
    results, gts = [], []
    for k, yaw in enumerate([0.0, 40.0]):
        gt = smplcap.mocap.synthetic_result(body, poses, betas, transl, yaw_deg=yaw)
        g = torch.Generator().manual_seed(100 + k)
        noisy = smplcap.mocap.synthetic_result(body, poses, betas, transl, yaw_deg=yaw)
        noisy.poses = gt.poses + 0.08 * torch.randn(T, 72, generator=g, dtype=torch.float64)
        out = body(betas=noisy.betas, pose=noisy.poses)
        noisy.joints, noisy.keypoints = out.joints, out.keypoints
        write_result_h5(tmp_path / f"cam{k}.h5", noisy)
        results.append(noisy)
        gts.append(gt)

    def err(j, gt):
        j = np.asarray(j)
        return float(np.linalg.norm((j - j[:, :1]) - (gt - gt[:, :1]), axis=-1).mean() * 1000)

    run("fuse", tmp_path / "cam0.h5", tmp_path / "cam1.h5", "--weights", "0.5,0.5", "--out", tmp_path / "f.h5")
    with h5py.File(tmp_path / "f.h5", "r") as f:
        fused_cli = f["joints"][()]
        assert f["theta"].shape == (T, 85)
    fused = smplcap.fuse([str(tmp_path / "cam0.h5"), str(tmp_path / "cam1.h5")], weights=[0.5, 0.5])
    g0 = gts[0].joints.numpy()
    ea, eb = err(results[0].joints, g0), err(results[1].joints, gts[1].joints.numpy())
    ef, ec = err(fused.joints, g0), err(fused_cli, g0)
    print(f"fusion MPJPE (mm): A {ea:.2f}, B {eb:.2f}, fused {ef:.2f} (CLI {ec:.2f})")
    assert ef < 0.85 * min(ea, eb)
    assert abs(ef - ec) < 0.1
    # One fuse: the raw binding's short form gives what smplcap.fuse gives, the C++ name the whole FuseResult.
    paths = [str(tmp_path / "cam0.h5"), str(tmp_path / "cam1.h5")]
    raw = smplcap.mocap.fuse(paths, weights=[0.5, 0.5])
    full = smplcap.mocap.fuse_results(paths, weights=[0.5, 0.5])
    assert isinstance(raw, smplcap.io.CaptureResult) and isinstance(full, smplcap.mocap.FuseResult)
    assert torch.equal(raw.joints, fused.joints) and torch.equal(full.result.joints, fused.joints)
    assert full.weights == [0.5, 0.5] and full.num_frames == T and full.relative_rotations.shape == (2, 3, 3)


def test_python_submodules_mirror_cpp_namespaces():
    # smplcap.body / smplcap.nets are C++ smplcap::body / smplcap::nets; the top level keeps the short form.
    assert smplcap.body.SMPL is smplcap.SMPL and smplcap.nets.Hmr is smplcap.Hmr
    assert smplcap.nets.load_checkpoint is smplcap.load_checkpoint and smplcap.body.smpl_parents is smplcap.smpl_parents
    assert smplcap.body.joint_map("coco18")[0] == 10  # the right ankle is OpenPose COCO-18's joint 10
    # C++ names beside the short ones.
    native = lambda f: getattr(f, "__wrapped__", f)  # noqa: E731  (path arguments: one wrapper per name)
    assert native(smplcap.mocap.compare_to_reference) is native(smplcap.mocap.compare)
    assert native(smplcap.mocap.synthetic_capture_result) is native(smplcap.mocap.synthetic_result)


def test_compare_cli_recovers_the_shift(tmp_path, body):
    T = 150
    poses, transl = motion(T)
    betas = torch.zeros(1, 10, dtype=torch.float64)
    r = smplcap.mocap.synthetic_result(body, poses, betas, transl)
    write_result_h5(tmp_path / "result.h5", r)
    # Reference: the ground truth with its clock 0.5 s ahead, at 60 fps, in metres.
    rp, rt = motion(330, fps=60.0, shift=0.5)
    ref = smplcap.bvh.write(tmp_path / "ref.bvh", body=body, betas=betas, poses=rp, transl=rt, fps=60, unit="m")
    out = tmp_path / "cmp"
    # The camera is level by construction (--up camera); the default estimates the vertical from
    # the body, which this motion's periodically bent right knee tilts by 0.7 degrees (below).
    res = run("compare", tmp_path / "result.h5", ref, "--up", "camera", "--out", out)
    j = json.loads((out / "comparison.json").read_text())
    assert abs(j["time_offset_s"] - 0.5) < 0.01, res.stdout
    ms = {m["name"]: m for m in j["measures"]}
    assert ms["height"]["max"] < 0.1 and ms["knee_angle"]["max"] < 0.1
    w = smplcap.mocap.world_motion(body, r)
    assert 0 < w["tilt_deg"] < 1.5 and w["up_frames"] > 10
    body_up = smplcap.compare(str(tmp_path / "result.h5"), ref)
    assert body_up["measures"]["height"]["max"] < 1.5
    assert j["has_lsp14"] and j["mpjpe_mm"] < 2
    assert (out / "height.png").exists() and (out / "knee_angle.png").exists()
    d = smplcap.compare(str(tmp_path / "result.h5"), ref, measures=["knee_angle"])
    assert abs(d["time_offset_s"] - 0.5) < 0.01 and list(d["measures"]) == ["knee_angle"]
    # Python writes what `compare --out` writes (mocap::write_comparison): the same text, JSON and figures.
    py_out = tmp_path / "py_cmp"
    p = smplcap.compare(tmp_path / "result.h5", ref, up="camera", out=py_out)
    assert [pathlib.Path(f).name for f in p["files"]] == ["comparison.txt", "comparison.json", "height.png", "knee_angle.png"]
    assert (py_out / "comparison.txt").read_text() == p["text"] == (out / "comparison.txt").read_text()
    assert json.loads((py_out / "comparison.json").read_text()) == j


def test_compare_known_offset_from_cli_and_python(tmp_path, body):
    """--offset S (Python time_offset=S) is used instead of the search (issue 32: a clip whose true
    offset is 0 got 0.45 s from the search)."""
    T = 90
    poses, transl = motion(T)
    betas = torch.zeros(1, 10, dtype=torch.float64)
    write_result_h5(tmp_path / "result.h5", smplcap.mocap.synthetic_result(body, poses, betas, transl))
    rp, rt = motion(300, fps=60.0, shift=0.5)  # the truth: 0.5 s
    ref = smplcap.bvh.write(tmp_path / "ref.bvh", body=body, betas=betas, poses=rp, transl=rt, fps=60, unit="m")
    for offset in (0.5, 0.2):
        out = tmp_path / f"cmp{offset}"
        run("compare", tmp_path / "result.h5", ref, "--up", "camera", "--offset", offset, "--out", out)
        j = json.loads((out / "comparison.json").read_text())
        d = smplcap.compare(tmp_path / "result.h5", ref, up="camera", time_offset=offset)
        assert j["time_offset_s"] == d["time_offset_s"] == offset
        knee = {m["name"]: m for m in j["measures"]}["knee_angle"]["max"]
        assert (knee < 0.1) if offset == 0.5 else (knee > 1.0), (offset, knee)  # the wrong offset is used as given
    r = subprocess.run([cli(), "compare", str(tmp_path / "result.h5"), str(ref), "--offset", "nan"],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "--offset must be a finite number" in r.stderr, r.stderr


def test_compare_aligns_the_world_and_corrects_a_tilted_camera(tmp_path, body):
    """A camera 45 degrees round the subject and pitched 8 degrees down; straight legs. Expected:
    the heading found (45 degrees), the 3D errors those of a perfect fit, the wrist height unbiased
    by the tilt with up='body' and biased with up='camera'; frames dropped are matched by time."""
    T = 120
    poses, transl = motion(T)
    poses = poses.clone().view(T, 24, 3)
    poses[:, 5] = 0  # right knee straight
    poses = poses.view(T, 72)
    betas = torch.zeros(1, 10, dtype=torch.float64)
    ref = smplcap.bvh.write(tmp_path / "ref.bvh", body=body, betas=betas, poses=poses, transl=transl, fps=30)
    r = smplcap.mocap.synthetic_result(body, poses, betas, transl, yaw_deg=45, pitch_deg=8)
    w = smplcap.mocap.world_motion(body, r, focal=1000)
    assert w["up_frames"] == T and abs(w["tilt_deg"] - 8) < 0.05
    d = smplcap.compare(r, ref, time_offset=0, focal=1000)
    assert abs(abs(d["heading_deg"]) - 45) < 0.2, d["text"]
    assert d["mpjpe_mm"] < 1 and d["world_mpjpe_mm"] < 1 and d["accel_frames"] == T - 2, d["text"]
    assert d["measures"]["height"]["max"] < 0.1
    level = smplcap.compare(r, ref, time_offset=0, focal=1000, up="camera")
    assert level["measures"]["height"]["max"] > 2, level["text"]
    raw = smplcap.compare(r, ref, time_offset=0, focal=1000, align="none")
    assert raw["mpjpe_mm"] > 50 and raw["align"] == "none"
    keep = torch.cat([torch.arange(0, 40), torch.arange(50, T)])
    g = smplcap.compare(r.select_frames(keep), ref, time_offset=0, focal=1000)
    assert g["frames"] == T - 10 and g["accel_frames"] == (40 - 2) + (T - 50 - 2)
    assert g["mpjpe_mm"] < 1, g["text"]
    with pytest.raises(smplcap.ConfigError, match="align"):
        smplcap.compare(r, ref, align="scale")
    # The CLI takes the same choices.
    smplcap.io.write_capture_result(str(tmp_path / "r.h5"), r)
    out = tmp_path / "cmp"
    run("compare", tmp_path / "r.h5", ref, "--focal", "1000", "--up", "camera", "--align", "none", "--out", out)
    j = json.loads((out / "comparison.json").read_text())
    assert j["align"] == "none" and j["accel_error_unit"].startswith("mm/frame^2")
    level_raw = smplcap.compare(r, ref, focal=1000, up="camera", align="none")
    assert abs(j["mpjpe_mm"] - level_raw["mpjpe_mm"]) < 1e-6 and level_raw["mpjpe_mm"] > raw["mpjpe_mm"]


def test_a_rendered_tilted_camera_is_levelled(tmp_path, body):
    """The demo's scene rendered by the data generator with camera 1 pitched 10 degrees down (its own
    camera code, data/synthetic.cpp), fitted perfectly in that camera's frame. Expected: the
    renderer's camera and synthetic_result's are one convention (two implementations); up='body'
    finds the 10 degrees from the standing frames and the right wrist's height above the floor is
    the rendered truth's; up='camera' leaves the tilt in it (0.7 m from the root x sin 10 degrees is
    about 12 cm, more than the paper's 2.5-5 cm errors)."""
    out = tmp_path / "clip"
    smplcap.data.make_synthetic_data(body, str(out), format="ipi", count=90, sequences=1, seed=3, width=160,
                                     height=120, focal=140, motion="arm_raise", camera_separation_deg=75,
                                     camera_tilt_deg=10, floor=True)
    subject = json.loads((out / "subject01" / "subject.json").read_text())
    R1 = torch.tensor(subject["cameras"][1]["R"], dtype=torch.float64)
    assert torch.allclose(R1, smplcap.mocap.synthetic_camera_rotation(75, 10), atol=1e-6)
    level = torch.tensor(subject["cameras"][0]["R"], dtype=torch.float64)
    assert torch.allclose(level, smplcap.mocap.synthetic_camera_rotation(0, 0), atol=1e-6)
    gt = np.load(out / "ground_truth.npz")
    pose = torch.from_numpy(gt["pose"][0]).double()
    r = smplcap.mocap.synthetic_result(body, pose, torch.from_numpy(gt["betas"][:1]).double(),
                                       torch.from_numpy(gt["transl"][0]).double(), focal=140, width=160, height=120,
                                       yaw_deg=75, pitch_deg=10)
    # The fit's global orientation is the rendered camera's rotation times the body's.
    R_body = smplcap.geometry.batch_rodrigues(pose[:, :3])
    R_fit = smplcap.geometry.batch_rodrigues(r.poses[:, :3])
    assert torch.allclose(R_fit, R1 @ R_body, atol=1e-6)
    w = smplcap.mocap.world_motion(body, r, focal=140)
    assert abs(w["tilt_deg"] - 10) < 0.1 and w["up_frames"] > 10, (w["tilt_deg"], w["up_frames"])
    truth = out / "subject01" / "motion.bvh"
    d = smplcap.compare(r, truth, time_offset=0, focal=140)
    assert d["measures"]["height"]["max"] < 0.5, d["text"]
    flat = smplcap.compare(r, truth, time_offset=0, focal=140, up="camera")
    assert flat["measures"]["height"]["max"] > 8, flat["text"]


def test_write_motion_outputs(tmp_path, body):
    poses, transl = motion(6)
    r = smplcap.mocap.synthetic_result(body, poses, torch.zeros(1, 10, dtype=torch.float64), transl, width=160,
                                       height=120, focal=250)
    write_result_h5(tmp_path / "result.h5", r)
    w = smplcap.write_motion_outputs(tmp_path / "result.h5", "", tmp_path / "out", max_frames=3)
    assert pathlib.Path(w["bvh"]).exists() and pathlib.Path(w["overlay"]).stat().st_size > 1000
    assert sorted(pathlib.Path(p).name for p in w["plots"]) == ["knee_angle.png", "trajectories.png", "wrist_height.png"]
    assert smplcap.bvh.read(w["bvh"]).num_frames == 6


def test_write_capture_folder_is_what_capture_writes(tmp_path, body):
    # The capture folder (mocap/capture_folder.h): result.h5 (read back the same), loss_curves.png when
    # the result has loss curves, the motion outputs beside them; none for a result without curves.
    poses, transl = motion(6)
    r = smplcap.mocap.synthetic_result(body, poses, torch.zeros(1, 10, dtype=torch.float64), transl, width=160,
                                       height=120, focal=250)
    r.loss = {"loss_2d": torch.linspace(2.0, 1.0, 10).view(1, 10), "loss_smooth": torch.full((1, 10), 0.5)}
    w = smplcap.mocap.write_capture_folder(r, "", tmp_path / "cap", overlay=False)
    names = sorted(p.name for p in (tmp_path / "cap").iterdir())
    assert names == ["knee_angle.png", "loss_curves.png", "motion.bvh", "result.h5", "trajectories.png",
                     "wrist_height.png"], names
    assert w["result"] == str(tmp_path / "cap" / "result.h5") and w["loss_plot"].endswith("loss_curves.png")
    back = smplcap.io.read_capture_result(w["result"])
    assert back.num_frames == 6 and torch.allclose(back.poses, r.poses, atol=1e-6) and sorted(back.loss) == sorted(r.loss)
    assert smplcap.bvh.read(w["bvh"]).num_frames == 6
    r.loss = {}
    w = smplcap.write_capture_folder(r, "", tmp_path / "fused", overlay=False)
    assert w["loss_plot"] == "" and not (tmp_path / "fused" / "loss_curves.png").exists()
    assert (tmp_path / "fused" / "result.h5").exists()


def test_plots_are_rgb_pictures():
    # render/plot.h through smplcap.render: RGB [H, W, 3] uint8; the first curve's colour is the
    # palette's RGB (20, 90, 200) (OpenCV's BGR (200, 90, 20) stays inside).
    x = np.linspace(0, 1, 40)
    img = np.asarray(smplcap.render.plot_curves(x, [x ** 2], ["x^2"], width=400, height=300))
    assert img.shape == (300, 400, 3) and img.dtype == np.uint8
    first = (img == (20, 90, 200)).all(2).sum()
    assert first > 30 and (img == (200, 90, 20)).all(2).sum() == 0
    s = np.asarray(smplcap.render.plot_series([("loss", list(range(10)), [2.0 ** -i for i in range(10)]),
                                              ("val", [0, 9], [0.5, 0.25])], log_y=True, width=400, height=300))
    assert s.shape == (300, 400, 3) and (s == (20, 90, 200)).all(2).sum() > 30
    empty = np.asarray(smplcap.render.plot_series([], log_y=True, width=400, height=300))
    assert (empty == (20, 90, 200)).all(2).sum() == 0
    st = np.asarray(smplcap.render.plot_stacked(x, [x + 1, np.zeros(40)], ["a", "b"], log_y=True, width=400, height=300))
    assert st.shape == (300, 400, 3)
    assert (st[:150] == (20, 90, 200)).all(2).sum() > 30 and (st[150:] == (20, 90, 200)).all(2).sum() == 0


def test_bvh_write_swapped_arguments_name_the_result_type(tmp_path):
    # The message names the type the API has (smplcap.io.CaptureResult), not one it does not.
    with pytest.raises(TypeError, match=r"smplcap\.io\.CaptureResult\), got the BVH path") as e:
        smplcap.bvh.write(tmp_path / "result.h5", tmp_path / "motion.bvh")
    assert hasattr(smplcap.io, "CaptureResult") and "MotionResult" not in str(e.value)
    with pytest.raises(TypeError, match="did you swap the arguments"):
        smplcap.bvh.write(smplcap.io.CaptureResult(), "motion.bvh")
