# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.losses: hand-computed values and masks."""
import math

import pytest
import torch

import smplcap
from smplcap import _smplcap as _C

losses = getattr(smplcap, "losses", _C.losses)


def test_hand_computed():
    pred = torch.tensor([[[0.0, 0.0], [1.0, 1.0]]])
    gt = torch.tensor([[[1.0, 0.0], [1.0, 3.0]]])
    assert losses.reprojection(pred, gt, torch.ones(1, 2)).item() == 3.0
    # (Δh in cm)²: 10 cm → 100
    assert losses.height(torch.tensor([1.7]), torch.tensor([1.8])).item() == pytest.approx(100.0, rel=1e-5)
    half = torch.full((2, 25), 0.5)
    assert losses.generator_adversarial(half)[0].item() == 6.25
    assert losses.discriminator_adversarial(half, half).item() == 12.5
    p = torch.zeros(1, 72)
    p[0, 2] = math.pi / 2
    assert losses.smpl_params(p, torch.zeros(1, 10), torch.zeros(1, 72), torch.zeros(1, 10)).item() == pytest.approx(4.0, abs=1e-5)
    j = torch.zeros(1, 4, 3)
    j[0, 2, 0] = 2.0
    # Both sets are centred on the mid-hip (LSP 2, 3): pelvis x = 1, so the aligned x are -1, -1, 1, -1.
    assert losses.joints3d(j, torch.zeros(1, 4, 3)).item() == pytest.approx(4.0)


def test_masked_mean_switches_off():
    v = torch.tensor([1.0, 2.0, 3.0], requires_grad=True)
    assert losses.masked_mean(v, torch.tensor([1.0, 0.0, 1.0])).item() == 2.0
    off = losses.masked_mean(v, torch.zeros(3))
    off.backward()
    assert off.item() == 0.0 and v.grad.abs().sum() == 0


def test_hmr_loss_terms(synthetic_model_path):
    smpl = smplcap.SMPL(synthetic_model_path)
    loss = losses.HmrLoss(smpl)
    theta = (torch.randn(2, 85) * 0.1).requires_grad_()
    kp = torch.cat([torch.randn(2, 14, 2), torch.ones(2, 14, 1)], 2)
    out = loss(theta, keypoints2d=kp, joints3d=torch.randn(2, 14, 3), has_3d=torch.tensor([1.0, 0.0]),
               d_fake=torch.full((2, 25), 0.5))
    assert set(out) == {"reproject", "joints3d", "smpl", "height", "adversarial", "total"}
    expect = 60 * out["reproject"] + 60 * out["joints3d"] + out["adversarial"]
    assert out["total"].item() == pytest.approx(expect.item(), rel=1e-5)
    out["total"].backward()
    assert theta.grad.abs().sum() > 0
