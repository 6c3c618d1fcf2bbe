# SPDX-License-Identifier: BSD-3-Clause
"""bench_nets.cpp's measurements through the Python bindings (smplcap.Hmr, smplcap.Discriminator,
smplcap.losses, torch.optim), to compare with bench_nets_baseline.py at the same thread count.

Usage: PYTHONPATH=build/python /usr/bin/python3 bench/bench_nets_python.py [--threads N] [--seconds S]
"""
import argparse
import json
import os
import time

import torch

try:
    import smplcap
    Hmr, Discriminator, losses = smplcap.Hmr, smplcap.Discriminator, smplcap.losses
except AttributeError:  # package re-exports not in place yet: use the extension directly
    from smplcap import _smplcap
    Hmr, Discriminator, losses = _smplcap.Hmr, _smplcap.Discriminator, _smplcap.losses


def timeit(fn, seconds):
    fn()
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= seconds and n >= 3:
            return dt / n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--caching-allocator", action="store_true",
                    help="install smplcap's caching CPU allocator for the whole process")
    args = ap.parse_args()
    if args.caching_allocator:
        import smplcap
        smplcap.set_caching_allocator(True)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    hmr = Hmr("resnet50").eval()
    flops = hmr.flops_per_image
    results = {"threads": torch.get_num_threads()}
    for batch in (1, 16):
        x = torch.randn(batch, 3, 224, 224)
        with torch.inference_mode():
            t = timeit(lambda: hmr.decode(hmr.encode(x)), args.seconds)
        results[f"infer_b{batch}_img_s"] = batch / t
        results[f"infer_b{batch}_gflops"] = batch * flops / t / 1e9
    B = 8
    hmr.train()
    disc = Discriminator()
    opt_g = torch.optim.Adam(hmr.parameters(), lr=1e-4, weight_decay=1e-4)
    opt_d = torch.optim.Adam(disc.parameters(), lr=1e-5, weight_decay=1e-4)
    x, target, real = torch.randn(B, 3, 224, 224), torch.randn(B, 85) * 0.1, torch.randn(3 * B, 85) * 0.3

    def step():
        opt_g.zero_grad()
        theta = hmr(x)
        loss_g = (theta - target).pow(2).sum(1).mean() + losses.generator_adversarial(disc.forward_theta(theta)).mean()
        loss_g.backward()
        opt_g.step()
        opt_d.zero_grad()
        loss_d = losses.discriminator_adversarial(disc.forward_theta(real), disc.forward_theta(theta.detach()))
        loss_d.backward()
        opt_d.step()

    t = timeit(step, args.seconds)
    results["train_b8_img_s"] = B / t
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
