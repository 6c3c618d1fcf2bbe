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
    A = smplcap.camera.crop_transforms(boxes)                              # [N, 2, 3] crop → pixels
    crop = torch.rand(N, 19, 2) * 1.2 - 0.6                              # normalised crop frame
    pixels = smplcap.camera.crop_to_image_points(crop.double(), A).float()  # the same points in pixels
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


def test_the_projection_has_one_spelling(nets):
    """'paper' (Eq. 3) or 'hmr' in the refiner, the loss and the camera alike; the old 'eq3' is refused."""
    hmr, body = nets
    assert smplcap.VideoRefiner(hmr, body, projection="hmr").options["projection"] == "hmr"
    assert smplcap.VideoRefiner(hmr, body).options["projection"] == "paper"
    with pytest.raises(smplcap.ConfigError, match=r"projection.*\"paper\".*\"hmr\".*got \"eq3\""):
        smplcap.VideoRefiner(hmr, body, projection="eq3")
    X, cam = torch.rand(2, 5, 3), torch.tensor([[2.0, 0.1, -0.2], [0.5, 0.0, 0.3]])
    paper = smplcap.camera.weak_perspective_project(X, cam)
    assert torch.allclose(paper, cam[:, None, :1] * X[..., :2] + cam[:, None, 1:])
    hmr_form = smplcap.camera.weak_perspective_project(X, cam, projection="hmr")
    assert torch.allclose(hmr_form, cam[:, None, :1] * (X[..., :2] + cam[:, None, 1:]))
    with pytest.raises(smplcap.ConfigError, match="eq3"):
        smplcap.camera.weak_perspective_project(X, cam, projection="eq3")


def test_tracking_returns_one_result_that_unpacks():
    """video.track_person: a TrackResult (keypoints [N, 19, 3], chosen [N]) that also unpacks; the larger
    person is followed; camera.keypoint_boxes holds a box through a frame without one."""
    def person(cx, size):
        kp = torch.zeros(19, 3)
        kp[:, 0] = cx + size * (torch.arange(19) % 5 / 4.0 - 0.5)
        kp[:, 1] = 200 + size * (torch.arange(19) // 5 / 3.0 - 0.5)
        kp[:, 2] = 0.9
        return kp
    people = [torch.stack([person(100, 40), person(300, 120)]), torch.stack([person(305, 120)]), torch.zeros(0, 19, 3)]
    r = smplcap.video.track_person(people)
    assert isinstance(r, smplcap.video.TrackResult) and r.chosen == [1, 0, -1]
    kp, chosen = r
    assert torch.equal(kp, r.keypoints) and kp.shape == (3, 19, 3)
    assert torch.equal(kp[1], people[1][0]) and float(kp[2].abs().sum()) == 0.0
    boxes = smplcap.camera.keypoint_boxes(kp)
    assert torch.equal(boxes[2], boxes[1]) and boxes.dtype == torch.float64
    with pytest.raises(smplcap.ConfigError, match="frame 0"):
        smplcap.video.track_person([torch.zeros(1, 18, 3)])
