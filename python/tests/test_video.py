# SPDX-License-Identifier: BSD-3-Clause
"""Video refinement from Python: refine_video on numpy and torch inputs, options, OpenPose
input, the capture result file and `smplcap capture` end to end."""
import inspect
import json
import math
import pathlib
import re

import h5py
import numpy as np
import pytest
import torch

import smplcap
from cli_util import run


@pytest.fixture(scope="module")
def small(synthetic_model_path):
    torch.manual_seed(0)
    hmr = smplcap.Hmr(depth=18, input_size=64)
    hmr.eval()
    return hmr, smplcap.SMPL(synthetic_model_path)


def test_refine_video_numpy_and_torch_agree_and_weights_stay(small):
    hmr, body = small
    rng = np.random.default_rng(0)
    z = np.maximum(rng.normal(size=(8, 512)), 0).astype(np.float32)
    kp = rng.uniform(-0.5, 0.5, (8, 19, 3)).astype(np.float32)
    kp[..., 2] += 0.5  # confidences in [0, 1]
    before = {k: v.clone() for k, v in hmr.state_dict().items()}
    a = smplcap.refine_video(hmr, body, features=z, keypoints=kp, iterations=3, lr=0.01, progress=False)
    b = smplcap.refine_video(hmr, body, features=torch.from_numpy(z), keypoints=torch.from_numpy(kp[..., :2]),
                             confidences=torch.from_numpy(kp[..., 2]), iterations=3, lr=0.01, progress=False)
    assert torch.equal(a.theta, b.theta)
    assert a.theta.shape == (8, 85) and a.joints.shape == (8, 24, 3) and a.keypoints_2d.shape == (8, 19, 2)
    assert set(a.losses) == {"2d", "3d_init", "smooth", "height", "total"} and a.losses["total"].shape == (1, 3)
    assert math.isnan(a.height_init)
    for k, v in hmr.state_dict().items():
        assert torch.equal(v, before[k]), k


def test_options_and_errors(small):
    hmr, body = small
    r = smplcap.VideoRefiner(hmr, body, iterations=7, height=1.8, tpose_frame=0)
    assert r.options["iterations"] == 7 and r.options["height"] == 1.8 and r.options["weight_init"] == 100.0
    with pytest.raises(smplcap.ConfigError, match="unknown option 'iteratons'"):
        smplcap.VideoRefiner(hmr, body, iteratons=3)
    kp = np.zeros((4, 19, 2), np.float32)
    kp[2, 5, 0] = np.nan
    with pytest.raises(ValueError, match="frame 2"):
        r.refine(np.ones((4, 512), np.float32), kp, np.ones((4, 19), np.float32))
    with pytest.raises(smplcap.ConfigError, match="exactly one"):
        smplcap.refine_video(hmr, body, keypoints=kp)


def test_refine_options_are_the_cpp_defaults_and_the_stubs_show_them(small):
    # One list (python/src/bind_video.cpp) sets the options, reads them back and writes the stubs.
    hmr, body = small
    rows = smplcap.video.refine_options()
    assert {n: d for n, _, d in rows} == smplcap.VideoRefiner(hmr, body).options
    assert dict((n, d) for n, _, d in rows)["iterations"] == 100 and dict((n, t) for n, t, _ in rows)["height"] == "Optional[float]"
    stub = (pathlib.Path(__file__).resolve().parents[1] / "smplcap" / "_smplcap" / "video.pyi").read_text()
    capture = next(line for line in stub.splitlines() if line.startswith("def capture("))
    for n, t, d in smplcap._smplcap.video.capture_options() + rows:
        assert f"{n}: {t} = {d!r}" in capture, n
    assert "**kwargs" not in capture


def _cpp_option_defaults(header, struct):
    """{name: (C++ type, default as Python)} of the TORCH_ARG fields of `struct` in `header`, read from
    the header's text: the independent record of what the bindings' tables must show."""
    text = (pathlib.Path(__file__).resolve().parents[2] / "libsmplcap" / "include" / "smplcap" / header).read_text()
    body = re.search(r"struct %s \{(.*?)\n\};" % struct, text, re.S).group(1)
    out = {}
    for cpp, name, v in re.findall(r"TORCH_ARG\((.+?), (\w+)\) = (.*?);", body):
        v = v.strip()
        py = (v[1:-1] if v.startswith('"') else {"true": True, "false": False}.get(v)
              if v in ("true", "false") else (None if cpp == "at::Tensor" else []) if v == "{}"
              else float(v) if cpp == "double" else int(v) if re.fullmatch(r"-?\d+", v) else v)
        out[name] = (cpp, py)
    return out


