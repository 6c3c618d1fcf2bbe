#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Video refinement (SPEC.md §6) in plain PyTorch against smplcap's VideoRefiner, same process, same
generator weights (ResNet-50 decoder, F = 2048), same SMPL-size synthetic model and inputs.

The plain version is what one writes with torch alone, already without full-mesh skinning: the
regressor as nn.Linear layers (weights left requiring grad, the optimiser holding only Z), the
concatenated [z ‖ Θ] input every regressor iteration, and smplx's lbs() applied only to the vertices
the keypoint regressor uses (joints from J_regressor·shapedirs precomputed).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_video_baseline.py [--frames 1000] [--iterations 100]
"""
import argparse
import os
import tempfile
import time

import numpy as np
import torch
import torch.nn.functional as F

import smplcap


def batch_rodrigues(rot_vecs):  # smplx/lbs.py
    batch_size = rot_vecs.shape[0]
    angle = torch.norm(rot_vecs + 1e-8, dim=1, keepdim=True)
    rot_dir = rot_vecs / angle
    cos = torch.unsqueeze(torch.cos(angle), dim=1)
    sin = torch.unsqueeze(torch.sin(angle), dim=1)
    rx, ry, rz = torch.split(rot_dir, 1, dim=1)
    zeros = torch.zeros((batch_size, 1), dtype=rot_vecs.dtype)
    K = torch.cat([zeros, -rz, ry, rz, zeros, -rx, -ry, rx, zeros], dim=1).view((batch_size, 3, 3))
    ident = torch.eye(3, dtype=rot_vecs.dtype).unsqueeze(dim=0)
    return ident + sin * K + (1 - cos) * torch.bmm(K, K)


def transform_mat(R, t):
    return torch.cat([F.pad(R, [0, 0, 0, 1]), F.pad(t, [0, 0, 0, 1], value=1)], dim=2)


def batch_rigid_transform(rot_mats, joints, parents):  # smplx/lbs.py
    joints = torch.unsqueeze(joints, dim=-1)
    rel_joints = joints.clone()
    rel_joints[:, 1:] -= joints[:, parents[1:]]
    tm = transform_mat(rot_mats.reshape(-1, 3, 3), rel_joints.reshape(-1, 3, 1)).reshape(-1, joints.shape[1], 4, 4)
    chain = [tm[:, 0]]
    for i in range(1, parents.shape[0]):
        chain.append(torch.matmul(chain[parents[i]], tm[:, i]))
    transforms = torch.stack(chain, dim=1)
    posed_joints = transforms[:, :, :3, 3]
    rel = transforms - F.pad(torch.matmul(transforms, F.pad(joints, [0, 0, 0, 1])), [3, 0, 0, 0, 0, 0, 0, 0])
    return posed_joints, rel


class PlainKeypoints:
    """smplx lbs() restricted to the keypoint regressor's support vertices."""

    def __init__(self, a):
        self.parents = a["kintree_table"][0].long()
        self.parents[0] = -1
        kreg = a["cocoplus_regressor"].float()
        sub = (kreg.abs().sum(0) > 0).nonzero().squeeze(1)
        self.kreg = kreg[:, sub]
        self.v_template = a["v_template"].float()[sub]
        self.shapedirs = a["shapedirs"].float()[sub][..., :10]
        self.posedirs = a["posedirs"].float()[sub].reshape(-1, 207).T.contiguous()  # [207, M*3]
        self.weights = a["weights"].float()[sub]
        J = a["J_regressor"].float()
        self.J_template = J @ a["v_template"].float()
        self.J_shapedirs = torch.einsum("ji,ikl->jkl", J, a["shapedirs"].float()[..., :10])

    def __call__(self, betas, pose):
        B = betas.shape[0]
        v_shaped = self.v_template + torch.einsum("bl,mkl->bmk", betas, self.shapedirs)
        Jr = self.J_template + torch.einsum("bl,jkl->bjk", betas, self.J_shapedirs)
        rot = batch_rodrigues(pose.reshape(-1, 3)).view(B, -1, 3, 3)
        pf = (rot[:, 1:] - torch.eye(3)).view(B, -1)
        v_posed = v_shaped + torch.matmul(pf, self.posedirs).view(B, -1, 3)
        joints, A = batch_rigid_transform(rot, Jr, self.parents)
        T = torch.matmul(self.weights, A.view(B, 24, 16)).view(B, -1, 4, 4)
        vh = torch.cat([v_posed, torch.ones(B, v_posed.shape[1], 1)], dim=2)
        verts = torch.matmul(T, vh.unsqueeze(-1))[:, :, :3, 0]
        return joints, torch.einsum("km,bmc->bkc", self.kreg, verts), rot


