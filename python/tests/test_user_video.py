# SPDX-License-Identifier: BSD-3-Clause
"""The user's own video (issue 32): a result knows its body model and every consumer uses it; a damaged
video is reported (or refused with strict); one resolution of model names; Python reads video; units
checked at every entry; the plausibility report and the checkpoint's training record."""
import hashlib
import json
import pathlib
import struct
import subprocess

import h5py
import numpy as np
import pytest
import torch

import smplcap
from cli_util import cli, run
from models_util import require_movenet


# --- helpers -------------------------------------------------------------------------------------

def _scaled_model(src, dst, k):
    """`src` with every length scaled by k (v_template, shapedirs, posedirs): the same body at k times the size."""
    a = smplcap.io.read_array_dict(str(src))
    for key in ("v_template", "shapedirs", "posedirs"):
        a[key] = a[key] * k
    smplcap.io.write_array_dict(str(dst), a)
    return str(dst)


def _person_keypoints(T, W=320, H=240, conf=0.9, jump_frame=None):
    """[T, 19, 3] pixels: a standing figure's 19 keypoints (independent of any model), drifting right."""
    lsp = np.array([[0.45, 0.95], [0.45, 0.75], [0.46, 0.55], [0.54, 0.55], [0.55, 0.75], [0.55, 0.95],
                    [0.38, 0.55], [0.40, 0.42], [0.43, 0.28], [0.57, 0.28], [0.60, 0.42], [0.62, 0.55],
                    [0.50, 0.25], [0.50, 0.10]])
    face = np.array([[0.50, 0.15], [0.48, 0.13], [0.52, 0.13], [0.46, 0.14], [0.54, 0.14]])
    base = np.concatenate([lsp, face])  # [19, 2] fractions of a 1 x 1 box
    kp = np.zeros((T, 19, 3))
    for t in range(T):
        size = 180.0 if t != jump_frame else 30.0  # one frame far smaller: a root depth jump
        kp[t, :, 0] = W / 2 - size / 2 + 2 * t + base[:, 0] * size
        kp[t, :, 1] = H / 2 - size / 2 + base[:, 1] * size
        kp[t, :, 2] = conf
    return kp


def _write_video(path, T=5, W=160, H=120, seed=0):
    """A textured real video file (mp4, or avi where this OpenCV has no MP4 encoder); returns (path, frames)."""
    rng = np.random.default_rng(seed)
    frames = [torch.from_numpy(rng.integers(0, 255, (H, W, 3), dtype=np.uint8)) for _ in range(T)]
    with smplcap.io.VideoWriter(str(path), fps=25) as w:
        for f in frames:
            w.write(f)
    return w.path, frames


def _damage(path):
    """Zeroes the frame data near the end of a video file (the index stays): the last frames do not decode."""
    d = bytearray(pathlib.Path(path).read_bytes())
    if path.endswith(".mp4"):
        i = 0
        while i < len(d):  # top-level boxes: zero the last 30 % of 'mdat' (the frames), keep 'moov'
            size, kind = struct.unpack(">I", d[i:i + 4])[0], bytes(d[i + 4:i + 8])
            if kind == b"mdat":
                s = i + 8 + int(0.7 * (size - 8))
                d[s:i + size] = bytes(i + size - s)
            i += size
    else:  # AVI: frames first, the index (idx1) last
        s = int(0.6 * len(d))
        d[s:] = bytes(len(d) - s)
    out = str(pathlib.Path(path).with_name("damaged" + pathlib.Path(path).suffix))
    pathlib.Path(out).write_bytes(bytes(d))
    return out


def _openpose_folder(d, kp):
    d.mkdir(exist_ok=True)
    for t, k in enumerate(kp):
        smplcap.io.write_openpose_file(str(d / f"v_{t:012d}_keypoints.json"), torch.from_numpy(k[None]).float())
    return d


