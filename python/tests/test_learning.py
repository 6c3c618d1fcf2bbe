# SPDX-License-Identifier: BSD-3-Clause
"""Tests that say what they check: training learns, refinement refines.

- 50 fixed-seed steps of the small config (configs/synthetic_small.yaml at a reduced size) bring the
  validation MPJPE below the mean-pose baseline (always predicting the regressor's start Θ̄).
- Refining a small synthetic sequence with ground truth brings MPJPE and the acceleration error
  below the initial single-frame decoding's.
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


def test_refinement_beats_the_single_frame_decoding(synthetic_model_path):
    # Ground truth: a smooth 24-frame motion. The single-frame decoding is the truth plus
    # independent per-frame error (z fitted so that f_d(z_t) = Θ*_t + ε_t), as a single-image
    # regressor's jitter; the 2D input is the truth's exact projection (Eq. 3).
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
    noise = torch.cat([torch.zeros(T, 3), 0.08 * torch.randn(T, 72), torch.zeros(T, 10)], 1)
    z = torch.randn(T, 512).relu().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=0.05)
    for _ in range(300):
        opt.zero_grad()
        (hmr.decode(z) - (theta_gt + noise)).pow(2).sum().backward()
        opt.step()
    z = z.detach()
    gt = body(betas=theta_gt[:, 75:], pose=theta_gt[:, 3:75]).keypoints.detach()  # [T, 19, 3]
    kp2d = cam[:, :1].unsqueeze(1) * gt[:, :, :2] + cam[:, 1:].unsqueeze(1)      # Eq. 3
    res = smplcap.refine_video(hmr, body, features=z, keypoints=kp2d, confidences=torch.ones(T, 19),
                               iterations=100, progress=False)
    before = (_mpjpe(res.keypoints_init, gt), _accel(res.keypoints_init, gt))
    after = (_mpjpe(res.keypoints, gt), _accel(res.keypoints, gt))
    print(f"MPJPE {before[0]:.1f} -> {after[0]:.1f} mm, acceleration error {before[1]:.2f} -> {after[1]:.2f} mm/frame^2")
    assert before[0] > 5, "the initial decoding should be off by the injected error"
    assert after[0] < before[0] and after[1] < before[1], (before, after)
