# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.keypoints: MoveNet as a torch.nn.Module (C++ keypoints::MoveNet behind it)."""

import pytest
import torch

import smplcap
from models_util import require_movenet


def test_missing_model_names_the_fetch_command(tmp_path):
    with pytest.raises(smplcap.IoError, match="tools/fetch_models.sh"):
        smplcap.keypoints.MoveNet(models_dir=tmp_path)
    with pytest.raises(smplcap.ConfigError):
        smplcap.keypoints.MoveNet(variant="medium")


def test_coco_to_keypoints_neck_and_head_top():
    coco = torch.zeros(17, 3)
    coco[5] = torch.tensor([10.0, 20.0, 0.9])   # left shoulder
    coco[6] = torch.tensor([30.0, 20.0, 0.7])   # right shoulder
    kp = smplcap.keypoints.coco_to_keypoints(coco)
    assert kp.shape == (19, 3)
    names = smplcap.keypoint_names()
    assert kp[names.index("neck")].tolist() == pytest.approx([20.0, 20.0, 0.7])
    assert kp[names.index("head_top")].tolist() == [0.0, 0.0, 0.0]
    assert kp[names.index("left_shoulder")].tolist() == pytest.approx([10.0, 20.0, 0.9])


def test_movenet_module_forward_and_detect():
    require_movenet("lightning")
    net = smplcap.keypoints.MoveNet(variant="lightning")
    assert isinstance(net, torch.nn.Module)
    assert net.input_size == 192 and "lightning" in repr(net)
    raw = net(torch.full((2, 192, 192, 3), 100, dtype=torch.uint8))
    assert raw.shape == (2, 1, 17, 3) and raw.dtype == torch.float32
    det = net.detect(torch.full((2, 90, 160, 3), 50, dtype=torch.uint8))
    assert det.keypoints.shape == (2, 19, 3) and det.coco.shape == (2, 17, 3) and det.crops.shape == (2, 4)
    assert not torch.isnan(det.keypoints).any()
    one = net.detect(torch.full((90, 160, 3), 50, dtype=torch.uint8))
    assert torch.equal(one.coco[0], det.coco[0])
    with pytest.raises(smplcap.ConfigError):
        net(torch.zeros(1, 100, 100, 3, dtype=torch.uint8))
