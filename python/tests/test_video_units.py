# SPDX-License-Identifier: BSD-3-Clause
"""Units at the refinement's API: normalised crop coordinates, or image pixels with crop_to_image;
pixels passed as crop coordinates are refused naming the frame (they used to give a loss of 1e6)."""
import pytest
import torch

import smplcap


@pytest.fixture(scope="module")
def nets(synthetic_model_path):
    torch.manual_seed(0)
    return smplcap.Hmr(depth=18, input_size=64).eval(), smplcap.SMPL(synthetic_model_path)


def test_pixels_are_refused_without_crop_transforms(nets):
    hmr, body = nets
    N = 4
    z = torch.rand(N, 512)
    boxes = torch.tensor([[100.0, 50.0, 220.0, 330.0]]).repeat(N, 1)
    A = smplcap.io.crop_transforms(boxes)                              # [N, 2, 3] crop → pixels
    crop = torch.rand(N, 19, 2) * 1.2 - 0.6                              # normalised crop frame
    pixels = smplcap.io.crop_to_image_points(crop.double(), A).float()  # the same points in pixels
    conf = torch.ones(N, 19)
    with pytest.raises(smplcap.ConfigError, match=r"frame 0.*normalised crop coordinates.*crop_to_image"):
        smplcap.refine_video(hmr, body, features=z, keypoints=pixels, confidences=conf, iterations=1, progress=False)
    a = smplcap.refine_video(hmr, body, features=z, keypoints=crop, confidences=conf, iterations=3, progress=False)
    b = smplcap.refine_video(hmr, body, features=z, keypoints=pixels, confidences=conf, crop_to_image=A,
                             iterations=3, progress=False)
    # Pixels with their crop transforms are the same input as the crop coordinates.
    assert torch.allclose(a.theta, b.theta, atol=1e-4)
    with pytest.raises(smplcap.ConfigError, match=r"crop_to_image must be \[N, 2, 3\]"):
        smplcap.refine_video(hmr, body, features=z, keypoints=pixels, confidences=conf, crop_to_image=A[:2])


def test_features_and_frames_give_the_same_result(nets):
    hmr, body = nets
    N = 3
    frames = torch.randn(N, 3, 64, 64)
    with torch.no_grad():
        z = hmr.encode(frames)
    kp = torch.rand(N, 19, 2) * 0.8 - 0.4
    conf = torch.ones(N, 19)
    a = smplcap.refine_video(hmr, body, features=z, keypoints=kp, confidences=conf, iterations=2, progress=False)
    b = smplcap.refine_video(hmr, body, frames=frames, keypoints=kp, confidences=conf, iterations=2, progress=False)
    assert torch.allclose(a.theta, b.theta, atol=1e-5)
