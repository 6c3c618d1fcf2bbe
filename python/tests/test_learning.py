# SPDX-License-Identifier: BSD-3-Clause
"""Tests that say what they check: training learns, refinement refines.

- 50 fixed-seed steps of the small config (configs/synthetic_small.yaml at a reduced size) bring the
  validation MPJPE below the mean-pose baseline (always predicting the regressor's start Θ̄).
- Refining a small synthetic sequence whose start has two limbs rotated off (a bias only the 2D
  keypoints reveal) and per-frame jitter beats, in MPJPE against the ground truth, two baselines
  computed without the refiner's 2D term: a temporal smoother of the same start (the better of a 3-
  and a 5-tap centred moving average of its 3D keypoints) and the refiner with the 2D term off
  (issue 33). tests/mutants/ runs this test against a refiner that only smooths.
"""
import pathlib

import pytest
import torch

import smplcap

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def small_sets(tmp_path_factory, synthetic_model_path):
    d = tmp_path_factory.mktemp("learning_sets")
    body = smplcap.SMPL(synthetic_model_path)
    size = dict(width=128, height=128, focal=240)
    for fmt, count, seed, sub in (("h36m", 160, 1, "h36m_train"), ("h36m", 40, 2, "h36m_val"),
                                  ("mocap", 400, 4, "mocap")):
        smplcap.data.make_synthetic_data(body, str(d / sub), format=fmt, count=count, seed=seed, **size)
    return d


def test_fifty_steps_beat_the_mean_pose(small_sets, tmp_path):
    d = small_sets
    overrides = [
        f"run.dir={tmp_path / 'run'}", "run.threads=0", "run.seed=0", "run.validate_every=50",
        "run.checkpoint_every=0", "model.input_size=64", "data.batch_size=16", "data.num_workers=1",
        "optim.epochs_adam=1", "optim.epochs_sgd=0", "optim.steps_per_epoch=50",
    ]
    cfg = {"data": {"train": [{"path": str(d / "h36m_train" / "h36m_train.h5"), "format": "h36m"}],
                    "mocap": [{"path": str(d / "mocap" / "mocap.npz")}],
                    "val": [{"path": str(d / "h36m_val" / "h36m_train.h5"), "format": "h36m"}]}}
    text = smplcap.resolve_config(REPO / "configs" / "synthetic_small.yaml", overrides)
    import yaml
    base = yaml.safe_load(text)
    base["data"].update(cfg["data"])
    s = smplcap.train(base)
    assert s["steps"] == 50 and s["finished"]
    trained, baseline = s["last_val"]["val/mpjpe"], s["baseline_val"]["val/mpjpe"]
    print(f"50 steps: val MPJPE {trained:.1f} mm, mean-pose baseline {baseline:.1f} mm")
    assert trained < baseline, (trained, baseline)


def _lsp_rel(kp):  # [T, 19, 3] → LSP-14 relative to the mid-hip
    return kp[:, :14] - kp[:, 2:4].mean(1, keepdim=True)


def _mpjpe(pred, gt):
    return float((_lsp_rel(pred) - _lsp_rel(gt)).norm(dim=-1).mean()) * 1000


def _accel(pred, gt):
    p, g = _lsp_rel(pred), _lsp_rel(gt)
    return float(((p[2:] - 2 * p[1:-1] + p[:-2]) - (g[2:] - 2 * g[1:-1] + g[:-2])).norm(dim=-1).mean()) * 1000


def _moving_average(kp, taps):
    """Centred moving average over time (edge frames repeated): [T, J, 3] -> [T, J, 3]."""
    pad = taps // 2
    x = torch.cat([kp[:1].expand(pad, -1, -1), kp, kp[-1:].expand(pad, -1, -1)])
    return torch.stack([x[i:i + taps].mean(0) for i in range(kp.shape[0])])


# Two limbs off in the start: SMPL joints 17 (right shoulder, about z) and 4 (left knee, about x).
_LIMBS_OFF = ((17, 2, 1.0), (4, 0, -1.0))