@pytest.fixture(scope="module")
def net():
    torch.manual_seed(0)
    return smplcap.Hmr(depth=18, input_size=64).eval()


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    p = tmp_path_factory.mktemp("ckpt") / "g.pt"
    run("init-checkpoint", p, "--depth", 18, "--input-size", 64, "--seed", 1)
    return str(p)


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """Five 320 x 240 frames (a folder) and one person's keypoints in pixels."""
    d = tmp_path_factory.mktemp("clip")
    rng = np.random.default_rng(1)
    (d / "frames").mkdir()
    for t in range(5):
        smplcap.io.write_image(str(d / "frames" / f"f{t:03d}.png"),
                               torch.from_numpy(rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)))
    kp = _person_keypoints(5)
    _openpose_folder(d / "kp", kp)
    return d, kp


def _rest_span_bvh(path):
    """Head-to-lowest-foot height of a BVH's skeleton in its rest pose (offsets accumulated), file units."""
    b = smplcap.io.read_bvh(str(path))
    pos = np.zeros((len(b["names"]), 3))
    for j, p in enumerate(b["parents"]):
        pos[j] = np.asarray(b["offsets"][j]) + (pos[p] if p >= 0 else 0)
    names = [n.lower() for n in b["names"]]
    head = names.index(next(n for n in names if "head" in n))
    feet = [i for i, n in enumerate(names) if "foot" in n]
    return pos[head, 1] - pos[feet, 1].min()


def _rest_span_model(body, betas):
    """The same height measured on the model's own rest joints (SMPL joint 15 = head, 10/11 = feet)."""
    j = body(betas=torch.as_tensor(betas, dtype=torch.float32).reshape(1, -1)).joints[0].double()
    return (j[15, 1] - j[[10, 11], 1]).abs().min().item() if j[15, 1] > j[10, 1] else (j[[10, 11], 1].max() - j[15, 1]).item()


# --- 1. the result knows its body model ----------------------------------------------------------

def test_model_hash_is_the_sha256_of_the_documented_arrays(synthetic_model_path, tmp_path):
    body = smplcap.SMPL(synthetic_model_path)
    h = hashlib.sha256()  # independent: hashlib over the layout SMPL.hash documents
    for name, dt in (("v_template", torch.float32), ("shapedirs", torch.float32), ("posedirs", torch.float32),
                     ("J_regressor", torch.float32), ("lbs_weights", torch.float32), ("faces", torch.int64)):
        t = getattr(body, name).to(dt)
        if name == "shapedirs":
            t = t[:, :, :10]
        h.update(t.contiguous().numpy().tobytes())
    h.update(np.asarray(body.parents, dtype=np.int64).tobytes())
    h.update(body.keypoint_regressor.float().contiguous().numpy().tobytes())
    assert body.hash == h.hexdigest()
    # The same model in float64, read from another format, or by its name: the same hash.
    assert smplcap.SMPL(synthetic_model_path, dtype="float64").hash == body.hash
    smplcap.convert_model(synthetic_model_path, str(tmp_path / "m.npz"))
    assert smplcap.SMPL(str(tmp_path / "m.npz")).hash == body.hash
    assert smplcap.SMPL("synthetic").hash == body.hash
    assert smplcap.SMPL(_scaled_model(synthetic_model_path, tmp_path / "s.h5", 0.6)).hash != body.hash


