# SPDX-License-Identifier: BSD-3-Clause
"""Mutant (issue 33), a pytest plugin (-p smoothing_refiner): a refiner that only smooths.
smplcap.refine_video returns the start (the single-frame decoding) averaged over 5 frames instead of
the optimised keypoints. python/tests/test_learning.py's refinement test must fail on it."""
import types

import torch

import smplcap

_real = smplcap.refine_video


def _smoothing_refine_video(*args, **kwargs):
    res = _real(*args, **kwargs)
    k = res.keypoints_init
    x = torch.cat([k[:1], k[:1], k, k[-1:], k[-1:]])
    smooth = torch.stack([x[i:i + 5].mean(0) for i in range(k.shape[0])])
    return types.SimpleNamespace(keypoints=smooth, keypoints_init=k, theta_init=res.theta_init)


smplcap.refine_video = _smoothing_refine_video
print("mutant smoothing_refiner: active")
