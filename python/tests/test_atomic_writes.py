# SPDX-License-Identifier: BSD-3-Clause
"""Writer kill (issues 18, 33): every writer of final outputs the CLI exposes writes under a temporary
name in the target's folder and renames it into place (libsmplcap/src/core/fs.cpp write_atomically:
"<final>.tmp.<pid>.<n>"; the overlay video: ".tmp_<final>", io/video_writer.cpp). Each writer runs as
a subprocess over an old valid file at its final path (held by a hard link too) and is SIGKILLed at
three points: early (a quarter of an uninterrupted run's time, the process frozen with SIGSTOP first
so that it cannot finish in between), once its temporary file is complete but not yet renamed, and
just after the rename. The last two are exact: SMPLCAP_TEST_STOP_AT names the watched output and
the writer stops itself there (core/fs.h test_stop_point); the test requires that it stopped, that
the temporary name existed, and that the kill was a real SIGKILL (the exit status). Then: the old
file's bytes (through the hard link) never changed; under the final name there is the old file
(before the rename: always), or a new file equal to an uninterrupted run's (bytes, or for HDF5 /
torch archives / PNG / video the decoded content); nothing partial. The temporary files a killed
writer leaves are counted and printed (nothing can remove them after SIGKILL); they never carry a
final name. A writer that is killed mid-write (half the bytes) is tested in C++
(tests/core/atomic_kill_test.cpp). tests/mutants/ runs this test against an in-place writer."""
import os
import pathlib
import shutil
import signal
import subprocess
import time

import pytest
import torch

import smplcap
from cli_util import cli  # noqa: E402

PLANS = ("early", "before rename", "after rename")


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
    if name.endswith(".png"):  # the pixels (PNG's zlib stream may differ between encoders' runs)
        return smplcap.io.read_image(str(path))
    return pathlib.Path(path).read_bytes()  # BVH, MP4: byte for byte (one thread, same frames)


def _digest(w, name, path):
    return _parse_motion_output(name, path) if w.parse is None else w.parse(str(path))


def _equal(a, b):
    if isinstance(a, dict):
        return _same_arrays(a, b)
    if isinstance(a, torch.Tensor):
        return a.shape == b.shape and torch.equal(a, b)
    return a == b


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


def _wait_stopped(p, w, point):
    """Waits for the writer to stop itself at `point` (SMPLCAP_TEST_STOP_AT); fails when it exits."""
    pid, st = os.waitpid(p.pid, os.WUNTRACED)
    if not os.WIFSTOPPED(st):
        p.returncode = os.waitstatus_to_exitcode(st)
        raise AssertionError(f"{w.name}: exited with status {p.returncode} without stopping {point} of "
                             f"{w.watch} (no write_atomically / temporary name for it?)")


def _kill_at(argv, out, w, plan, duration, old, ref_bytes):
    """Runs argv and SIGKILLs it at `plan`; returns (exit status, the temporary names seen)."""
    env = dict(os.environ)
    env.pop("SMPLCAP_TEST_STOP_AT", None)
    if plan != "early":
        env["SMPLCAP_TEST_STOP_AT"] = w.watch
    watch = out / w.watch
    old_inode = _inode(watch)
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    seen = []
    try:
        if plan == "early":
            time.sleep(0.25 * duration)
            os.kill(p.pid, signal.SIGSTOP)  # frozen: it cannot finish between this check and the kill
            pid, st = os.waitpid(p.pid, os.WUNTRACED)
            assert os.WIFSTOPPED(st), f"{w.name}: finished within a quarter of its uninterrupted time"
        else:
            _wait_stopped(p, w, "before rename")
            seen = [n for n in _temps(out, w.finals) if _is_temp(n, w.watch)]
            assert seen, f"{w.name}: stopped before the rename but no temporary file of {w.watch} exists"
            assert _inode(watch) == old_inode and watch.read_bytes() == old[w.watch], (
                f"{w.name}: {w.watch} changed before its rename")
            if plan == "after rename":
                os.kill(p.pid, signal.SIGCONT)
                _wait_stopped(p, w, "after rename")
                assert _inode(watch) != old_inode, f"{w.name}: {w.watch} keeps the old inode after the rename"
        os.kill(p.pid, signal.SIGKILL)
        _, st = os.waitpid(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(st)
    finally:
        if p.returncode is None:
            p.kill()
            p.wait()
    return p.returncode, seen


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
        links = tmp_path / (plan.replace(" ", "_") + "_links")
        links.mkdir()
        for f in w.finals:  # the old files' inodes, whatever happens to their names
            os.link(out / f, links / f)
        status, seen = _kill_at(_argv(w, inputs, out), out, w, plan, duration, old, ref_bytes)
        assert status == -signal.SIGKILL, f"{w.name} [{plan}]: exit status {status}, not a SIGKILL"
        outcome = []
        for f in w.finals:
            assert (links / f).read_bytes() == old[f], f"{w.name} [{plan}]: the old {f} was written in place"
            data = (out / f).read_bytes()
            if data == old[f]:
                assert not (plan == "after rename" and f == w.watch), f"{w.name}: {f} is old after its rename"
                outcome.append(f"{f}=old")
                continue
            assert not (plan == "before rename" and f == w.watch), f"{w.name}: {f} changed before its rename"
            # New: byte for byte an uninterrupted run's output, else (HDF5 times, the pid in a torch
            # archive's names, PNG's encoder) read back equal to it.
            assert data == ref_bytes[f] or _equal(_digest(w, f, out / f), _digest(w, f, ref / f)), (
                f"{w.name} [{plan}]: {f} is neither the old file nor a complete new one ({len(data)} bytes, "
                f"the new has {len(ref_bytes[f])})")
            outcome.append(f"{f}=new")
        left = _temps(out, w.finals)
        for n in left:  # a leftover is always under a temporary name, never a final one
            assert n not in w.finals
        report.append(f"{plan}: killed{' (temp seen: ' + ', '.join(seen) + ')' if seen else ''}, "
                      f"{' '.join(outcome)}, {len(left)} temp file(s) left")
    print(f"\n{w.name} (uninterrupted {duration:.2f} s):\n  " + "\n  ".join(report))
