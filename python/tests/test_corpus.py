# SPDX-License-Identifier: BSD-3-Clause
"""The corpus runner (mocap/corpus.h, `smplcap capture --manifest`): shards give one process's files,
a SIGKILLed shard redoes only its unfinished video, a broken video does not stop the others, and the
shard comes from --shard, Slurm's array variables or torchrun's RANK/WORLD_SIZE.

Cheap: four 6-frame 224 x 224 rendered clips, an untrained ResNet-18 at 64 px, 2 iterations, one
thread (about 20 s in all on the loaded 2-core machine)."""
import os
import pathlib
import shutil
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest

import smplcap
from cli_util import cli, run
from models_util import require_movenet

# Attributes that differ between two runs of the same capture: the wall times.
_TIMES = {"report_stage_seconds", "report_total_seconds"}


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    require_movenet("lightning")
    d = tmp_path_factory.mktemp("corpus")
    run("-q", "make-synthetic-data", "--format", "ipi", "--count", 6, "--sequences", 2, "--width", 224,
        "--height", 224, "--focal", 300, "--out", d / "clips")
    run("-q", "init-checkpoint", "--depth", 18, "--input-size", 64, "--seed", 0, d / "tiny.pt")
    (d / "broken.mp4").write_text("not a video\n")
    # Relative paths (to the manifest's folder), a comment, a blank line, the broken file third;
    # the frame folders' stems repeat (cam0, cam1 of each subject).
    (d / "manifest.txt").write_text("# four clips and a broken file\n"
                                    "clips/subject01/frames/cam0\nclips/subject01/frames/cam1\n\n"
                                    "broken.mp4\nclips/subject02/frames/cam0\nclips/subject02/frames/cam1\n")
    return d


def _args(d, out, *extra):
    return [cli(), "-q", "--threads", "1", "capture", "--manifest", str(d / "manifest.txt"), "--out", str(out),
            "--checkpoint", str(d / "tiny.pt"), "--model", "synthetic", "--iterations", "2", "--no-overlay",
            *map(str, extra)]


def _env(**kw):
    e = {k: v for k, v in os.environ.items()
         if k not in ("SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_MIN", "RANK", "WORLD_SIZE",
                      "SMPLCAP_TEST_STOP_AT")}
    e.update({k: str(v) for k, v in kw.items()})
    return e


def _summary(path):
    lines = pathlib.Path(path).read_text().splitlines()
    assert lines[0] == "video\tfolder\tstatus\tframes\tseconds\terror"
    rows = [ln.split("\t") for ln in lines[1:] if not ln.startswith("#")]
    return {pathlib.Path(r[1]).name: r[2] for r in rows}, [r for r in rows if r[2] == "failed"]


def _files(out):
    return sorted(str(p.relative_to(out)) for p in pathlib.Path(out).rglob("*")
                  if p.is_file() and not p.name.startswith("summary_"))


def _same_result(a, b):
    """result.h5 of two runs: every dataset and attribute equal, but the wall times."""
    with h5py.File(a) as fa, h5py.File(b) as fb:
        names = []
        fa.visit(names.append)
        got = []
        fb.visit(got.append)
        assert names == got
        for n in names:
            if isinstance(fa[n], h5py.Dataset):
                np.testing.assert_array_equal(fa[n][()], fb[n][()], err_msg=f"{a}: {n}")  # NaN equals NaN here
        ka, kb = set(fa.attrs) - _TIMES, set(fb.attrs) - _TIMES
        assert ka == kb and "report_stage_seconds" in fa.attrs
        for k in ka:
            assert np.array_equal(np.asarray(fa.attrs[k]), np.asarray(fb.attrs[k]), equal_nan=np.asarray(fa.attrs[k]).dtype.kind == "f"), (a, k)


def _same_folders(ref, out):
    assert _files(ref) == _files(out)
    for f in _files(ref):
        if f.endswith("result.h5"):
            _same_result(ref / f, out / f)
        else:
            assert (ref / f).read_bytes() == (out / f).read_bytes(), f


@pytest.fixture(scope="module")
def reference(corpus):
    """One process over the whole manifest: the broken file fails, the four others are captured."""
    out = corpus / "one"
    r = subprocess.run(_args(corpus, out), capture_output=True, text=True, timeout=600, env=_env())
    assert r.returncode != 0 and "1 of 5 videos failed" in r.stderr, r.stderr
    status, failed = _summary(out / "summary_0of1.tsv")
    assert status == {"cam0": "done", "cam1": "done", "broken": "failed", "cam0_2": "done", "cam1_2": "done"}
    assert "broken.mp4" in failed[0][5] and "cannot open" in failed[0][5]
    assert not (out / "broken").exists()
    assert (out / "summary_0of1.tsv").read_text() in r.stdout
    for name in ("cam0", "cam1", "cam0_2", "cam1_2"):
        assert (out / name / "result.h5").exists() and (out / name / "motion.bvh").exists()
    return out


def test_broken_video_does_not_stop_the_others(reference):
    # The reference fixture asserts it; here the result files are read back as captures.
    r = smplcap.io.read_capture_result(str(reference / "cam1_2" / "result.h5"))
    assert r.num_frames == 6
    stages = [name for name, _ in r.report["stage_seconds"]]
    assert stages == ["decode", "detect", "crop", "encode", "refine", "world motion", "outputs"]


