# SPDX-License-Identifier: BSD-3-Clause
"""What bench_nets_baseline.py and bench_nets_python.py share: the timing loop and the command line
(threads, seconds per measurement, optional caching allocator), so both measure the same way."""
import argparse
import os
import time

import torch


def timeit(fn, seconds):
    """Mean seconds per call over at least `seconds` and 3 calls, after one warm-up call."""
    fn()
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= seconds and n >= 3:
            return dt / n


def parse_args(description, extra=None):
    """--threads, --seconds, --caching-allocator (+ what `extra(parser)` adds); applies the thread
    count and the allocator."""
    ap = argparse.ArgumentParser(description=description)
    if extra is not None:
        extra(ap)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--caching-allocator", action="store_true",
                    help="install smplcap's caching CPU allocator for the whole process")
    args = ap.parse_args()
    if args.caching_allocator:
        import smplcap
        smplcap.set_caching_allocator(True)
    torch.set_num_threads(args.threads)
    return args