class Regressor(torch.nn.Module):
    def __init__(self, sd, F_=2048):
        super().__init__()
        self.fc1, self.fc2, self.fc3 = torch.nn.Linear(F_ + 85, 1024), torch.nn.Linear(1024, 1024), torch.nn.Linear(1024, 85)
        with torch.no_grad():
            for n in ("fc1", "fc2", "fc3"):
                getattr(self, n).weight.copy_(sd[f"regressor.{n}.weight"])
                getattr(self, n).bias.copy_(sd[f"regressor.{n}.bias"])
        self.register_buffer("mean", sd["regressor.mean_theta"].clone().view(1, 85))

    def forward(self, z):
        theta = self.mean.expand(z.shape[0], 85)
        for _ in range(3):
            h = torch.relu(self.fc1(torch.cat([z, theta], 1)))
            h = torch.relu(self.fc2(h))
            theta = theta + self.fc3(h)
        return theta


def plain_refine(reg, kp_model, z0, x, c, iterations, lr=1e-3, w=(10.0, 100.0, 25.0)):
    with torch.no_grad():
        th0 = reg(z0)
        _, k0, R0 = kp_model(th0[:, 75:], th0[:, 3:75])
        p0 = th0[:, 0:1, None] * k0[..., :2] + th0[:, None, 1:3]
        wt = torch.exp(-(c * (p0 - x).pow(2).sum(-1)).sum(-1))
        R0 = R0.view(z0.shape[0], 24, 3, 3)
    z = z0.clone().requires_grad_(True)
    opt = torch.optim.SGD([z], lr=lr)
    first = last = None
    for _ in range(iterations):
        opt.zero_grad()
        th = reg(z)
        _, k, R = kp_model(th[:, 75:], th[:, 3:75])
        p = th[:, 0:1, None] * k[..., :2] + th[:, None, 1:3]
        l2d = (c.unsqueeze(-1) * (x - p).abs()).sum()
        linit = (wt.view(-1, 1, 1, 1) * (R.view(-1, 24, 3, 3) - R0).pow(2)).sum()
        ls = (k[1:] - k[:-1]).pow(2).sum()
        total = w[0] * l2d + w[1] * linit + w[2] * ls
        total.backward()
        opt.step()
        first = total.item() if first is None else first
        last = total.item()
    return first, last


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--skip-plain", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    smplcap.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as d:
        path = smplcap.make_synthetic_model(os.path.join(d, "m.h5"))
        body = smplcap.SMPL(path)
        import h5py
        with h5py.File(path, "r") as f:
            a = {k: torch.from_numpy(np.asarray(f[k])) for k in f.keys() if f[k].dtype.kind in "fiub"}
    torch.manual_seed(0)
    hmr = smplcap.Hmr(depth=50)
    hmr.eval()
    sd = hmr.state_dict()
    N, T = args.frames, args.iterations
    z = torch.randn(N, 2048).relu()
    x = torch.rand(N, 19, 2) * 1.2 - 0.6
    c = torch.rand(N, 19)
    print(f"threads={args.threads} frames={N} iterations={T}")
    reg, kp_model = Regressor(sd), PlainKeypoints(a)
    # Same computation: the plain initial decoding matches smplcap's.
    ref = smplcap.VideoRefiner(hmr, body, iterations=0, progress=False).refine(z[:8], x[:8], c[:8])
    with torch.no_grad():
        th = reg(z[:8])
        _, k, _ = kp_model(th[:, 75:], th[:, 3:75])
    print(f"check: |theta diff| {float((th - ref.theta_init).abs().max()):.2e}, "
          f"|keypoint diff| {float((k - ref.keypoints_init).abs().max()):.2e}")
    if not args.skip_plain:
        plain_refine(reg, kp_model, z[:64], x[:64], c[:64], 1)  # warm-up
        t0 = time.perf_counter()
        f0, f1 = plain_refine(reg, kp_model, z, x, c, T)
        tp = time.perf_counter() - t0
        print(f"plain PyTorch: {tp:.2f} s ({1e3 * tp / T:.1f} ms/iteration); loss {f0:.4g} -> {f1:.4g}")
    r = smplcap.VideoRefiner(hmr, body, iterations=1, progress=False)
    r.refine(z[:64], x[:64], c[:64])  # warm-up
    r.set_options(iterations=T)
    t0 = time.perf_counter()
    res = r.refine(z, x, c)
    ts = time.perf_counter() - t0
    tot = res.losses["total"][0]
    print(f"smplcap VideoRefiner: {ts:.2f} s ({1e3 * ts / T:.1f} ms/iteration); loss {float(tot[0]):.4g} -> {float(tot[-1]):.4g}")
    if not args.skip_plain:
        print(f"speed-up: {tp / ts:.2f}x")


if __name__ == "__main__":
    main()
