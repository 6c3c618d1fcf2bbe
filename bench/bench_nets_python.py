# SPDX-License-Identifier: BSD-3-Clause
"""bench_nets.cpp's measurements through the Python bindings (smplcap.Hmr, smplcap.Discriminator,
smplcap.losses, torch.optim), to compare with bench_nets_baseline.py at the same thread count.

Usage: PYTHONPATH=build/python /usr/bin/python3 bench/bench_nets_python.py [--threads N] [--seconds S]
       [--batches 1 16] [--no-train] [--native]
--native calls the extension's modules directly, without the torch.nn.Module wrappers, to measure their per-call cost.
"""
import json

import torch

import smplcap
from bench_common import parse_args, timeit

Hmr, Discriminator, losses = smplcap.Hmr, smplcap.Discriminator, smplcap.losses


def main():
    def extra(ap):
        ap.add_argument("--batches", type=int, nargs="*", default=[1, 16])
        ap.add_argument("--no-train", action="store_true")
        ap.add_argument("--native", action="store_true")

    args = parse_args(__doc__, extra)
    torch.manual_seed(0)
    module = Hmr(depth=50).eval()
    disc_module = Discriminator()
    hmr, disc = (module._native_object(), disc_module._native_object()) if args.native else (module, disc_module)
    flops = hmr.flops_per_image
    results = {"threads": torch.get_num_threads(), "native": args.native,
               "caching_allocator": smplcap.caching_allocator_enabled(),
               "LD_PRELOAD": __import__("os").environ.get("LD_PRELOAD", "")}
    for batch in args.batches:
        x = torch.randn(batch, 3, 224, 224)
        with torch.inference_mode():
            t = timeit(lambda: hmr.decode(hmr.encode(x)), args.seconds)
        results[f"infer_b{batch}_img_s"] = batch / t
        results[f"infer_b{batch}_gflops"] = batch * flops / t / 1e9
    if args.no_train:
        print(json.dumps(results, indent=1))
        return
    B = 8
    hmr.train()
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
