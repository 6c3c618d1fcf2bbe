# SPDX-License-Identifier: BSD-3-Clause
"""Writer kill (issue 18): every writer of final outputs the CLI exposes writes under a temporary name
in the target's folder and renames it into place (libsmplcap/src/core/fs.cpp write_atomically:
"<final>.tmp.<pid>.<n>"; the overlay video: ".tmp_<final>", mocap/outputs.cpp). Each writer runs as a
subprocess over an old valid file at its final path and is SIGKILLed at several points: early (a
fraction of an uninterrupted run's time), as soon as a temporary file appears, when that file has
half its final size, and just after the final name changed. Under the final name there must then be
the old file, byte for byte, or a complete new file equal to an uninterrupted run's. The temporary
files a killed writer leaves are counted and printed (nothing can remove them after SIGKILL); they
never carry a final name."""
import os
import pathlib
import shutil
import signal
import struct
import subprocess
import time

import pytest
import torch

import smplcap
from cli_util import cli  # noqa: E402

PLANS = ("early", "temp appears", "temp half written", "final renamed")


def _is_temp(name, final):
    return name.startswith(final + ".tmp.") or name == ".tmp_" + final


def _temps(folder, finals):
    try:
        names = os.listdir(folder)
    except FileNotFoundError:
        return []
    return [n for n in names if any(_is_temp(n, f) for f in finals)]


def _inode(path):
    try:
        return os.stat(path).st_ino
    except FileNotFoundError:
        return None


def _mp4_complete(path):
    """The top-level boxes of an MP4 cover the file exactly and include the index (moov), which the
    muxer writes last; an AVI (MJPG fallback) has its RIFF size and the idx1 index."""
    b = pathlib.Path(path).read_bytes()
    if b[:4] == b"RIFF":
        return struct.unpack("<I", b[4:8])[0] + 8 == len(b) and b"idx1" in b
    off, kinds = 0, set()
    while off + 8 <= len(b):
        size, kind = struct.unpack(">I4s", b[off:off + 8])
        if size == 1:
            size = struct.unpack(">Q", b[off + 8:off + 16])[0]
        if size < 8:
            return False
        kinds.add(kind)
        off += size
    return off == len(b) and b"moov" in kinds and b"ftyp" in kinds


def _same_arrays(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _model(path):
    return smplcap.io.read_array_dict(path)


def _checkpoint(path):
    return smplcap.Hmr.load(path).state_dict()


def _result(path):
    r = smplcap.io.read_capture_result(path).to_dict()
    return {k: v for k, v in r.items() if isinstance(v, torch.Tensor)}


class Writer:
    def __init__(self, name, args, finals, old, parse, watch=None):
        self.name, self.args, self.finals, self.old, self.parse = name, args, finals, old, parse
        self.watch = watch or finals[0]  # the output whose temporary file times the kills


def _old_motion_outputs(g, out):
    # Another result, grey frames, metres, 5 overlay frames: none of them is the new file.
    smplcap.write_motion_outputs(g.result2, "", str(out), unit="m", max_frames=5)
    for png in out.glob("*.png"):  # the plots do not depend on the camera: old plots of their own
        smplcap.io.write_image(str(png), torch.full((8, 8, 3), 200, dtype=torch.uint8))


WRITERS = [
    Writer("make-synthetic-model .h5", lambda g, o: ["make-synthetic-model", o / "model.h5"], ["model.h5"],
           lambda g, o: smplcap.make_synthetic_model(str(o / "model.h5"), num_betas=12), _model),
    Writer("make-synthetic-model .npz", lambda g, o: ["make-synthetic-model", o / "model.npz"], ["model.npz"],
           lambda g, o: smplcap.make_synthetic_model(str(o / "model.npz"), num_betas=12), _model),
    Writer("convert-model .h5 -> .pkl", lambda g, o: ["convert-model", g.model, o / "model.pkl"], ["model.pkl"],
           lambda g, o: smplcap.make_synthetic_model(str(o / "model.pkl"), num_betas=12), _model),
    Writer("init-checkpoint", lambda g, o: ["init-checkpoint", o / "generator.pt", "--depth", "18", "--input-size", "32",
                                            "--seed", "2"], ["generator.pt"],
           lambda g, o: smplcap.save_checkpoint(str(o / "generator.pt"), smplcap.Hmr(depth=34, input_size=32)),
           _checkpoint),
    Writer("fuse (capture result .h5)", lambda g, o: ["fuse", g.result, g.result2, "--out", o / "fused.h5"],
           ["fused.h5"], lambda g, o: shutil.copy(g.result, o / "fused.h5"), _result),
    Writer("export-bvh", lambda g, o: ["export-bvh", g.result, o / "motion.bvh"], ["motion.bvh"],
           lambda g, o: smplcap.bvh.write(str(o / "motion.bvh"), g.result, unit="m"),
           lambda p: pathlib.Path(p).read_bytes()),
    Writer("motion-outputs", lambda g, o: ["motion-outputs", g.result, "--video", g.frames, "--out", o],
           ["motion.bvh", "overlay.mp4", "trajectories.png", "wrist_height.png", "knee_angle.png"], _old_motion_outputs,
           None, watch="overlay.mp4"),
]


def _parse_motion_output(name, path):
    if name.endswith(".mp4"):
        return _mp4_complete(path)
    if name.endswith(".png"):
        return tuple(smplcap.io.read_image(str(path)).shape)
    return pathlib.Path(path).read_bytes()


def _digest(w, name, path):
    return _parse_motion_output(name, path) if w.parse is None else w.parse(str(path))


def _equal(a, b):
    return _same_arrays(a, b) if isinstance(a, dict) else a == b


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, synthetic_model_path):
    d = tmp_path_factory.mktemp("writer_inputs")
    body = smplcap.SMPL(synthetic_model_path, dtype="float64")
    T = 20
    poses = torch.zeros(T, 72, dtype=torch.float64)
    poses[:, 50] = torch.linspace(0, 1, T)
    transl = torch.zeros(T, 3, dtype=torch.float64)
    transl[:, 1] = 0.9
    betas = torch.zeros(1, 10, dtype=torch.float64)
    result, result2 = str(d / "a.h5"), str(d / "b.h5")
    smplcap.io.write_capture_result(result, smplcap.mocap.synthetic_result(body, poses, betas, transl, width=160,
                                                                            height=120))
    smplcap.io.write_capture_result(result2, smplcap.mocap.synthetic_result(body, poses, betas, transl, width=160,
                                                                             height=120, yaw_deg=40))
    frames = d / "frames"
    frames.mkdir()
    for i in range(T):
        smplcap.io.write_image(str(frames / f"f_{i:04d}.png"),
                                   torch.full((120, 160, 3), 40 + 5 * i, dtype=torch.uint8))
    return type("Inputs", (), dict(model=synthetic_model_path, result=result, result2=result2, frames=str(frames)))


