# SPDX-License-Identifier: BSD-3-Clause
"""Training throughput (images/s): smplcap's C++ trainer (smplcap.train, the code `smplcap train`
runs) against a plain-PyTorch training step of the same networks, batch and thread count, in the
same process and session.

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_train.py --depth 50 --size 224 --batch 64 \
        --data data/synthetic [--steps 4] [--threads 2] [--ranks 2 --bin build/bin]

With --ranks N (data parallel on this machine, the global batch split over N ranks, cores / N
threads each): smplcap runs `smplcap train --nproc N` (c10d/Gloo), the plain-PyTorch step runs
under torch.nn.parallel.DistributedDataParallel on Gloo, N processes from torch.multiprocessing.

The smplcap number is batch / median step time over the steps after the first (each step: the
generator update on Eq. 1 with the SMPL-based losses, then the discriminator update on Eq. 10;
loading runs in a worker thread). The plain-PyTorch step has the same encoder (torchvision
ResNet), the same 3-iteration regressor with dropout and the same K + 2 discriminators, Adam on
both; its loss stands in for Eq. 1 with a quadratic on Θ (no SMPL forward), so it does slightly
less work than smplcap's step.
"""
import argparse
import json
import os
import statistics
import tempfile
import time

import torch
import torch.nn as nn
import torchvision


class Regressor(nn.Module):
    def __init__(self, feat):
        super().__init__()
        self.fc1 = nn.Linear(feat + 85, 1024)
        self.fc2 = nn.Linear(1024, 1024)
        self.out = nn.Linear(1024, 85)
        self.drop = nn.Dropout(0.5)
        self.register_buffer("mean", torch.zeros(85))

    def forward(self, z):
        theta = self.mean.expand(z.shape[0], 85)
        for _ in range(3):
            h = self.drop(torch.relu(self.fc1(torch.cat([z, theta], 1))))
            h = self.drop(torch.relu(self.fc2(h)))
            theta = theta + self.out(h)
        return theta


def rodrigues(aa):
    angle = aa.norm(dim=-1, keepdim=True).clamp_min(1e-8)
    k = aa / angle
    K = torch.zeros(*aa.shape[:-1], 3, 3)
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K = K - K.transpose(-1, -2)
    s, c = torch.sin(angle)[..., None], torch.cos(angle)[..., None]
    return torch.eye(3) + s * K + (1 - c) * K @ K


class Discriminator(nn.Module):
    def __init__(self):
        super().__init__()
        self.j1, self.j2 = nn.Linear(9, 32), nn.Linear(32, 32)
        self.heads_w = nn.Parameter(torch.randn(23, 32) * 0.1)
        self.heads_b = nn.Parameter(torch.zeros(23))
        self.p1, self.p2, self.p3 = nn.Linear(736, 1024), nn.Linear(1024, 1024), nn.Linear(1024, 1)
        self.s1, self.s2, self.s3 = nn.Linear(10, 10), nn.Linear(10, 5), nn.Linear(5, 1)

    def forward(self, theta):
        R = rodrigues(theta[:, 6:75].reshape(-1, 23, 3)).reshape(-1, 23, 9)
        f = torch.relu(self.j2(torch.relu(self.j1(R))))
        joint = (f * self.heads_w).sum(-1) + self.heads_b
        pose = self.p3(torch.relu(self.p2(torch.relu(self.p1(f.reshape(-1, 736))))))
        shape = self.s3(torch.relu(self.s2(torch.relu(self.s1(theta[:, 75:])))))
        return torch.sigmoid(torch.cat([joint, pose, shape], 1))


def plain_pytorch(depth, size, batch, steps, ddp=False):
    enc = getattr(torchvision.models, f"resnet{depth}")()
    enc.fc = nn.Identity()
    reg = Regressor(2048 if depth == 50 else 512)
    disc = Discriminator()
    if ddp:
        enc = nn.parallel.DistributedDataParallel(enc)
        reg = nn.parallel.DistributedDataParallel(reg)
        disc = nn.parallel.DistributedDataParallel(disc)
    og = torch.optim.Adam(list(enc.parameters()) + list(reg.parameters()), lr=1e-4, weight_decay=1e-4)
    od = torch.optim.Adam(disc.parameters(), lr=1e-5, weight_decay=1e-4)
    x = torch.randn(batch, 3, size, size)
    target = torch.randn(batch, 85) * 0.1
    real = torch.randn(3 * batch, 85) * 0.3
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        theta = reg(enc(x))
        loss = 60 * (theta - target).abs().mean() + ((disc(theta) - 1) ** 2).sum(1).mean()
        og.zero_grad()
        loss.backward()
        og.step()
        ld = ((disc(real) - 1) ** 2).sum(1).mean() + (disc(theta.detach()) ** 2).sum(1).mean()
        od.zero_grad()
        ld.backward()
        od.step()
        times.append(time.perf_counter() - t0)
    return times


