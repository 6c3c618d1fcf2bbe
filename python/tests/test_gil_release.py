# SPDX-License-Identifier: BSD-3-Clause
"""Every binding that releases the GIL, called from Python on small synthetic inputs.

`smplcap.video.capture` used to build its result dict with the GIL released and died with SIGSEGV
in PyDict_New: a Python object made or touched without the GIL crashes the interpreter, and only a
call from Python shows it. Each test here calls long-running bindings while a Python thread runs
beside them (so a missing GIL would also race with it) and with a Python log sink installed (the
library calls it from inside the released scope; the sink takes the GIL back itself)."""
import json
import pathlib
import subprocess
import threading

import numpy as np
import pytest
import torch

import smplcap
from cli_util import cli  # noqa: E402


@pytest.fixture(autouse=True)
def python_beside_the_calls():
    """A Python thread allocating objects while the test runs, and a Python log sink."""
    stop = threading.Event()
    ticks = [0]

    def spin():
        while not stop.is_set():
            ticks[0] += len({"a": [1, 2, 3], "b": (4, 5)})

    messages = []
    smplcap.set_log_sink(lambda level, msg: messages.append(msg))
    t = threading.Thread(target=spin, daemon=True)
    t.start()
    yield messages
    stop.set()
    t.join()
    smplcap.set_log_sink(None)
    assert ticks[0] > 0


@pytest.fixture(scope="module")
def body(synthetic_model_path):
    return smplcap.SMPL(synthetic_model_path)


@pytest.fixture(scope="module")
def hmr():
    torch.manual_seed(0)
    return smplcap.Hmr(depth=18, input_size=64).eval()


def write_clip(root, T=4, width=160, height=120):
    """A folder of frames and one of OpenPose BODY_25 files, one person moving right."""
    frames, kp = root / "frames", root / "openpose"
    frames.mkdir()
    kp.mkdir()
    rng = np.random.default_rng(0)
    for t in range(T):
        img = torch.from_numpy(rng.integers(0, 255, (height, width, 3), dtype=np.uint8))
        smplcap.io.write_image(str(frames / f"f{t:03d}.png"), img)
        k = np.zeros((25, 3))
        k[:, 0] = np.linspace(60, 100, 25) + 2 * t
        k[:, 1] = np.linspace(15, 105, 25)
        k[:, 2] = 0.8
        (kp / f"clip_{t:012d}_keypoints.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": k.ravel().tolist()}]}))
    return frames, kp


def test_video_capture_returns_the_one_result_type(tmp_path, hmr, body, synthetic_model_path, python_beside_the_calls):
    frames, kp = write_clip(tmp_path, T=4)
    # The wrappers and the native objects both work (the second is what the first unwraps to).
    for h, b in ((hmr, body), (hmr._native_object(), body._native_object())):
        r = smplcap.video.capture(str(frames), str(kp), h, b, iterations=2, model_path=synthetic_model_path)
        assert isinstance(r, smplcap.io.CaptureResult)
        assert r.num_frames == 4 and r.theta.shape == (4, 85) and r.theta_init.shape == (4, 85)
        assert r.keypoints_2d.shape == (4, 19, 2) and r.detections.shape == (4, 19, 3)
        assert r.loss["total"].shape == (1, 2)
        assert r.fps == 0 and r.frame_rate() == smplcap.io.DEFAULT_FPS  # an image folder has no rate
    # The progress lines reached the Python sink from inside the released scope.
    assert any("refining" in m for m in python_beside_the_calls), python_beside_the_calls
    # One class in both directions: written, read back, converted to a dict and back.
    smplcap.io.write_capture_result(tmp_path / "r.h5", r)
    back = smplcap.io.read_capture_result(tmp_path / "r.h5")
    assert isinstance(back, smplcap.io.CaptureResult) and back.source == str(tmp_path / "r.h5")
    np.testing.assert_allclose(back.theta.numpy(), r.theta.double().numpy(), rtol=1e-6, atol=1e-6)
    assert back.detections is not None and back.theta_init is not None and back.joints_init is not None
    d = back.to_dict()
    assert set(d) >= {"theta", "poses_init", "detections", "loss", "fps", "smplcap_version"}
    again = smplcap.io.CaptureResult(d)
    assert torch.equal(again.theta, back.theta) and again.model == synthetic_model_path
    with pytest.raises(smplcap.ConfigError, match="unknown field 'thetta'"):
        smplcap.io.CaptureResult({"thetta": back.theta})
    # The outputs take the in-memory result.
    w = smplcap.write_motion_outputs(r, "", tmp_path / "out", overlay=False)
    assert pathlib.Path(w["bvh"]).stat().st_size > 100 and len(w["plots"]) == 3