def test_fuse_and_export_options_are_the_cpp_defaults_and_the_stubs_show_them():
    # python/src/bind_mocap.cpp's OptionField tables (bind.h) against the C++ headers' own defaults.
    py_type = {"double": "float", "int": "int", "int64_t": "int", "bool": "bool", "std::string": "str",
               "std::vector<double>": "List[float]", "std::vector<int64_t>": "List[int]",
               "at::Tensor": "Optional[torch.Tensor]"}
    fuse_cpp = _cpp_option_defaults("mocap/fuse.h", "FuseOptions")
    export_cpp = _cpp_option_defaults("mocap/export.h", "ExportOptions")
    root_cpp = _cpp_option_defaults("mocap/motion.h", "RootMotionOptions")
    export_cpp.pop("root")  # its focal and up are export's options
    export_cpp.update({k: root_cpp[k] for k in ("focal", "up")})
    stub = (pathlib.Path(__file__).resolve().parents[1] / "smplcap" / "_smplcap" / "mocap.pyi").read_text().splitlines()
    for rows, cpp, defs, wrapper in [(smplcap.mocap.fuse_options(), fuse_cpp, ("def fuse(", "def fuse_results("), smplcap.fuse),
                                     (smplcap.mocap.export_options(), export_cpp, ("def export_result(",), smplcap.export)]:
        assert sorted(n for n, _, _ in rows) == sorted(cpp), "every C++ option, and only those"
        for n, t, d in rows:
            assert t == py_type[cpp[n][0]] and d == cpp[n][1] and type(d) is type(cpp[n][1]), (n, t, d, cpp[n])
        for start in defs:
            line = next(x for x in stub if x.startswith(start))
            assert "**kwargs" not in line
            for n, t, d in rows:
                assert f"{n}: {t} = {d!r}" in line, (start, n)
        params = inspect.signature(wrapper).parameters
        for n, t, d in rows:
            if n != "weights":  # smplcap.fuse(results, weights=None, ...): None = C++'s default
                assert params[n].default == d and params[n].kind == inspect.Parameter.KEYWORD_ONLY, n
    assert export_cpp["precision"][1] == 6 and fuse_cpp["reference"][1] == 0  # the parser reads the headers
    # The tables set the options: an unknown one or a value of another type is refused, naming it.
    with pytest.raises(smplcap.ConfigError, match="unknown option 'precison'.*precision"):
        smplcap.mocap.export_result(None, "x.bvh", precison=3)
    with pytest.raises(smplcap.ConfigError, match="option 'reference' expects int"):
        smplcap.mocap.fuse_results([], reference="first")
    with pytest.raises(smplcap.ConfigError, match="weights are a keyword option|weights="):
        smplcap.mocap.fuse(["a.h5"], [0.5, 0.5])


def _openpose_body25_folder(d):
    """Four frames as OpenPose 1.3 writes them (--write_json, BODY_25), in the layout of the
    openpose_body25_seq sample (not shipped: no licence): "version", per person "person_id" [-1],
    75 pose values and the face / hand / 3D arrays; joint 15 undetected (0, 0, 0)."""
    rng = np.random.default_rng(5)
    d.mkdir()
    for t in range(4):
        pose = np.column_stack([rng.uniform(200, 300, 25), rng.uniform(200, 430, 25), rng.uniform(0.05, 0.9, 25)])
        pose[15] = 0
        person = {"person_id": [-1], "pose_keypoints_2d": [round(v, 6) for v in pose.ravel().tolist()]}
        for k in ("face_keypoints_2d", "hand_left_keypoints_2d", "hand_right_keypoints_2d", "pose_keypoints_3d",
                  "face_keypoints_3d", "hand_left_keypoints_3d", "hand_right_keypoints_3d"):
            person[k] = []
        (d / f"1_{t:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": [person]},
                                                                 separators=(",", ":")))
    return d


def _check_openpose_body25(folder):
    kp = smplcap.io.read_openpose(str(folder))
    assert kp.shape == (4, 1, 19, 3)
    frames = smplcap.io.read_openpose(str(folder), padded=False)
    assert len(frames) == 4 and frames[0].shape == (1, 19, 3)
    # Right ankle = BODY_25 joint 11, straight from the JSON.
    first = sorted(folder.glob("*_keypoints.json"))[0]
    raw = np.asarray(json.loads(first.read_text())["people"][0]["pose_keypoints_2d"]).reshape(25, 3)
    np.testing.assert_allclose(kp[0, 0, 0].numpy(), raw[11], rtol=1e-6)
    track, chosen = smplcap.video.track_person(kp)
    assert track.shape == (4, 19, 3) and chosen == [0, 0, 0, 0]


