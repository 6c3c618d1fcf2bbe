# SPDX-License-Identifier: BSD-3-Clause
# Written by hand (the eval module landed after the stubgen run); keep in step with bind_eval.cpp.
"""Pose-accuracy metrics: MPJPE, PA-MPJPE, PCK, acceleration error."""
from typing import Any, List, Optional

import torch

LSP_MID_HIP: List[int]
SMPL_PELVIS: List[int]

def mpjpe(pred: Any, gt: Any, *, root_joints: Optional[List[int]] = ..., mask: Any = ...) -> torch.Tensor:
    """pred, gt: [B, J, 3] (or [J, 3]) -> [B] mean per-joint error in the input's unit."""
def pa_mpjpe(pred: Any, gt: Any, *, mask: Any = ...) -> torch.Tensor:
    """pred, gt: [B, J, 3] -> [B] MPJPE after per-sample similarity Procrustes alignment."""
def pck(pred: Any, gt: Any, visibility: Any = ..., *, threshold: float = ..., reference: Any = ...) -> torch.Tensor:
    """pred, gt: [B, J, 2]; visibility [B, J]; reference [B] (default LSP head segment) -> [B]."""
def lsp_head_size(gt: Any) -> torch.Tensor:
    """[B, J>=14, D] -> [B] neck-to-head-top length."""
def accel_error(pred: Any, gt: Any, valid: Any = ...) -> torch.Tensor:
    """pred, gt: [T, J, 3] -> [T-2]; valid [T] masks frames."""