def test_result_knows_its_model_and_every_consumer_uses_it(clip, net, synthetic_model_path, tmp_path):
    d, kp = clip
    scaled = _scaled_model(synthetic_model_path, tmp_path / "small.h5", 0.6)
    small, full = smplcap.SMPL(scaled), smplcap.SMPL(synthetic_model_path)
    r = smplcap.video.capture(str(d / "frames"), None, net, small, keypoints=kp, iterations=2, progress=False)
    assert r.model == scaled and r.model_hash == small.hash
    smplcap.io.write_capture_result(tmp_path / "r.h5", r)
    back = smplcap.io.read_capture_result(tmp_path / "r.h5")
    assert back.model == scaled and back.model_hash == small.hash
    with h5py.File(tmp_path / "r.h5") as f:
        assert f.attrs["model_hash"] == small.hash
    # bvh.write with no body: the result's own model, so the skeleton is 0.6 x the synthetic one's.
    smplcap.bvh.write(tmp_path / "small.bvh", back)
    betas = back.betas.mean(0)
    span = _rest_span_bvh(tmp_path / "small.bvh") / 100  # cm -> m
    assert span == pytest.approx(_rest_span_model(small, betas), rel=1e-3)
    assert span == pytest.approx(0.6 * _rest_span_model(full, betas), rel=1e-3)
    # Every consumer refuses another model, naming both hashes.
    for call in (lambda: smplcap.bvh.write(tmp_path / "x.bvh", back, body=synthetic_model_path),
                 lambda: smplcap.bvh.write(tmp_path / "x.bvh", back, body=full),
                 lambda: smplcap.write_motion_outputs(back, "", tmp_path / "o", overlay=False, model=synthetic_model_path),
                 lambda: smplcap.fuse([back, back], body=full)):
        with pytest.raises(smplcap.ConfigError) as e:
            call()
        assert small.hash in str(e.value) and full.hash in str(e.value), str(e.value)
    w = smplcap.write_motion_outputs(back, "", tmp_path / "o", overlay=False)  # its own model: fine
    assert _rest_span_bvh(w["bvh"]) / 100 == pytest.approx(span, rel=1e-6)
    # A model file that moved away: named, with its hash, and how to pass it.
    moved = back.to_dict()
    moved["model"] = str(tmp_path / "gone.h5")
    with pytest.raises(smplcap.IoError, match="gone.h5.*" + small.hash + ".*body="):
        smplcap.bvh.write(tmp_path / "x.bvh", smplcap.io.CaptureResult(moved))


