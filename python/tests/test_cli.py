# SPDX-License-Identifier: BSD-3-Clause
"""The `smplcap` command line end to end: body-demo's picture, and predict's JSON / HDF5 / overlay
checked against the projection formula (SPEC.md Eq. 3 and the §5 crop) applied by hand."""
import json
import os
import pathlib
import subprocess

import h5py
import numpy as np
import pytest
import torch

import smplcap
from cli_util import cli, run  # noqa: E402






def test_body_demo_writes_mesh_joints_and_picture(tmp_path):
    run("body-demo", "--out", tmp_path)
    obj = (tmp_path / "posed.obj").read_text().splitlines()
    assert sum(1 for line in obj if line.startswith("v ")) == 6890
    joints = json.loads((tmp_path / "posed_joints.json").read_text())
    assert len(joints["joints"]) == 24 and 1.6 < joints["height_m"] < 1.8
    img = smplcap.io.read_image(str(tmp_path / "posed.png")).numpy()
    assert img.shape == (512, 1024, 3)
    # Both halves (rest pose, posed) show a body: many non-white pixels, white corners.
    for half in (img[:, :512], img[:, 512:]):
        assert (half.min(2) < 200).mean() > 0.05
        assert (half[:8, :8] == 255).all()


@pytest.mark.parametrize("size", [224, 128])
def test_predict_writes_parameters_and_overlay(tmp_path, synthetic_model_path, size):
    # 128: the small config's input size; predict crops at the checkpoint's own size.
    ckpt = tmp_path / "gen.pt"
    run("init-checkpoint", ckpt, "--depth", 18, "--input-size", size, "--seed", 3)
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (300, 400, 3), dtype=np.uint8)
    smplcap.io.write_image(str(tmp_path / "frame.png"), torch.from_numpy(image))
    # OpenPose BODY_25 for one person: a box from (150, 40) to (250, 280).
    kp = np.zeros((25, 3))
    kp[:, 0] = np.linspace(150, 250, 25)
    kp[:, 1] = np.linspace(40, 280, 25)
    kp[:, 2] = 0.9
    (tmp_path / "kp.json").write_text(json.dumps({"version": 1.3, "people": [{"pose_keypoints_2d": kp.ravel().tolist()}]}))
    out = tmp_path / "out"
    run("predict", "--checkpoint", ckpt, "--model", synthetic_model_path, "--image", tmp_path / "frame.png",
        "--keypoints", tmp_path / "kp.json", "--out", out)
    j = json.loads((out / "frame_smpl.json").read_text())
    assert len(j["theta"]) == 85 and len(j["pose"]) == 72 and len(j["betas"]) == 10
    with h5py.File(out / "frame_smpl.h5", "r") as f:
        assert f["theta"].shape == (1, 85)
        np.testing.assert_allclose(f["theta"][0], j["theta"], rtol=1e-6, atol=1e-6)
        k3 = f["keypoints3d"][0]
        k2 = f["keypoints2d"][0]
        cam = f["cam"][0]
        center, scale = f["crop_center"][0], float(f["crop_scale"][0])
    # The keypoint box centre is the crop centre; its diagonal is scaled to 150/224 of the crop side
    # (SPEC.md §5's 150 px at 224, the same framing at the checkpoint's 128 px).
    np.testing.assert_allclose(center, [200.0, 160.0], atol=1e-3)
    assert scale == pytest.approx(150.0 * size / 224 / np.hypot(100.0, 240.0), rel=1e-5)
    # Eq. (3) in the normalised crop, then crop pixels back to the original image.
    expect = (cam[0] * k3[:, :2] + cam[1:]) * (size / 2) / scale + center
    np.testing.assert_allclose(k2, expect, rtol=1e-4, atol=1e-2)
    np.testing.assert_allclose(np.asarray(j["keypoints2d"]).reshape(-1, 2), k2, atol=1e-4)
    overlay = smplcap.io.read_image(str(out / "frame_overlay.png")).numpy()
    assert overlay.shape == image.shape
    assert (overlay != image).any()


def test_predict_errors_name_the_file(tmp_path, synthetic_model_path):
    r = subprocess.run([cli(), "predict", "--checkpoint", str(tmp_path / "missing.pt"), "--model",
                        synthetic_model_path, "--image", str(tmp_path / "none.png"), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1
    assert "none.png" in r.stderr or "missing.pt" in r.stderr
    assert "internal error" not in r.stderr


def test_body_demo_from_python_is_the_cli_run(tmp_path, synthetic_model_path):
    """smplcap.demo.run_body_demo: the same files as `smplcap body-demo`; the posed joints it reports and
    writes are SMPL's forward of body_demo_pose(), computed here independently."""
    d = smplcap.demo.run_body_demo(model=synthetic_model_path, out=tmp_path / "py")
    assert [pathlib.Path(f).name for f in d["files"]] == ["rest.obj", "posed.obj", "posed_joints.json", "posed.png"]
    body = smplcap.SMPL(synthetic_model_path, dtype="float64")
    pose = smplcap.demo.body_demo_pose()
    want = body(betas=torch.zeros(1, 10, dtype=torch.float64), global_orient=pose[:, 0], body_pose=pose[:, 1:].reshape(1, 69)).joints[0]
    assert torch.allclose(d["joints"], want, atol=1e-9)
    j = json.loads((tmp_path / "py" / "posed_joints.json").read_text())
    assert list(j["joints"]) == smplcap.smpl_joint_names()
    assert np.allclose(list(j["joints"].values()), want.numpy(), atol=1e-9)
    assert abs(j["height_m"] - d["height_m"]) < 1e-12 and d["num_vertices"] == 6890
    # Without a model: the synthetic one, written beside the outputs.
    d2 = smplcap.demo.run_body_demo(out=tmp_path / "synth")
    assert pathlib.Path(d2["model"]).name == "synthetic_smpl.h5" and d2["files"][0] == d2["model"]
