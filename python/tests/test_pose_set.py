# SPDX-License-Identifier: BSD-3-Clause
"""The training-pose set from motion capture (data/motions.h) from Python: the shipped file reads,
its poses give back their fitted joints, and the fit is reachable."""
import os

import pytest
import torch

smplcap = pytest.importorskip("smplcap")

SHIPPED = os.path.join(os.path.dirname(__file__), "..", "..", "data", "poses", "cmu_poses.npz")


def test_shipped_pose_set_reads_and_reproduces_its_joints(synthetic_model_path):
    s = smplcap.data.read_pose_set(SHIPPED)
    n = s["poses"].shape[0]
    assert s["poses"].shape == (n, 72) and s["betas"].shape == (n, 10) and n > 1000
    assert all(c.startswith("cmu_") for c in s["clips"])
    assert int(s["clip"].max()) < len(s["clips"]) and int(s["kind"].max()) < len(s["kinds"])
    body = smplcap.SMPL(synthetic_model_path)
    j = body.forward_joints(pose=s["poses"], betas=s["betas"]).joints[:, s["joint_index"]]
    d = (j - s["joints"]).norm(dim=2).mean(1) * 1000  # mm per joint
    # Within the fit's reported residual, plus float16's rounding of what is stored.
    assert float((d - s["residual_mm"]).max()) < 3.0
    # The discriminator's reader takes the same file.
    m = smplcap.data.read_mocap(SHIPPED)
    assert len(m) == n and torch.allclose(m.pose, s["poses"])


def test_fit_poses_to_joints_from_python(synthetic_model_path, tmp_path):
    body = smplcap.SMPL(synthetic_model_path)
    pose = torch.zeros(2, 72)
    pose[:, 1] = torch.tensor([0.5, 2.5])   # two headings
    pose[:, 3 * 18 + 2] = -1.0              # left elbow bent
    idx = [1, 2, 4, 5, 7, 8, 12, 15, 16, 17, 18, 19, 20, 21]
    targets = body.forward_joints(pose=pose).joints[:, idx]
    start = smplcap.data.fit_poses_to_joints(body, targets, idx, iterations=0)
    fit = smplcap.data.fit_poses_to_joints(body, targets, idx, iterations=200, fit_betas=False)
    assert float(fit["residual_mm"].max()) < 10.0 < float(start["residual_mm"].max())
    with pytest.raises(smplcap.ConfigError, match="SMPL joint index"):
        smplcap.data.fit_poses_to_joints(body, targets, [0] * (len(idx) - 1) + [24])
    # A dict as read_pose_set gives it writes back.
    s = smplcap.data.read_pose_set(SHIPPED)
    out = tmp_path / "copy.npz"
    smplcap.data.write_pose_set(s, str(out))
    assert smplcap.data.read_pose_set(str(out))["clips"] == s["clips"]
