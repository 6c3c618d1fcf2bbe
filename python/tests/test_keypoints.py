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


# --- Which person (issue 32): a rendered clip with two people, one near the camera, one far ---------

_H, _W, _F = 240, 320, 300.0
_NEAR, _FAR = (-1.6, 0.3, 3.2), (0.2, 0.3, 5.0)  # (x, y, z) m: the near body at the frame's left edge


def _two_person_clip(tmp_path, frames=3):
    """Frames [T, H, W, 3] uint8 and each body's projected 19 keypoints [T, 19, 2] (near, far)."""
    model = smplcap.make_synthetic_model(str(tmp_path / "m.h5"))
    body = smplcap.SMPL(model)
    colors = smplcap.render.part_colors(body.lbs_weights, body.faces)
    cam = smplcap.render.PinholeCamera(_F, _F, _W / 2, _H / 2)
    out = body(global_orient=torch.tensor([[3.14159265, 0.0, 0.0]]))  # upright in the camera frame (y down)
    images, near_kp, far_kp = [], [], []
    for t in range(frames):
        img = torch.full((_H, _W, 3), 90, dtype=torch.uint8)
        for (x, y, z), kps in ((_FAR, far_kp), (_NEAR, near_kp)):  # the far one first, the near one over it
            shift = torch.tensor([x + 0.02 * t, y, z])
            img = smplcap.render.render_mesh(img, out.vertices[0] + shift, body.faces, colors, cam)[0]
            kps.append(smplcap.render.project_points(out.keypoints[0] + shift, cam))
        images.append(img)
    return torch.stack(images), torch.stack(near_kp), torch.stack(far_kp)


def _distance(detected, projected):
    """Mean pixel distance [T] of the confident detected keypoints to a body's projected ones."""
    c = detected[..., 2] > 0
    d = (detected[..., :2] - projected).norm(dim=-1)
    return torch.stack([d[t][c[t]].mean() for t in range(detected.shape[0])])


def _box(kp, pad=10.0):
    x0, y0 = kp[..., 0].min().item() - pad, kp[..., 1].min().item() - pad
    return (x0, y0, kp[..., 0].max().item() + pad - x0, kp[..., 1].max().item() + pad - y0)


def test_detect_follows_the_largest_person_or_the_given_box(tmp_path):
    require_movenet("lightning")
    frames, near, far = _two_person_clip(tmp_path)
    net = smplcap.keypoints.MoveNet()
    # Default: the largest person (the near one), in every frame.
    det = net.detect(frames)
    to_near, to_far = _distance(det.keypoints, near), _distance(det.keypoints, far)
    assert (to_near < 30).all() and (3 * to_near < to_far).all(), (to_near, to_far)
    # person=(x, y, w, h) around the far one in the first frame: that one, in every frame.
    det = net.detect(frames, person=_box(far[0]))
    to_near, to_far = _distance(det.keypoints, near), _distance(det.keypoints, far)
    assert (to_far < 30).all() and (3 * to_far < to_near).all(), (to_near, to_far)
    with pytest.raises(smplcap.ConfigError, match="x, y, w, h"):
        net.detect(frames, person=(1, 2, 3))
    with pytest.raises(smplcap.ConfigError, match="width and height"):
        net.detect(frames, person=(10, 10, -5, 20))
    with pytest.raises(smplcap.ConfigError, match="looks like fractions of the frame"):
        net.detect(frames, person=(0.6, 0.2, 0.2, 0.5))
    with pytest.raises(smplcap.ConfigError, match="lies outside the 320 x 240 frame"):
        net.detect(frames, person=(400, 10, 50, 100))


def test_cli_detect_person_box(tmp_path):
    require_movenet("lightning")
    import json
    from cli_util import run
    frames, near, far = _two_person_clip(tmp_path, frames=2)
    folder = tmp_path / "frames"
    folder.mkdir()
    for t in range(frames.shape[0]):
        smplcap.io.write_image(str(folder / f"f{t:03d}.png"), frames[t])

    def centroids(out):
        c = []
        for f in sorted(out.glob("*_keypoints.json")):
            k = torch.tensor(json.loads(f.read_text())["people"][0]["pose_keypoints_2d"]).view(-1, 3)
            k = k[k[:, 2] > 0]
            c.append(k[:, :2].mean(0))
        return torch.stack(c)

    run("-q", "detect", folder, "--out", tmp_path / "largest")
    run("-q", "detect", folder, "--out", tmp_path / "far", "--person", ",".join(f"{v:.1f}" for v in _box(far[0])))
    for out, want, other in (("largest", near, far), ("far", far, near)):
        c = centroids(tmp_path / out)
        assert c.shape == (2, 2)
        assert ((c - want.mean(1)).norm(dim=-1) < (c - other.mean(1)).norm(dim=-1)).all(), (out, c)


def test_track_person_takes_the_given_box():
    # Two people per frame (OpenPose input): a large one at x 0-100, a small one at x 200-230.
    def person(x0, x1, y0, y1):
        p = torch.zeros(19, 3)
        p[:, 0] = torch.linspace(x0, x1, 19)
        p[:, 1] = torch.linspace(y0, y1, 19)
        p[:, 2] = 0.9
        return p
    people = [torch.stack([person(200, 230, 50, 110), person(0, 100, 0, 200)]) for _ in range(3)]
    assert smplcap.video.track_person(people).chosen == [1, 1, 1]  # the largest
    assert smplcap.video.track_person(people, person=(195, 45, 40, 70)).chosen == [0, 0, 0]
    # A box around nobody: nobody is followed (never someone else).
    assert smplcap.video.track_person(people, person=(400, 400, 20, 20)).chosen == [-1, -1, -1]


def test_capture_follows_the_chosen_person(tmp_path):
    # capture(person=...) with the built-in detector: the result's detections are that person's.
    require_movenet("lightning")
    frames, near, far = _two_person_clip(tmp_path, frames=2)
    folder = tmp_path / "frames"
    folder.mkdir()
    for t in range(frames.shape[0]):
        smplcap.io.write_image(str(folder / f"f{t:03d}.png"), frames[t])
    torch.manual_seed(0)
    hmr, body = smplcap.Hmr(depth=18, input_size=64).eval(), smplcap.SMPL(tmp_path / "m.h5")
    for person, want, other in ((None, near, far), (_box(far[0]), far, near)):
        r = smplcap.video.capture(str(folder), None, hmr, body, person=person, iterations=1, progress=False)
        assert (3 * _distance(r.detections, want) < _distance(r.detections, other)).all(), person
