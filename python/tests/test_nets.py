# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.Hmr / smplcap.Discriminator against torchvision, autograd and checkpoints."""
import os

import numpy as np
import pytest
import torch

import smplcap
from smplcap import _smplcap as _C

Hmr = getattr(smplcap, "Hmr", _C.Hmr)
Discriminator = getattr(smplcap, "Discriminator", _C.Discriminator)

torchvision = pytest.importorskip("torchvision")


def _random_bn(model):
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.1, 0.1)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)


def test_encode_matches_torchvision_resnet50(tmp_path):
    torch.manual_seed(0)
    tv = torchvision.models.resnet50()
    _random_bn(tv)
    tv.eval()
    path = str(tmp_path / "resnet50.pth")
    torch.save(tv.state_dict(), path)
    tv.fc = torch.nn.Identity()
    x = torch.randn(2, 3, 224, 224)
    with torch.no_grad():
        ref = tv(x)
    hmr = Hmr(depth=50, encoder_weights=path).eval()
    with torch.no_grad():
        z = hmr.encode(x)  # the batch-norm-folded path
    assert z.shape == (2, 2048)
    assert ((z - ref).norm() / ref.norm()).item() < 1e-4
    z2 = hmr.encode(x)  # autograd on: the module path
    assert z2.requires_grad
    assert ((z2 - ref).norm() / ref.norm()).item() < 1e-4


def test_state_dict_names_are_torchvision():
    hmr = Hmr(depth=18, input_size=64)
    tv = torchvision.models.resnet18()
    keys = {k[len("encoder."):] for k in hmr.state_dict() if k.startswith("encoder.")}
    assert keys == {k for k in tv.state_dict() if not k.startswith("fc.")}


def test_decode_shapes_and_autograd():
    torch.manual_seed(0)
    hmr = Hmr(depth=18, input_size=64).train()
    x = torch.randn(2, 3, 64, 64)
    z = hmr.encode(x)
    assert z.shape == (2, 512)
    theta = hmr.decode(z)
    assert theta.shape == (2, 85)
    thetas = hmr.decode(z, all_iterations=True)
    assert len(thetas) == 3
    disc = Discriminator()
    s = disc.forward_theta(theta)
    assert s.shape == (2, 25)
    (theta.pow(2).sum() + s.sum()).backward()
    for p in list(hmr.parameters()) + list(disc.parameters()):
        assert p.grad is not None and p.grad.abs().sum() > 0
    # torch.optim works on the live parameters.
    opt = torch.optim.SGD(hmr.parameters(), lr=0.1)
    before = next(hmr.parameters()).detach().clone()
    opt.step()
    assert not torch.equal(before, next(hmr.parameters()))


def test_refine_z_with_frozen_weights():
    hmr = Hmr(depth=18, input_size=64).eval().requires_grad_(False)
    z = torch.randn(3, 512, requires_grad=True)
    theta = hmr.decode(z)
    theta.pow(2).sum().backward()
    assert z.grad is not None and z.grad.abs().sum() > 0
    assert all(p.grad is None for p in hmr.parameters())


def test_discriminator_counts():
    d = Discriminator()
    assert sum(p.numel() for p in d.parameters()) == 1807619
    assert d.num_outputs == 25


def test_checkpoint_roundtrip_and_errors(tmp_path):
    torch.manual_seed(0)
    hmr = Hmr(depth=18, input_size=64).eval()
    d = Discriminator()
    path = str(tmp_path / "ckpt.pt")
    smplcap.save_checkpoint(path, hmr, discriminator=d, epoch=2)
    back = Hmr.load(path).eval()
    x = torch.randn(1, 3, 64, 64)
    with torch.no_grad():
        assert torch.allclose(hmr(x), back(x), atol=1e-6)
    other = Hmr(depth=34, input_size=64)
    with pytest.raises(ValueError, match="missing keys|has shape"):
        smplcap.load_checkpoint(path, other)
    with pytest.raises(OSError):
        Hmr.load(str(tmp_path / "nope.pt"))


def test_predict_boxes_and_keypoints():
    hmr = Hmr(depth=18)
    img = np.random.randint(0, 255, (240, 320, 3), dtype=np.uint8)
    out = hmr.predict([img], boxes=[[50, 20, 150, 220]])
    assert out["theta"].shape == (1, 85)
    assert out["crops"].shape == (1, 3, 224, 224)
    kp = torch.tensor([[60.0, 30.0, 1.0], [140.0, 210.0, 1.0]])
    out = hmr.predict([img], keypoints=[kp])
    assert out["crop_center"][0].tolist() == pytest.approx([100.0, 120.0])
    with pytest.raises(ValueError):
        hmr.predict([img])