def _argv(w, g, out):
    return [cli(), "-q", "--threads", "1", *map(str, w.args(g, out))]


def _kill_at(argv, out, w, plan, duration, ref_sizes):
    """Runs argv and SIGKILLs it at `plan`; returns (exit status, whether a temporary file was seen)."""
    watch_path = out / w.watch
    old_inode = _inode(watch_path)
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    saw_temp = False
    try:
        while p.poll() is None:
            t = time.monotonic() - t0
            assert t < 120, f"{w.name}: still running after 120 s"
            temps = _temps(out, w.finals)
            saw_temp = saw_temp or bool(temps)
            fire = False
            if plan == "early":
                fire = t >= 0.25 * duration
            elif plan == "temp appears":
                fire = any(_is_temp(n, w.watch) for n in temps)
            elif plan == "temp half written":
                for n in temps:
                    if _is_temp(n, w.watch):
                        try:
                            fire = fire or os.path.getsize(out / n) >= ref_sizes[w.watch] / 2
                        except FileNotFoundError:  # renamed meanwhile
                            pass
            elif plan == "final renamed":
                fire = _inode(watch_path) != old_inode
            if fire:
                p.send_signal(signal.SIGKILL)
                break
            time.sleep(0.0005)
    finally:
        if p.poll() is None:
            p.kill()
        p.wait()
    return p.returncode, saw_temp


@pytest.mark.parametrize("w", WRITERS, ids=[w.name for w in WRITERS])
def test_killed_writer_leaves_old_or_complete_file(inputs, tmp_path, w):
    # An uninterrupted run: its time, its outputs (the "new" files) and their sizes.
    ref = tmp_path / "ref"
    ref.mkdir()
    t0 = time.monotonic()
    r = subprocess.run(_argv(w, inputs, ref), capture_output=True, text=True, timeout=300)
    duration = time.monotonic() - t0
    assert r.returncode == 0, r.stderr
    ref_bytes = {f: (ref / f).read_bytes() for f in w.finals}
    ref_sizes = {f: os.path.getsize(ref / f) for f in w.finals}
    assert not _temps(ref, w.finals), "an uninterrupted run left temporary files"
    # The old files.
    old_dir = tmp_path / "old"
    old_dir.mkdir()
    w.old(inputs, old_dir)
    old = {f: (old_dir / f).read_bytes() for f in w.finals}
    for f in w.finals:
        assert old[f] != ref_bytes[f], f"{f}: the old file equals the new one"

    report = []
    for plan in PLANS:
        out = tmp_path / plan.replace(" ", "_")
        shutil.copytree(old_dir, out)
        status, saw_temp = _kill_at(_argv(w, inputs, out), out, w, plan, duration, ref_sizes)
        assert status in (0, -signal.SIGKILL), f"{w.name} [{plan}]: exit status {status}"
        outcome = []
        for f in w.finals:
            data = (out / f).read_bytes()
            if data == old[f]:
                outcome.append(f"{f}=old")
                continue
            # New: byte for byte an uninterrupted run's output, else (HDF5 times, the pid in a torch
            # archive's names) read back equal to it.
            assert data == ref_bytes[f] or _equal(_digest(w, f, out / f), _digest(w, f, ref / f)), (f"{w.name} [{plan}, {'killed' if status else 'finished'}]: {f} is neither the "
                                         f"old file nor a complete new one ({len(data)} bytes, the new has "
                                         f"{ref_sizes[f]})")
            outcome.append(f"{f}=new")
        left = _temps(out, w.finals)
        for n in left:  # a leftover is always under a temporary name, never a final one
            assert n not in w.finals
        report.append(f"{plan}: {'killed' if status else 'finished'}{' (temp seen)' if saw_temp else ''}, "
                      f"{' '.join(outcome)}, {len(left)} temp file(s) left{': ' + ', '.join(left) if left else ''}")
    print(f"\n{w.name} (uninterrupted {duration:.2f} s):\n  " + "\n  ".join(report))
