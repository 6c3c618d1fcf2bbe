# SPDX-License-Identifier: BSD-3-Clause
"""Plain-PyTorch (eager) baseline for bench_nets.cpp: the same generator (torchvision ResNet-50 +
3-iteration regressor), the same K+2 discriminators and the same training step, timed the same way.

Usage: /usr/bin/python3 bench/bench_nets_baseline.py [--threads N] [--seconds S]
"""
import json
import math

import torch
import torchvision

from bench_common import parse_args, timeit


class Regressor(torch.nn.Module):
    def __init__(self, feat=2048, iterations=3):
        super().__init__()
        self.fc1 = torch.nn.Linear(feat + 85, 1024)
        self.drop1 = torch.nn.Dropout(0.5)
        self.fc2 = torch.nn.Linear(1024, 1024)
        self.drop2 = torch.nn.Dropout(0.5)
        self.fc3 = torch.nn.Linear(1024, 85)
        torch.nn.init.xavier_uniform_(self.fc3.weight, gain=0.01)
        torch.nn.init.zeros_(self.fc3.bias)
        mean = torch.zeros(85)
        mean[0] = 0.9
        mean[3] = math.pi
        self.register_buffer("mean_theta", mean)
        self.iterations = iterations

    def forward(self, z):
        theta = self.mean_theta.expand(z.shape[0], -1)
        for _ in range(self.iterations):
            x = torch.cat([z, theta], 1)
            x = self.drop1(torch.relu(self.fc1(x)))
            x = self.drop2(torch.relu(self.fc2(x)))
            theta = theta + self.fc3(x)
        return theta


class Hmr(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.encoder = torchvision.models.resnet50()
        self.encoder.fc = torch.nn.Identity()
        self.regressor = Regressor()

    def forward(self, x):
        return self.regressor(self.encoder(x))


def rodrigues(v):
    angle = v.norm(dim=-1, keepdim=True).clamp_min(1e-8)
    k = v / angle
    kx, ky, kz = k.unbind(-1)
    z = torch.zeros_like(kx)
    K = torch.stack([z, -kz, ky, kz, z, -kx, -ky, kx, z], -1).view(*v.shape[:-1], 3, 3)
    s, c = torch.sin(angle)[..., None], torch.cos(angle)[..., None]
    return torch.eye(3) + s * K + (1 - c) * K @ K


class Discriminator(torch.nn.Module):
    def __init__(self, K=23):
        super().__init__()
        self.K = K
        self.joint_fc1 = torch.nn.Linear(9, 32)
        self.joint_fc2 = torch.nn.Linear(32, 32)
        self.joint_heads_w = torch.nn.Parameter(torch.randn(K, 32) * 0.1)
        self.joint_heads_b = torch.nn.Parameter(torch.zeros(K))
        self.pose_fc1 = torch.nn.Linear(32 * K, 1024)
        self.pose_fc2 = torch.nn.Linear(1024, 1024)
        self.pose_out = torch.nn.Linear(1024, 1)
        self.shape_fc1 = torch.nn.Linear(10, 10)
        self.shape_fc2 = torch.nn.Linear(10, 5)
        self.shape_out = torch.nn.Linear(5, 1)

    def forward(self, theta):
        B = theta.shape[0]
        R = rodrigues(theta[:, 6:75].reshape(B, self.K, 3)).reshape(B, self.K, 9)
        f = torch.relu(self.joint_fc2(torch.relu(self.joint_fc1(R))))
        joints = (f * self.joint_heads_w).sum(-1) + self.joint_heads_b
        pose = self.pose_out(torch.relu(self.pose_fc2(torch.relu(self.pose_fc1(f.reshape(B, -1))))))
        betas = theta[:, 75:85]
        shape = self.shape_out(torch.relu(self.shape_fc2(torch.relu(self.shape_fc1(betas)))))
        return torch.sigmoid(torch.cat([joints, pose, shape], 1))


def main():
    args = parse_args(__doc__)
    torch.manual_seed(0)
    results = {"threads": torch.get_num_threads()}
    a, b = torch.randn(2048, 2048), torch.randn(2048, 2048)
    t = timeit(lambda: torch.mm(a, b), args.seconds)
    results["matmul_gflops"] = 2 * 2048**3 / t / 1e9
    model = Hmr().eval()
    for batch in (1, 16):
        x = torch.randn(batch, 3, 224, 224)
        with torch.no_grad():
            t = timeit(lambda: model(x), args.seconds)
        results[f"infer_b{batch}_img_s"] = batch / t
        results[f"infer_b{batch}_gflops"] = batch * 8.18e9 / t / 1e9  # 4.09 GMAC = 8.18 GFLOP
    # Training step, batch 8 (+ 24 mocap samples), same as BM_TrainStep.
    B = 8
    model.train()
    disc = Discriminator()
    opt_g = torch.optim.Adam(model.parameters(), lr=1e-4, weight_decay=1e-4)
    opt_d = torch.optim.Adam(disc.parameters(), lr=1e-5, weight_decay=1e-4)
    x, target, real = torch.randn(B, 3, 224, 224), torch.randn(B, 85) * 0.1, torch.randn(3 * B, 85) * 0.3

    def step():
        opt_g.zero_grad()
        theta = model(x)
        loss_g = (theta - target).pow(2).sum(1).mean() + (disc(theta) - 1).pow(2).sum(1).mean()
        loss_g.backward()
        opt_g.step()
        opt_d.zero_grad()
        loss_d = (disc(real) - 1).pow(2).sum(1).mean() + disc(theta.detach()).pow(2).sum(1).mean()
        loss_d.backward()
        opt_d.step()

    t = timeit(step, args.seconds)
    results["train_b8_img_s"] = B / t
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