def test_write_prediction_files_hold_the_prediction(tmp_path, synthetic_model_path):
    import json
    import h5py
    hmr = Hmr(depth=18)
    body = smplcap.SMPL(synthetic_model_path)
    img = np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    out = hmr.predict([img, img], boxes=[[10, 10, 100, 110], [20, 5, 150, 115]], smpl=body)
    base = tmp_path / "sub" / "frame"
    smplcap.write_prediction(out, base, index=1, image="frame.png")
    with h5py.File(f"{base}_smpl.h5", "r") as f:
        for k in ("theta", "cam", "pose", "betas", "joints", "keypoints3d", "keypoints2d", "crop_center",
                  "crop_to_image"):
            np.testing.assert_allclose(f[k][0], getattr(out, k)[1].numpy(), rtol=1e-6, atol=1e-6, err_msg=k)
        assert f.attrs["image"] == "frame.png"
    j = json.loads(open(f"{base}_smpl.json").read())
    np.testing.assert_allclose(j["theta"], out.theta[1].numpy(), rtol=1e-6, atol=1e-6)
    assert j["image"] == "frame.png" and len(j["keypoints2d"]) == 19 * 2
    with pytest.raises(smplcap.ConfigError, match="out of range"):
        smplcap.write_prediction(out, tmp_path / "x", index=2)
    with pytest.raises(smplcap.ConfigError, match="body-model"):
        smplcap.write_prediction(hmr.predict([img], boxes=[[10, 10, 100, 110]]), tmp_path / "y")


def test_io_image_files_are_rgb(tmp_path):
    rgb = np.zeros((6, 8, 3), np.uint8)
    rgb[..., 0] = 200  # red
    rgb[2, 3] = (1, 2, 3)
    smplcap.io.write_image(tmp_path / "a.png", rgb)
    # An independent decoder (torchvision, RGB [3, H, W]) sees the same pixels.
    tv = torchvision.io.read_image(str(tmp_path / "a.png"))
    np.testing.assert_array_equal(tv.permute(1, 2, 0).numpy(), rgb)
    np.testing.assert_array_equal(smplcap.io.read_image(tmp_path / "a.png").numpy(), rgb)
    with pytest.raises(smplcap.IoError, match="none.png"):
        smplcap.io.read_image(tmp_path / "none.png")


def _rodrigues_plain(aa):
    """Axis-angle [N, 3] -> rotation matrices [N, 3, 3] (Rodrigues' formula, written out here)."""
    theta = aa.norm(dim=1, keepdim=True)
    k = aa / theta.clamp_min(1e-12)
    kx, ky, kz = k[:, 0], k[:, 1], k[:, 2]
    zero = torch.zeros_like(kx)
    K = torch.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero], 1).view(-1, 3, 3)
    s, c = torch.sin(theta).view(-1, 1, 1), torch.cos(theta).view(-1, 1, 1)
    return torch.eye(3, dtype=aa.dtype).expand_as(K) + s * K + (1 - c) * (K @ K)


def test_regressor_and_discriminators_match_plain_pytorch():
    # The same weights through a plain-PyTorch computation of SPEC section 4 (HMR's layout): the
    # 3-iteration error-feedback regressor from the mean Θ, and the K + 2 discriminators.
    torch.manual_seed(4)
    hmr = Hmr(depth=18, input_size=64).eval()
    p = dict(hmr.named_parameters())
    mean = dict(hmr.named_buffers())["regressor.mean_theta"]
    lin = torch.nn.functional.linear
    z = torch.randn(5, 512)
    theta = mean.expand(5, 85)
    thetas = []
    for _ in range(3):
        h = torch.relu(lin(torch.cat([z, theta], 1), p["regressor.fc1.weight"], p["regressor.fc1.bias"]))
        h = torch.relu(lin(h, p["regressor.fc2.weight"], p["regressor.fc2.bias"]))
        theta = theta + lin(h, p["regressor.fc3.weight"], p["regressor.fc3.bias"])
        thetas.append(theta)
    with torch.no_grad():
        ours = hmr.decode(z, all_iterations=True)
    for a, b in zip(ours, thetas):
        torch.testing.assert_close(a, b.detach(), rtol=1e-5, atol=1e-5)

    disc = Discriminator()
    q = dict(disc.named_parameters())
    th = torch.randn(5, 85) * 0.5
    R = _rodrigues_plain(th[:, 6:75].reshape(-1, 3)).view(5, 23, 9)
    f = torch.relu(lin(torch.relu(lin(R, q["joint_fc1.weight"], q["joint_fc1.bias"])), q["joint_fc2.weight"],
                       q["joint_fc2.bias"]))                                       # [5, 23, 32]
    joint = (f * q["joint_heads.weight"]).sum(-1) + q["joint_heads.bias"]           # one unit per joint
    allj = torch.relu(lin(f.reshape(5, -1), q["pose_fc1.weight"], q["pose_fc1.bias"]))
    allj = lin(torch.relu(lin(allj, q["pose_fc2.weight"], q["pose_fc2.bias"])), q["pose_out.weight"], q["pose_out.bias"])
    shp = torch.relu(lin(th[:, 75:], q["shape_fc1.weight"], q["shape_fc1.bias"]))
    shp = lin(torch.relu(lin(shp, q["shape_fc2.weight"], q["shape_fc2.bias"])), q["shape_out.weight"], q["shape_out.bias"])
    expect = torch.sigmoid(torch.cat([joint, allj, shp], 1))
    with torch.no_grad():
        torch.testing.assert_close(disc.forward_theta(th), expect.detach(), rtol=1e-5, atol=1e-5)
    # Not vacuous: the outputs differ between samples and from 0.5.
    assert expect.std(0).min() > 1e-4 and (expect - 0.5).abs().max() > 1e-3
