#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Interleaving: does smplcap slow down when its torch calls alternate with another
library's? Times, in one process and thread count:

  * smplcap's SMPL forward (batch 1, vertices) alone, and alternating call by call with smplx's
    lbs() in plain PyTorch (bench_body_baseline.py's copy), timing only smplcap's calls;
  * the same for smplx's lbs() (alone / alternating with smplcap);
  * the video refiner (ResNet-50-sized decoder, T frames, a few iterations), which alternates
    matrix products (BLAS) with skinning loops (OpenMP) by itself, alone and with a smplx call
    between refine calls.

Run it once per BLAS to compare OpenBLAS builds (bench/bench_interleave.sh does both):
    PYTHONPATH=build/python /usr/bin/python3 bench/bench_interleave.py [--threads 2]
    LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-openmp PYTHONPATH=build/python /usr/bin/python3 bench/bench_interleave.py
"""
import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_body_baseline import lbs, smplx_arrays  # noqa: E402  (plain-PyTorch smplx lbs)

import smplcap  # noqa: E402


def blas_name():
    with open("/proc/self/maps") as f:
        for line in f:
            if "libopenblas" in line or "libblas" in line:
                p = line.split()[-1]
                if "openblas-openmp" in p:
                    return "openblas-openmp"
                if "openblas-pthread" in p:
                    return "openblas-pthread"
    return "other"


def per_call(fn, other, seconds):
    """Median ms of fn() over calls for about `seconds`; with `other`, each fn() call follows one
    other() call (other's time not counted)."""
    for _ in range(3):
        if other:
            other()
        fn()
    ts, t_end = [], time.perf_counter() + seconds
    while time.perf_counter() < t_end or len(ts) < 5:
        if other:
            other()
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--iterations", type=int, default=5)
    ap.add_argument("--json", default=None, help="also write the numbers here")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    smplcap.set_num_threads(a.threads)
    torch.manual_seed(0)
    with tempfile.TemporaryDirectory() as d:
        path = smplcap.make_synthetic_model(os.path.join(d, "m.h5"))
        body = smplcap.SMPL(path)
        smplx_args = smplx_arrays(path)
    betas, pose = torch.randn(1, 10), torch.randn(1, 72) * 0.5

    def smplx_call():
        with torch.no_grad():
            v, t, p, j, par, w = smplx_args
            lbs(betas, pose, v, t, p, j, par, w)

    def smplcap_call():
        with torch.no_grad():
            body(betas=betas, pose=pose, return_keypoints=False)

    hmr = smplcap.Hmr(depth=50)
    hmr.eval()
    T = a.frames
    z = torch.randn(T, 2048).relu()
    x = torch.rand(T, 19, 2) * 1.6 - 0.8
    conf = torch.ones(T, 19)

    def refine_call():
        smplcap.refine_video(hmr, body, features=z, keypoints=x, confidences=conf, iterations=a.iterations,
                             progress=False)

    res = {"blas": blas_name(), "threads": a.threads}
    res["smplcap_smpl_alone_ms"] = per_call(smplcap_call, None, a.seconds)
    res["smplcap_smpl_interleaved_ms"] = per_call(smplcap_call, smplx_call, a.seconds)
    res["smplx_alone_ms"] = per_call(smplx_call, None, a.seconds)
    res["smplx_interleaved_ms"] = per_call(smplx_call, smplcap_call, a.seconds)
    res["refine_alone_ms"] = per_call(refine_call, None, a.seconds)
    res["refine_interleaved_ms"] = per_call(refine_call, smplx_call, a.seconds)
    res["refine_frames"], res["refine_iterations"] = T, a.iterations
    print(f"BLAS {res['blas']}, {a.threads} threads (median ms per call)")
    print(f"  smplcap SMPL forward, batch 1: alone {res['smplcap_smpl_alone_ms']:.3f}, "
          f"alternating with smplx {res['smplcap_smpl_interleaved_ms']:.3f}")
    print(f"  smplx lbs, batch 1:            alone {res['smplx_alone_ms']:.3f}, "
          f"alternating with smplcap {res['smplx_interleaved_ms']:.3f}")
    print(f"  refine {T} frames x {a.iterations} it:  alone {res['refine_alone_ms']:.1f}, "
          f"after a smplx call {res['refine_interleaved_ms']:.1f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