def test_two_shards_at_once_give_one_process_files(corpus, reference):
    out = corpus / "two"
    # One shard from Slurm's array variables (IDs from 1), the other from torchrun's.
    p0 = subprocess.Popen(_args(corpus, out), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          env=_env(SLURM_ARRAY_TASK_ID=1, SLURM_ARRAY_TASK_MIN=1, SLURM_ARRAY_TASK_COUNT=2))
    p1 = subprocess.Popen(_args(corpus, out), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          env=_env(RANK=1, WORLD_SIZE=2))
    o0, e0 = p0.communicate(timeout=600)
    o1, e1 = p1.communicate(timeout=600)
    # Videos 0, 2 (the broken file), 4 are shard 0's; 1 and 3 shard 1's.
    assert p0.returncode != 0 and "1 of 3 videos failed" in e0, e0
    assert p1.returncode == 0, e1
    assert "shard 0/2 (SLURM_ARRAY_TASK_ID)" in o0 and "shard 1/2 (RANK)" in o1, (o0, o1)
    assert _summary(out / "summary_0of2.tsv")[0] == {"cam0": "done", "broken": "failed", "cam1_2": "done"}
    assert _summary(out / "summary_1of2.tsv")[0] == {"cam1": "done", "cam0_2": "done"}
    _same_folders(reference, out)


def test_killed_shard_redoes_only_its_unfinished_video(corpus, reference):
    out = corpus / "killed"
    # Shard 1/2 (videos cam1, cam0_2) found cam1 complete; it is killed while writing cam0_2's result.h5
    # (SMPLCAP_TEST_STOP_AT stops it before the rename, core/fs.h).
    shutil.copytree(reference / "cam1", out / "cam1")
    done = out / "cam1" / "result.h5"
    before = (done.stat().st_ino, done.stat().st_mtime_ns)
    p = subprocess.Popen(_args(corpus, out, "--shard", "1/2"), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         env=_env(SMPLCAP_TEST_STOP_AT="result.h5"))
    deadline = time.time() + 300
    while time.time() < deadline:
        with open(f"/proc/{p.pid}/stat") as f:
            if f.read().rsplit(")", 1)[1].split()[0] == "T":
                break
        assert p.poll() is None, p.communicate()
        time.sleep(0.05)
    else:
        pytest.fail("the shard did not reach cam0_2's result.h5")
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=60)
    assert p.returncode == -signal.SIGKILL
    assert not (out / "cam0_2" / "result.h5").exists() and (out / "cam0_2" / "motion.bvh").exists()
    assert not (out / "summary_1of2.tsv").exists()
    # Run again: cam1 is skipped (its file untouched), cam0_2 captured, as one process did it.
    r = subprocess.run(_args(corpus, out, "--shard", "1/2"), capture_output=True, text=True, timeout=600, env=_env())
    assert r.returncode == 0, r.stderr
    assert _summary(out / "summary_1of2.tsv")[0] == {"cam1": "skipped", "cam0_2": "done"}
    assert (done.stat().st_ino, done.stat().st_mtime_ns) == before
    assert sorted(p.name for p in (out / "cam0_2").iterdir()) == sorted(p.name for p in (reference / "cam0_2").iterdir())
    _same_result(reference / "cam0_2" / "result.h5", out / "cam0_2" / "result.h5")


@pytest.mark.parametrize("env,shard,error", [
    ({}, "3/2", "--shard '3/2' is not a shard"),
    ({}, "a/2", "--shard 'a/2' is not a shard"),
    ({"RANK": 0}, "", "RANK is set but WORLD_SIZE is not"),
    ({"SLURM_ARRAY_TASK_ID": 4, "SLURM_ARRAY_TASK_COUNT": 4}, "", "SLURM_ARRAY_TASK_ID='4'"),
])
def test_bad_shard_is_refused(corpus, tmp_path, env, shard, error):
    extra = ["--shard", shard] if shard else []
    r = subprocess.run(_args(corpus, tmp_path / "o", *extra), capture_output=True, text=True, timeout=120,
                       env=_env(**env))
    assert r.returncode != 0 and error in r.stderr and r.stderr.count("smplcap: error:") == 1, r.stderr
    assert not (tmp_path / "o").exists()


def test_python_api_skips_complete_folders(corpus, reference, tmp_path):
    # smplcap.mocap.capture_manifest over a copy of the finished corpus: every good video is complete.
    out = tmp_path / "again"
    shutil.copytree(reference, out)
    net = smplcap.Hmr.load(str(corpus / "tiny.pt"))
    body = smplcap.SMPL("synthetic")
    s = smplcap.mocap.capture_manifest(str(corpus / "manifest.txt"), str(out), net, body, shard="0/1", iterations=2,
                                       overlay=False)
    assert s["shard"] == (0, 1) and s["shard_source"] == "--shard" and s["manifest_videos"] == 5
    assert [e["status"] for e in s["entries"]] == ["skipped", "skipped", "failed", "skipped", "skipped"]
    assert pathlib.Path(s["summary_file"]).read_text() == s["text"]
    _same_folders(reference, out)
