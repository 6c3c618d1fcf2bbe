# SPDX-License-Identifier: BSD-3-Clause
"""Live capture (video/live.h, smplcap.video.live, `smplcap capture --live`): a window as long as the
clip is the whole-clip refinement; frames dropped when the consumer is slow are counted, and exactly
the frames not returned are the dropped ones.

Cheap: one 12-frame 256 x 256 rendered clip, an untrained ResNet-18 at 64 px, 5 iterations, one
thread (a few seconds)."""
import subprocess
import time

import numpy as np
import pytest
import torch

import smplcap
from cli_util import cli, run
from models_util import require_movenet


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    require_movenet("lightning")
    d = tmp_path_factory.mktemp("live")
    run("-q", "make-synthetic-data", "--format", "ipi", "--count", 12, "--sequences", 1, "--width", 256,
        "--height", 256, "--focal", 330, "--out", d / "clips")
    run("-q", "init-checkpoint", "--depth", 18, "--input-size", 64, "--seed", 0, d / "tiny.pt")
    return d, str(d / "clips" / "subject01" / "frames" / "cam0")


def test_window_as_long_as_the_clip_is_the_whole_clip_refinement(clip):
    d, frames = clip
    hmr, body = smplcap.Hmr.load(str(d / "tiny.pt")), smplcap.SMPL("synthetic")
    got = list(smplcap.video.live(frames, hmr, body, window=12, overlap=0, iterations=5, rate=-1, lr=0.05))
    assert [f["index"] for f in got] == list(range(12))
    assert got[-1]["stats"]["dropped"] == 0 and got[-1]["stats"]["returned"] == 12
    # The whole-clip refinement on the same detections (the live detector runs frame by frame as
    # detect_video does), the left/right check off as live has none.
    det = torch.stack([f["detection"] for f in got])
    ref = smplcap.video.capture(frames, None, hmr, body, keypoints=det, iterations=5, fix_left_right=False,
                                progress=False, lr=0.05)
    assert ref.report["detections_flagged"] in (0, -1)  # nothing repaired: the same keypoints went in
    np.testing.assert_allclose(torch.stack([f["crop_to_image"] for f in got]).numpy(), ref.crop_to_image.numpy(),
                               atol=1e-9)
    # Tolerance: live encodes one frame at a time, capture in batches; float32 GEMM sums the same
    # products in another order (last-bit differences, float32's eps is 6e-8), which the 5 SGD steps
    # carry on: measured 6e-8 at lr 0.001 and 1.1e-6 at the lr 0.05 used here (large enough that the
    # iterations matter). 2e-5 is 20 times that, and 10 times below what one iteration more changes
    # (2e-4, checked below: the tolerance can fail).
    tol = 2e-5
    theta = torch.stack([f["theta"] for f in got]).double()
    np.testing.assert_allclose(theta.numpy(), ref.theta.double().numpy(), atol=tol)
    joints = torch.stack([f["joints"] for f in got]).double()
    np.testing.assert_allclose(joints.numpy(), ref.joints.double().numpy(), atol=tol)
    kp2d = torch.stack([f["keypoints_2d"] for f in got]).double()
    np.testing.assert_allclose(kp2d.numpy(), ref.keypoints_2d.double().numpy(), atol=1e-3)  # pixels
    # And it is a refinement: one iteration more gives another answer (the tolerance can fail).
    ref6 = smplcap.video.capture(frames, None, hmr, body, keypoints=det, iterations=6, fix_left_right=False,
                                 progress=False, lr=0.05)
    assert (ref6.theta.double() - ref.theta.double()).abs().max() > 5 * tol


def test_dropped_frames_are_counted_when_the_consumer_is_slow(clip):
    d, frames = clip
    hmr, body = smplcap.Hmr.load(str(d / "tiny.pt")), smplcap.SMPL("synthetic")
    got = []
    for f in smplcap.video.live(frames, hmr, body, window=2, overlap=0, iterations=1, rate=30, queue=1):
        got.append(f)
        time.sleep(0.25)  # a slow consumer: frames arrive every 33 ms
    s = got[-1]["stats"]
    assert s["arrived"] == 12 and s["dropped"] > 0
    assert s["returned"] == len(got) == s["arrived"] - s["dropped"]
    idx = [f["index"] for f in got]
    assert idx == sorted(idx) and len(set(idx)) == len(idx) and idx[-1] <= 11
    assert all(f["latency_s"] >= 0 for f in got)


def test_cli_live_prints_counts_latency_and_rate(clip, tmp_path):
    d, frames = clip
    r = run("-q", "--threads", 1, "capture", "--live", frames, "--live-rate", -1, "--live-window", 6,
            "--live-overlap", 2, "--live-iterations", 2, "--checkpoint", d / "tiny.pt", "--model", "synthetic",
            "--out", tmp_path / "o")
    assert "live: 12 frames arrived" in r.stdout and "12 returned, 0 dropped" in r.stdout and "latency mean" in r.stdout
    rows = (tmp_path / "o" / "live.tsv").read_text().splitlines()
    assert rows[0] == "frame\tlatency_s\ts\ttx\tty" and [int(x.split("\t")[0]) for x in rows[1:]] == list(range(12))