def _pytorch_rank(rank, world, port, depth, size, batch, steps, threads, out):
    import torch.distributed as dist
    torch.set_num_threads(threads)
    torch.manual_seed(rank)
    dist.init_process_group("gloo", init_method=f"tcp://127.0.0.1:{port}", rank=rank, world_size=world)
    times = plain_pytorch(depth, size, batch // world, steps, ddp=True)
    if rank == 0:
        with open(out, "w") as f:
            json.dump(times, f)
    dist.destroy_process_group()


def plain_pytorch_ranks(depth, size, batch, steps, threads, ranks):
    import torch.multiprocessing as mp
    out = tempfile.mkdtemp(prefix="bench_train_pt_") + "/times.json"
    # Each rank's BLAS/OpenMP pools sized like its intra-op threads (read when torch loads in the
    # spawned interpreter), so N ranks do not run N x cores threads.
    os.environ["OMP_NUM_THREADS"] = os.environ["OPENBLAS_NUM_THREADS"] = str(max(1, threads // ranks))
    port = 29000 + os.getpid() % 1000
    mp.spawn(_pytorch_rank, args=(ranks, port, depth, size, batch, steps, max(1, threads // ranks), out),
             nprocs=ranks, join=True)
    with open(out) as f:
        return json.load(f)


def smplcap_trainer(depth, size, batch, steps, data, threads, ranks=1, bin_dir="build/bin"):
    run = tempfile.mkdtemp(prefix="bench_train_") + "/run"
    cfg = {
        "run": {"dir": run, "threads": threads, "log_every": 1000, "checkpoint_every": 0},
        "model": {"depth": depth, "input_size": size, "body_model": "synthetic"},
        "data": {"train": [{"path": f"{data}/h36m_train/h36m_train.h5", "format": "h36m"}],
                 "mocap": [{"path": f"{data}/mocap/mocap.npz"}],
                 "batch_size": batch, "mocap_factor": 3, "num_workers": 1},
        "optim": {"epochs_adam": 1, "epochs_sgd": 0, "steps_per_epoch": steps},
    }
    if ranks > 1:
        import subprocess
        cfg["run"]["threads"] = max(1, threads // ranks)
        path = os.path.join(os.path.dirname(run), "config.yaml")
        with open(path, "w") as f:
            json.dump(cfg, f)  # JSON is YAML
        subprocess.run([os.path.join(bin_dir, "smplcap"), "-q", "train", "--config", path, "--nproc", str(ranks)],
                       check=True)
    else:
        import smplcap
        smplcap.train(cfg)
    with open(os.path.join(run, "log.jsonl")) as f:
        rows = [json.loads(line) for line in f]
    return [r["step_s"] for r in rows if "step_s" in r]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--depth", type=int, default=50)
    ap.add_argument("--size", type=int, default=224)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--data", default="data/synthetic")
    ap.add_argument("--only", choices=["smplcap", "pytorch"], default=None)
    ap.add_argument("--ranks", type=int, default=1, help="data-parallel processes (global batch split)")
    ap.add_argument("--bin", default="build/bin", help="folder of the smplcap CLI (for --ranks > 1)")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    res = {}
    if a.only != "pytorch":
        t = smplcap_trainer(a.depth, a.size, a.batch, a.steps, a.data, a.threads, a.ranks, a.bin)
        res["smplcap"] = a.batch / statistics.median(t[1:] if len(t) > 1 else t)
    if a.only != "smplcap":
        if a.ranks > 1:
            t = plain_pytorch_ranks(a.depth, a.size, a.batch, a.steps, a.threads, a.ranks)
        else:
            t = plain_pytorch(a.depth, a.size, a.batch, a.steps)
        res["pytorch"] = a.batch / statistics.median(t[1:] if len(t) > 1 else t)
    line = f"ResNet-{a.depth} @ {a.size}, batch {a.batch}, {a.ranks} rank(s), {a.threads} threads in all:"
    for k, v in res.items():
        line += f" {k} {v:.2f} img/s"
    if len(res) == 2:
        line += f" (ratio {res['smplcap'] / res['pytorch']:.3f})"
    print(line)


if __name__ == "__main__":
    main()