def test_cli_result_carries_the_model_and_export_refuses_another(clip, ckpt, synthetic_model_path, tmp_path):
    d, _ = clip
    scaled = _scaled_model(synthetic_model_path, tmp_path / "small.h5", 0.6)
    out = tmp_path / "out"
    r = run("capture", d / "frames", "--keypoints", d / "kp", "--checkpoint", ckpt, "--model", scaled,
            "--iterations", 1, "--no-overlay", "--out", out)
    h = smplcap.SMPL(scaled).hash
    assert h[:16] in r.stdout
    res = smplcap.io.read_capture_result(out / "result.h5")
    assert res.model_hash == h
    run("export-bvh", out / "result.h5", tmp_path / "e.bvh")
    span = _rest_span_bvh(tmp_path / "e.bvh") / 100
    assert span == pytest.approx(_rest_span_model(smplcap.SMPL(scaled), res.betas.mean(0)), rel=1e-3)
    assert _rest_span_bvh(out / "motion.bvh") / 100 == pytest.approx(span, rel=1e-6)
    bad = subprocess.run([cli(), "export-bvh", str(out / "result.h5"), str(tmp_path / "f.bvh"), "--model",
                          synthetic_model_path], capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and h in bad.stderr and smplcap.SMPL(synthetic_model_path).hash in bad.stderr
    assert not (tmp_path / "f.bvh").exists()


# --- 3. one resolution of model names ------------------------------------------------------------

def test_capture_takes_the_synthetic_name(clip, ckpt, tmp_path):
    d, _ = clip
    run("capture", d / "frames", "--keypoints", d / "kp", "--checkpoint", ckpt, "--model", "synthetic",
        "--iterations", 1, "--no-overlay", "--out", tmp_path / "o")
    r = smplcap.io.read_capture_result(tmp_path / "o" / "result.h5")
    assert r.model == "synthetic" and r.model_hash == smplcap.SMPL("synthetic").hash
    run("export-bvh", tmp_path / "o" / "result.h5", tmp_path / "s.bvh")  # resolved by the same function
    img = tmp_path / "img.png"
    smplcap.io.write_image(str(img), torch.full((96, 96, 3), 128, dtype=torch.uint8))
    run("predict", "--checkpoint", ckpt, "--model", "synthetic", "--image", img, "--out", tmp_path / "p")
    run("body-demo", "--model", "synthetic", "--out", tmp_path / "b")
    assert json.loads((tmp_path / "b" / "posed_joints.json").read_text())["model"] == "synthetic"


# --- 2. a damaged video is reported --------------------------------------------------------------

def test_damaged_video_is_reported_and_strict_refuses(net, ckpt, synthetic_model_path, tmp_path):
    path, _ = _write_video(tmp_path / "clip.mp4", T=5, W=320, H=240)
    bad = _damage(path)
    with smplcap.io.FrameReader(bad) as v:
        declared, decoded = v.count, sum(1 for _ in v)
    assert declared == 5 and 0 < decoded < 5, (declared, decoded)
    kp = _person_keypoints(5)
    body = smplcap.SMPL(synthetic_model_path)
    r = smplcap.video.capture(bad, None, net, body, keypoints=kp, iterations=1, progress=False)
    q = r.report
    assert r.num_frames == decoded and q["frames_declared"] == 5
    assert q["frames_missing"] == 5 - decoded and q["first_missing_frame"] == decoded
    assert any("damaged" in w for w in q["warnings"])
    with pytest.raises(smplcap.IoError, match=f"declares 5 frames but only {decoded}"):
        smplcap.video.capture(bad, None, net, body, keypoints=kp, iterations=1, progress=False, strict=True)
    # The undamaged file: nothing missing.
    ok = smplcap.video.capture(path, None, net, body, keypoints=kp, iterations=1, progress=False)
    assert ok.num_frames == 5 and ok.report["frames_missing"] == 0 and ok.report["first_missing_frame"] == -1
    # CLI: reported on stdout and in result.h5; --strict exits non-zero with the count.
    kpdir = _openpose_folder(tmp_path / "kp", kp)
    args = ["capture", bad, "--keypoints", kpdir, "--checkpoint", ckpt, "--model", synthetic_model_path,
            "--iterations", 1, "--no-overlay"]
    out = run(*args, "--out", tmp_path / "o")
    assert f"{5 - decoded} missing from frame {decoded}" in out.stdout
    with h5py.File(tmp_path / "o" / "result.h5") as f:
        assert f.attrs["report_frames_missing"] == 5 - decoded
    s = subprocess.run([cli(), *map(str, args), "--strict", "--out", str(tmp_path / "s")], capture_output=True,
                       text=True, timeout=300)
    assert s.returncode != 0 and f"only {decoded} could be decoded" in s.stderr
    assert not (tmp_path / "s" / "result.h5").exists()


# --- 6. Python reads video -----------------------------------------------------------------------

def test_frame_reader_reads_what_was_written(tmp_path):
    # Smooth frames (a lossy codec keeps them close): red across, green down, blue by frame.
    x, y = torch.meshgrid(torch.arange(64), torch.arange(96), indexing="ij")
    frames = [torch.stack([y * 255 // 95, x * 255 // 63, torch.full_like(x, 40 * t)], -1).to(torch.uint8)
              for t in range(6)]
    with smplcap.io.VideoWriter(str(tmp_path / "v.mp4"), fps=25) as w:
        for f in frames:
            w.write(f)
    path = w.path
    with smplcap.io.FrameReader(path) as v:
        assert (v.count, v.width, v.height, v.fps) == (6, 96, 64, 25.0)
        got = list(v)
        assert v.read() is None and v.position == 6
        assert v.seek(3)
        again = v.read()
    assert v.closed
    with pytest.raises(smplcap.ConfigError, match="closed"):
        v.read()
    assert len(got) == 6 and all(f.dtype == torch.uint8 and f.shape == (64, 96, 3) for f in got)
    assert torch.equal(again, got[3])  # random access decodes the same frame as reading in order
    for t, a in enumerate(got):  # a lossy codec: close to what went in, each frame nearest its own, in RGB order
        err = [(a.float() - b.float()).abs().mean().item() for b in frames]
        assert err[t] < 6 and int(np.argmin(err)) == t, err
        assert (a.float() - frames[t].flip(-1).float()).abs().mean() > 30  # not BGR
    # RGB order, exactly: an image folder's frames are read_image's (the C++ decoder capture uses).
    (tmp_path / "f").mkdir()
    img = torch.zeros(8, 8, 3, dtype=torch.uint8)
    img[..., 0] = 200  # red
    smplcap.io.write_image(str(tmp_path / "f" / "a.png"), img)
    smplcap.io.write_image(str(tmp_path / "f" / "b.png"), img.flip(-1))
    with smplcap.io.FrameReader(tmp_path / "f") as v:
        fs = list(v)
        assert v.count == 2 and v.fps == 0
    assert torch.equal(fs[0], img) and torch.equal(fs[1], smplcap.io.read_image(str(tmp_path / "f" / "b.png")))
    with pytest.raises(smplcap.IoError, match="no such video"):
        smplcap.io.FrameReader(tmp_path / "missing.mp4")


def test_frame_reader_frames_are_the_ones_capture_crops(clip, net, synthetic_model_path, tmp_path):
    """The frames capture (C++) encodes are FrameReader's: the crops of capture's crop_to_image, cut from
    the frames FrameReader returns, give capture's own single-frame prediction."""
    path, _ = _write_video(tmp_path / "c.mp4", T=3, W=320, H=240, seed=5)
    kp = _person_keypoints(3)
    r = smplcap.video.capture(path, None, net, smplcap.SMPL(synthetic_model_path), keypoints=kp, iterations=0,
                              progress=False, fix_left_right=False)
    with smplcap.io.FrameReader(path) as v:
        frames = list(v)
    A = r.crop_to_image
    for t, f in enumerate(frames):
        # The box whose crop has this crop_to_image: centre A[:, 2], and the network's documented crop.
        p = net.predict([f], keypoints=[torch.from_numpy(kp[t]).float()])
        assert torch.allclose(p.crop_to_image[0], A[t], atol=1e-6)
        assert torch.allclose(p.theta[0].double(), r.theta_init[t].double(), atol=1e-4)


# --- 7. units at every entry ---------------------------------------------------------------------

def test_units_are_checked_at_every_entry(clip, net, synthetic_model_path):
    d, kp = clip
    body = smplcap.SMPL(synthetic_model_path)
    norm = kp.copy()
    norm[..., 0] /= 320
    norm[..., 1] /= 240
    with pytest.raises(smplcap.ConfigError, match="image pixels.*not normalised"):
        smplcap.video.capture(str(d / "frames"), None, net, body, keypoints=norm, iterations=1, progress=False)
    other = kp.copy()
    other[..., :2] *= 10  # pixels of a 10x larger video
    with pytest.raises(smplcap.ConfigError, match="another resolution"):
        smplcap.video.capture(str(d / "frames"), None, net, body, keypoints=other, iterations=1, progress=False)
    img = torch.full((240, 320, 3), 100, dtype=torch.uint8)
    for box, msg in (([0.1, 0.2, 0.5, 0.9], "fractions of the image"), ([200, 50, 100, 220], "inverted"),
                     ([400, 300, 500, 400], "outside the 320 x 240 image")):
        with pytest.raises(smplcap.ConfigError, match=msg):
            net.predict([img], boxes=[box])
    net.predict([img], boxes=[[100, 20, 200, 230]])  # pixels: fine
    with pytest.raises(smplcap.ConfigError, match=r"0\.\.255"):
        net.crop_image(img.permute(2, 0, 1).float(), [100, 20, 200, 230])
    net.crop_image(img.permute(2, 0, 1).float() / 255, [100, 20, 200, 230])  # [0, 1]: fine
    loss = smplcap.losses.HmrLoss(body)
    pixels = torch.from_numpy(kp[:2, :14]).float()
    with pytest.raises(smplcap.ConfigError, match="normalised crop coordinates"):
        loss(torch.zeros(2, 85), keypoints2d=pixels)
    crop = pixels.clone()
    crop[..., :2] = crop[..., :2] / 160 - 1
    loss(torch.zeros(2, 85), keypoints2d=crop)  # crop coordinates: fine


# --- 8. plausibility report ----------------------------------------------------------------------

def _root_speeds(r, focal):
    """Independent of the library: root positions through a pinhole from the result's camera and crop map."""
    s, t = r.cameras[:, 0].numpy(), r.cameras[:, 1:].numpy()
    A = r.crop_to_image.numpy()
    a = np.sqrt(np.abs(np.linalg.det(A[:, :, :2])))
    p0 = np.einsum("nij,nj->ni", A[:, :, :2], t) + A[:, :, 2]
    Z = focal / (a * s)
    c = np.array([(r.image_width - 1) / 2, (r.image_height - 1) / 2])
    T = np.concatenate([(p0 - c) * (Z / focal)[:, None], Z[:, None]], 1)
    return np.linalg.norm(np.diff(T, axis=0), axis=1) * r.frame_rate()


def test_report_flags_root_jumps_and_confidence(clip, net, synthetic_model_path):
    d, _ = clip
    body = smplcap.SMPL(synthetic_model_path)
    kp = _person_keypoints(5, jump_frame=2)  # frame 2's person 6x smaller: the depth jumps 6x and back
    # The detection check repairs that frame (test_world.py); the report's root speeds are tested without it.
    r = smplcap.video.capture(str(d / "frames"), None, net, body, keypoints=kp, iterations=1, progress=False, fps=25,
                              check_detections=False)
    assert smplcap.video.capture(str(d / "frames"), None, net, body, keypoints=kp, iterations=1, progress=False,
                                 fps=25).report["detections_flagged"] == 1
    q = r.report
    speeds = _root_speeds(r, 320)
    assert q["root_speed_max"] == pytest.approx(speeds.max(), rel=1e-4)
    assert q["fast_root_steps"] == int((speeds > 12).sum()) >= 2
    assert any("faster than any person" in w for w in q["warnings"])
    conf = np.asarray(r.detections[:, :14, 2])
    assert q["confidence_median"] == pytest.approx(np.median(conf.mean(1)), rel=1e-6) and q["weak_frames"] == 0
    low = _person_keypoints(5, conf=0.3)
    q = smplcap.video.capture(str(d / "frames"), None, net, body, keypoints=low, iterations=1, progress=False).report
    assert q["weak_frames"] == 5 and q["confidence_median"] == pytest.approx(0.3, rel=1e-6)
    assert any("hardly saw a person" in w for w in q["warnings"])
    assert any("confidence over the clip is low" in w for w in q["warnings"])


def test_person_free_clip_is_flagged(ckpt, synthetic_model_path, tmp_path):
    """A person-free clip through MoveNet: a static wall of coloured panels (the issue's facade), on which
    the detector still reports a few keypoints at low confidence (~0.23): a capture, but flagged."""
    require_movenet("lightning")
    rng = np.random.default_rng(42)  # a wall on which MoveNet reports 2 keypoints at ~0.3 in every frame
    H, W = 240, 320
    wall = np.full((H, W, 3), rng.integers(60, 200, 3), np.float32)
    for _ in range(40):
        x, y, w, h = rng.integers(0, W), rng.integers(0, H), rng.integers(5, 80), rng.integers(5, 120)
        wall[y:y + h, x:x + w] = rng.integers(0, 255, 3)
    with smplcap.io.VideoWriter(str(tmp_path / "facade.mp4"), fps=25) as w:
        for t in range(6):
            w.write(torch.from_numpy(wall.astype(np.uint8)))
    video = w.path
    out = run("capture", video, "--checkpoint", ckpt, "--model", synthetic_model_path, "--iterations", 1,
              "--no-overlay", "--out", tmp_path / "o")
    assert "hardly saw a person" in out.stdout, out.stdout
    q = smplcap.io.read_capture_result(tmp_path / "o" / "result.h5").report
    assert q["weak_frames"] >= 4 and q["confidence_median"] < 0.4
    r = smplcap.video.capture(video, None, smplcap.Hmr.load(ckpt), smplcap.SMPL(synthetic_model_path),
                              iterations=1, progress=False)
    assert r.report["weak_frames"] == q["weak_frames"] and any("hardly saw" in w for w in r.report["warnings"])


def test_checkpoint_records_what_it_was_trained_on(tmp_path, synthetic_model_path, clip):
    d, kp = clip
    sets = tmp_path / "sets"
    for fmt, n in (("h36m", 4), ("mocap", 8)):
        subprocess.run([cli(), "-q", "make-synthetic-data", "--format", fmt, "--count", str(n), "--seed", "1",
                        "--width", "64", "--height", "64", "--focal", "120", "--out", str(sets / fmt)],
                       check=True, capture_output=True, timeout=300)
    assert json.loads((sets / "h36m" / "smplcap_synthetic.json").read_text())["format"] == "h36m"
    cfg = {"run": {"dir": str(tmp_path / "run"), "threads": 1, "seed": 3, "log_every": 1, "checkpoint_every": 0},
           "model": {"depth": 18, "input_size": 32},
           "data": {"train": [{"path": str(sets / "h36m" / "h36m_train.h5"), "format": "h36m"}],
                    "mocap": [{"path": str(sets / "mocap" / "mocap.npz")}],
                    "batch_size": 2, "mocap_factor": 1, "num_workers": 0},
           "optim": {"epochs_adam": 1, "epochs_sgd": 0, "steps_per_epoch": 1}}
    smplcap.train(cfg)
    hmr = smplcap.Hmr.load(tmp_path / "run" / "checkpoints" / "latest.pt")
    rec = hmr.trained_on
    assert rec["known"] and rec["synthetic_renders_only"] and rec["body_model"] == "synthetic"
    assert rec["body_model_hash"] == smplcap.SMPL("synthetic").hash
    # On a real (unmarked) video: one plain warning in the report; on the marked renders: none.
    r = smplcap.video.capture(str(d / "frames"), None, hmr, smplcap.SMPL("synthetic"), keypoints=kp, iterations=1,
                              progress=False)
    assert sum("synthetic renders only" in w for w in r.report["warnings"]) == 1
    assert not any("trained with the body model" in w for w in r.report["warnings"])
    other = smplcap.SMPL(_scaled_model(synthetic_model_path, tmp_path / "m.h5", 0.9))
    r = smplcap.video.capture(str(d / "frames"), None, hmr, other, keypoints=kp, iterations=1, progress=False)
    assert sum("trained with the body model" in w for w in r.report["warnings"]) == 1
    renders = sets / "h36m" / "images"
    frames = sorted(p for p in sets.joinpath("h36m").rglob("*.jpg"))[:3]
    assert frames, list(sets.joinpath("h36m").rglob("*"))[:5]
    kp3 = _person_keypoints(len(frames), W=64, H=64)
    kp3[..., :2] *= 64 / 320
    r = smplcap.video.capture(str(frames[0].parent), None, hmr, smplcap.SMPL("synthetic"), keypoints=kp3,
                              iterations=1, progress=False, max_frames=3)
    assert not any("synthetic renders only" in w for w in r.report["warnings"]), renders
