# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.eval against numpy computations written here."""
import math

import numpy as np
import pytest
import torch

import smplcap


def _umeyama_np(x, y):
    mx, my = x.mean(0), y.mean(0)
    xc, yc = x - mx, y - my
    u, s, vt = np.linalg.svd(yc.T @ xc)
    d = np.sign(np.linalg.det(u @ vt))
    D = np.diag([1.0, 1.0, d])
    r = u @ D @ vt
    scale = (s * np.diag(D)).sum() / (xc ** 2).sum()
    return scale * xc @ r.T + my


def test_metrics_match_numpy():
    rng = np.random.default_rng(0)
    gt = rng.normal(size=(6, 14, 3))
    pred = gt + 0.05 * rng.normal(size=(6, 14, 3))
    ref = np.linalg.norm(pred - gt, axis=-1).mean(1)
    np.testing.assert_allclose(smplcap.eval.mpjpe(pred, gt).numpy(), ref, rtol=1e-10)
    hips = lambda a: a - a[:, [2, 3]].mean(1, keepdims=True)  # noqa: E731
    ref_root = np.linalg.norm(hips(pred) - hips(gt), axis=-1).mean(1)
    got = smplcap.eval.mpjpe(torch.from_numpy(pred), torch.from_numpy(gt), root_joints=smplcap.eval.LSP_MID_HIP)
    np.testing.assert_allclose(got.numpy(), ref_root, rtol=1e-10)
    ref_pa = np.array([np.linalg.norm(_umeyama_np(p, g) - g, axis=-1).mean() for p, g in zip(pred, gt)])
    np.testing.assert_allclose(smplcap.eval.pa_mpjpe(pred, gt).numpy(), ref_pa, rtol=1e-8)
    assert (smplcap.eval.pa_mpjpe(pred, gt).numpy() <= ref + 1e-12).all()


def test_pck_and_accel_error_match_numpy():
    rng = np.random.default_rng(1)
    gt = rng.uniform(0, 100, size=(5, 14, 2))
    pred = gt + rng.normal(scale=4.0, size=gt.shape)
    vis = (rng.uniform(size=(5, 14)) > 0.2).astype(np.float64)
    head = np.linalg.norm(gt[:, 12] - gt[:, 13], axis=-1)
    ok = (np.linalg.norm(pred - gt, axis=-1) <= 0.5 * head[:, None]) & (vis > 0)
    np.testing.assert_allclose(smplcap.eval.pck(pred, gt, vis).numpy(), ok.sum(1) / (vis > 0).sum(1), rtol=1e-12)
    seq_gt = rng.normal(size=(12, 24, 3))
    seq_pred = seq_gt + 0.01 * rng.normal(size=seq_gt.shape)
    acc = lambda x: x[:-2] - 2 * x[1:-1] + x[2:]  # noqa: E731
    ref = np.linalg.norm(acc(seq_pred) - acc(seq_gt), axis=-1).mean(1)
    np.testing.assert_allclose(smplcap.eval.accel_error(seq_pred, seq_gt).numpy(), ref, rtol=1e-10)


def test_bad_shapes_raise_config_error():
    with pytest.raises(smplcap.ConfigError, match="same shape"):
        smplcap.eval.mpjpe(np.zeros((2, 3, 3)), np.zeros((2, 4, 3)))


def test_interior_angle_and_foot_skating_are_eval_measures():
    # Closed forms: a right angle, and an ankle sliding 3-4-5 mm per frame while the reference rests.
    a, b, c = torch.tensor([1.0, 0, 0]), torch.zeros(3), torch.tensor([0, 2.0, 0])
    assert abs(smplcap.eval.interior_angle_deg(a, b, c).item() - 90.0) < 1e-9
    t = torch.arange(4, dtype=torch.float64)
    ref = torch.zeros(4, 14, 3, dtype=torch.float64)
    ours = torch.zeros(4, 14, 3, dtype=torch.float64)
    ours[:, 0, 0], ours[:, 0, 2] = 0.003 * t, 0.004 * t  # right ankle (LSP 0)
    mm, steps = smplcap.eval.foot_skating(ours, ref)
    assert steps == 2 * 3 and abs(mm - 5.0 / 2) < 1e-9  # both ankles rest; the left one does not move
    mm, steps = smplcap.eval.foot_skating(ours, ref, torch.tensor([0, 1, 2, 9]), ankles=[0])
    assert steps == 2 and abs(mm - 5.0) < 1e-9
    e = smplcap.eval.accel_error(ours, ref, frame_index=torch.tensor([0, 1, 2, 9]))
    assert e.shape == (2,) and torch.isfinite(e[0]) and torch.isnan(e[1])


def test_finite_mean_as_documented():
    # docs/evaluation.md: the mean of the finite entries; NaN when none is.
    v = torch.tensor([[1.0, float("nan")], [float("inf"), 5.0]])
    assert smplcap.eval.finite_mean(v) == 3.0
    assert math.isnan(smplcap.eval.finite_mean(torch.tensor([float("nan"), float("-inf")])))
    assert smplcap.eval.finite_mean(np.arange(4.0)) == 1.5