def test_refiner_bindings(hmr, body):
    N = 3
    g = torch.Generator().manual_seed(1)
    frames = torch.randn(N, 3, 64, 64, generator=g)
    kp = torch.rand(N, 19, 2, generator=g) * 1.2 - 0.6
    conf = torch.ones(N, 19)
    r = smplcap.VideoRefiner(hmr, body, iterations=2, progress=False)
    z = r.encode(frames)
    assert z.shape[0] == N
    a = r.refine(z, kp, conf)
    b = r.refine_frames(frames, kp, conf)
    assert a.theta.shape == (N, 85) and b.theta.shape == (N, 85)
    assert a.losses["total"].shape == (1, 2)


def test_body_bindings(body):
    B = 2
    pose = torch.zeros(B, 72)
    betas = torch.zeros(B, 10)
    out = body(betas=betas, pose=pose)  # SMPL._from_arrays, then forward
    native = body._native_object()
    assert torch.allclose(native.forward(betas=betas, pose=pose).joints, out.joints)
    assert torch.allclose(native(betas=betas, pose=pose).joints, out.joints)
    assert native.forward_joints(betas=betas, pose=pose).joints.shape == out.joints.shape


def test_io_bindings(tmp_path, body):
    arrays = {"a": torch.arange(6.0).view(2, 3), "b": torch.ones(4, dtype=torch.int64)}
    smplcap.io.write_npz(str(tmp_path / "x.npz"), arrays)
    smplcap.io.write_array_dict(str(tmp_path / "x.h5"), arrays)
    assert torch.equal(smplcap.io.read_npz(str(tmp_path / "x.npz"))["a"], arrays["a"])
    poses = torch.zeros(3, 72, dtype=torch.float64)
    smplcap.bvh.write(tmp_path / "m.bvh", body=body, betas=torch.zeros(1, 10), poses=poses)
    d = smplcap.io.read_bvh(str(tmp_path / "m.bvh"))
    smplcap.io.write_bvh(str(tmp_path / "copy.bvh"), d)
    assert smplcap.io.read_bvh(str(tmp_path / "copy.bvh"))["num_frames"] == 3


def test_nets_bindings():
    net = smplcap.Hmr(depth=18).eval()  # the native constructor releases the GIL
    img = np.full((80, 60, 3), 128, dtype=np.uint8)
    p = net.predict([img], boxes=[[5.0, 5.0, 50.0, 70.0]])  # Hmr.predict releases it while predicting
    assert p is not None


@pytest.fixture(scope="module")
def sets(tmp_path_factory):
    d = tmp_path_factory.mktemp("gil_sets")
    for fmt, sub, n in (("h36m", "h36m", 6), ("mocap", "mocap", 16)):
        subprocess.run([cli(), "-q", "make-synthetic-data", "--format", fmt, "--count", str(n), "--seed", "1",
                        "--width", "96", "--height", "96", "--focal", "180", "--out", str(d / sub)],
                       check=True, capture_output=True, timeout=300)
    return d


def test_data_bindings(sets):
    ds = smplcap.data.H36M(str(sets / "h36m" / "h36m_train.h5"), crop_size=32)
    s = ds[0]  # data.load_sample
    assert s["image"].shape == (3, 32, 32)
    mocap = smplcap.data.read_mocap(str(sets / "mocap" / "mocap.npz"))
    loader = smplcap.data.MixedLoader([ds.annotations], [1.0], [mocap], batch_size=2, mocap_factor=1, num_workers=1,
                                      crop_size=32)
    assert loader.next()["images"].shape == (2, 3, 32, 32)
    assert loader.batch(0)["images"].shape == (2, 3, 32, 32)


def test_train_bindings(sets, tmp_path):
    cfg = {
        "run": {"dir": str(tmp_path / "run"), "threads": 1, "seed": 3, "log_every": 1, "checkpoint_every": 0},
        "model": {"depth": 18, "input_size": 32},
        "data": {"train": [{"path": str(sets / "h36m" / "h36m_train.h5"), "format": "h36m"}],
                 "mocap": [{"path": str(sets / "mocap" / "mocap.npz")}],
                 "batch_size": 2, "mocap_factor": 1, "num_workers": 0},
        "optim": {"epochs_adam": 1, "epochs_sgd": 0, "steps_per_epoch": 1},
    }
    s = smplcap.train(cfg)  # train.train_text
    assert s["steps"] == 1
    again = smplcap.train(None, resume=tmp_path / "run")  # train.resume (already finished)
    assert again["steps"] == 1
    m = smplcap.evaluate(tmp_path / "run" / "checkpoints" / "latest.pt", cfg)  # train.evaluate_text
    assert m["val/mpjpe"] > 0


def test_pose_fit_binding(body, python_beside_the_calls):
    idx = [1, 2, 4, 5, 7, 8, 12, 15, 16, 17, 18, 19, 20, 21]
    targets = body.forward_joints(pose=torch.zeros(3, 72)).joints[:, idx]
    fit = smplcap.data.fit_poses_to_joints(body, targets, idx, iterations=20, progress=True)  # data/motions.h
    assert fit["poses"].shape == (3, 72) and fit["residual_mm"].shape == (3,)