def test_read_openpose_body25_sequence(tmp_path):
    _check_openpose_body25(_openpose_body25_folder(tmp_path / "openpose"))
    # The real sequence too where SMPLCAP_EXTERNAL_DATA holds it (CI has the folder above only).
    from conftest import EXTERNAL_DATA, SAMPLES
    for base in (SAMPLES, EXTERNAL_DATA):
        if (base / "openpose_body25_seq").is_dir():
            _check_openpose_body25(base / "openpose_body25_seq")
            break


def test_capture_cli_end_to_end(tmp_path, synthetic_model_path):
    ckpt = tmp_path / "gen.pt"
    run("init-checkpoint", ckpt, "--depth", 18, "--seed", 1)
    frames, kpdir = tmp_path / "frames", tmp_path / "kp"
    frames.mkdir()
    kpdir.mkdir()
    rng = np.random.default_rng(0)
    T = 5
    for t in range(T):
        smplcap.io.write_image(str(frames / f"f{t:03d}.png"), torch.from_numpy(rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)))
        kp = np.zeros((25, 3))
        kp[:, 0] = np.linspace(120, 200, 25) + 2 * t
        kp[:, 1] = np.linspace(30, 210, 25)
        kp[:, 2] = 0.8
        if t == 2:
            kp[:, 2] = 0  # undetected frame
            kp[:, :2] = 0
        (kpdir / f"v_{t:012d}_keypoints.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": kp.ravel().tolist()}]}))
    out = tmp_path / "out"
    r = run("capture", frames, "--keypoints", kpdir, "--checkpoint", ckpt, "--model", synthetic_model_path,
            "--height", 1.7, "--tpose-frame", 0, "--iterations", 4, "--out", out)
    assert "refining" in r.stdout + r.stderr
    with h5py.File(out / "result.h5", "r") as f:
        for k in ("theta", "theta_init", "poses", "betas", "cameras", "joints", "joints_init", "keypoints",
                  "keypoints_2d", "keypoints_2d_init", "detections", "crop_to_image", "frame_index", "loss/total"):
            assert k in f, k
        assert f["theta"].shape == (T, 85) and f["crop_to_image"].dtype == np.float64
        assert list(f["frame_index"][:]) == list(range(T))
        assert f.attrs["tpose_frame"] == 0 and f.attrs["height"] == pytest.approx(1.7)
        assert f["loss/total"].shape == (1, 4)
        # keypoints_2d = crop_to_image applied to the Eq. (3) projection of keypoints with cameras.
        A, k3, cam = f["crop_to_image"][:], f["keypoints"][:], f["cameras"][:]
        xn = cam[:, None, :1] * k3[..., :2] + cam[:, None, 1:]
        np.testing.assert_allclose(f["keypoints_2d"][:], np.einsum("nij,npj->npi", A[:, :, :2], xn) + A[:, None, :, 2],
                                   rtol=1e-4, atol=1e-3)
        # Frame 2 had no detection: the detection check flags it missing (bit 8) and fills it from
        # its good neighbours, linearly in time, at a lower confidence (video/track.h).
        flags = f["detection_flags"][:]
        assert flags[2] & 8 and not flags[[0, 1, 3, 4]].any()
        det = f["detections"][:]
        np.testing.assert_allclose(det[2, :, :2], 0.5 * (det[1, :, :2] + det[3, :, :2]), atol=1e-3)
        assert (det[2, :, 2] <= det[1, :, 2]).all() and det[2, :, 2].max() < det[1, :, 2].max()
    assert (out / "loss_curves.png").stat().st_size > 1000
    d = smplcap.io.read_capture_result(str(out / "result.h5"))
    assert isinstance(d, smplcap.io.CaptureResult)
    assert d.theta.shape == (T, 85) and d.projection == "paper" and d.detections.shape == (T, 19, 3)
    assert d.fps == 0 and d.frame_rate() == 30  # an image folder has no frame rate (unknown, stored as 0)
    # --fps gives the frame rate an image folder lacks (the library's CaptureOptions.fps, not a CLI patch).
    out25 = tmp_path / "out25"
    run("capture", frames, "--keypoints", kpdir, "--checkpoint", ckpt, "--model", synthetic_model_path,
        "--iterations", 1, "--fps", 25, "--no-overlay", "--out", out25)
    assert smplcap.io.read_capture_result(out25 / "result.h5").fps == 25
    # The motion-capture outputs come from the same command.
    for name in ("motion.bvh", "trajectories.png", "wrist_height.png", "knee_angle.png"):
        assert (out / name).stat().st_size > 100, name
    assert (out / "overlay.mp4").exists() or (out / "overlay.avi").exists()
    b = smplcap.bvh.read(out / "motion.bvh")
    assert len(b.names) == 24 and b.positions.shape[0] == T