def test_refinement_beats_a_smoother_and_the_refiner_without_2d(synthetic_model_path):
    # Ground truth: a smooth 24-frame motion. The single-frame decoding (the start) is the truth
    # with two limbs rotated 1 rad off and independent per-frame jitter (0.04 rad on every pose
    # value), z fitted so that f_d(z_t) = Θ*_t + bias + ε_t; the 2D input is the truth's exact
    # projection (Eq. 3). Only the 2D keypoints can correct the limbs.
    torch.manual_seed(0)
    body = smplcap.SMPL(synthetic_model_path)
    hmr = smplcap.Hmr(depth=18, input_size=64).eval()
    with torch.no_grad():
        hmr.regressor.fc3.weight.mul_(10.0)  # let Θ reach the targets from moderate z
    T = 24
    t = torch.linspace(0, 1, T).view(T, 1)
    pose = torch.zeros(T, 72)
    pose[:, 0] = 3.1416  # upright in the camera frame (y down)
    pose[:, 3:] = 0.3 * torch.sin(6 * t + torch.arange(69).view(1, 69))
    cam = torch.tensor([[0.9, 0.0, 0.0]]).repeat(T, 1)
    theta_gt = torch.cat([cam, pose, torch.zeros(T, 10)], 1)
    start = theta_gt + torch.cat([torch.zeros(T, 3), 0.04 * torch.randn(T, 72), torch.zeros(T, 10)], 1)
    for joint, axis, angle in _LIMBS_OFF:
        start[:, 3 + 3 * joint + axis] += angle
    z = torch.randn(T, 512).relu().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=0.05)
    for _ in range(300):
        opt.zero_grad()
        (hmr.decode(z) - start).pow(2).sum().backward()
        opt.step()
    z = z.detach()
    gt = body(betas=theta_gt[:, 75:], pose=theta_gt[:, 3:75]).keypoints.detach()  # [T, 19, 3]
    kp2d = cam[:, :1].unsqueeze(1) * gt[:, :, :2] + cam[:, 1:].unsqueeze(1)      # Eq. 3
    # The start's 3D keypoints, decoded here (not by the refiner).
    with torch.no_grad():
        th = hmr.decode(z)
        kp_start = body(betas=th[:, 75:], pose=th[:, 3:75]).keypoints
    # The paper's weights (10, 100, 25); plain SGD at lr 0.01 (the default 0.001 moves this
    # untrained network's Θ too little in 100 iterations: see docs/video.md, "Refinement against
    # baselines").
    opts = dict(iterations=100, lr=1e-2, progress=False)
    res = smplcap.refine_video(hmr, body, features=z, keypoints=kp2d, confidences=torch.ones(T, 19), **opts)
    no_2d = smplcap.refine_video(hmr, body, features=z, keypoints=kp2d, confidences=torch.ones(T, 19),
                                 weight_2d=0.0, **opts)
    assert torch.allclose(res.keypoints_init, kp_start, atol=1e-4), "the refiner's start is not f_d(z)"
    smooth = {taps: _mpjpe(_moving_average(kp_start, taps), gt) for taps in (3, 5)}
    start_e, refined, without_2d = _mpjpe(kp_start, gt), _mpjpe(res.keypoints, gt), _mpjpe(no_2d.keypoints, gt)
    best_smooth = min(smooth.values())
    print(f"MPJPE: start {start_e:.1f} mm, refined {refined:.1f}, moving average 3-tap {smooth[3]:.1f} / "
          f"5-tap {smooth[5]:.1f}, refiner without the 2D term {without_2d:.1f}; acceleration error "
          f"{_accel(kp_start, gt):.2f} -> {_accel(res.keypoints, gt):.2f} mm/frame^2")
    assert start_e > 50, "the start should be off by the limbs and the jitter"
    assert refined < best_smooth, f"refinement {refined:.1f} mm does not beat a smoother of its start ({best_smooth:.1f})"
    assert refined < without_2d, f"refinement {refined:.1f} mm does not beat itself without the 2D term ({without_2d:.1f})"
    assert _accel(res.keypoints, gt) < _accel(kp_start, gt)
