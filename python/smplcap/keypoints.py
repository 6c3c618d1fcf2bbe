# SPDX-License-Identifier: BSD-3-Clause
"""2D keypoints: Google's MoveNet (Apache-2.0 weights) run on libtorch from its TF.js graph files.

    import smplcap
    net = smplcap.keypoints.MoveNet(variant="lightning")   # or "thunder"
    raw = net(crops)                 # [B, 192, 192, 3] uint8 RGB -> [B, 1, 17, 3] (y, x, score)
    det = net.detect(frames)         # list of [H, W, 3] uint8 RGB, or [N, H, W, 3]
    det.keypoints                    # [N, 19, 3] (x px, y px, confidence), the library's 19 keypoints

The model files come from `./dev.sh deps` or `tools/fetch_models.sh` (thunder: `--thunder`) into
$SMPLCAP_MODELS (default ~/.cache/smplcap/models); without them MoveNet(...) raises
smplcap.IoError naming that command. docs/keypoints.md has the details.
"""
from __future__ import annotations

import os
from typing import NamedTuple, Optional, Sequence, Union

import torch
from torch import Tensor, nn

from . import _smplcap as _C

_K = _C.keypoints
default_models_dir = _K.default_models_dir
movenet_model_path = _K.movenet_model_path
coco_to_keypoints = _K.coco_to_keypoints
crop_and_resize = _K.crop_and_resize
letterbox = _K.letterbox
next_region = _K.next_region
SUPPORTED_OPS = _K.SUPPORTED_OPS

__all__ = ["MoveNet", "Detections", "default_models_dir", "movenet_model_path", "coco_to_keypoints",
           "crop_and_resize", "letterbox", "next_region", "SUPPORTED_OPS"]


class Detections(NamedTuple):
    """MoveNet.detect's result for N frames."""
    keypoints: Tensor  #: [N, 19, 3] float32 (x px, y px, confidence); below min_score all zero
    coco: Tensor       #: [N, 17, 3] float32 (x px, y px, score), MoveNet's COCO-17 order
    crops: Tensor      #: [N, 4] float64 (x0, y0, x1, y1) crop region of each frame


class MoveNet(nn.Module):
    """MoveNet single-person pose detector as a torch.nn.Module (no trainable parameters: the graph's
    weights live in the C++ executor; inference only, under torch.no_grad semantics).

    forward(images): [B, S, S, 3] uint8/int RGB (S = 192 lightning, 256 thunder) -> [B, 1, 17, 3]
    float32 (y, x, score), equal to TF.js's execution of the same files.
    """

    def __init__(self, variant: str = "lightning", models_dir: Optional[Union[str, "os.PathLike[str]"]] = None):
        super().__init__()
        self._native = _K._MoveNet(variant, "" if models_dir is None else os.fspath(models_dir))

    @property
    def variant(self) -> str:
        return self._native.variant

    @property
    def input_size(self) -> int:
        return self._native.input_size

    def _native_object(self):
        return self._native

    def forward(self, images: Tensor) -> Tensor:
        return self._native.forward(images)

    def detect(self, frames: Union[Tensor, Sequence[Tensor]], *, min_score: float = 0.2,
               crop_keypoint_score: float = 0.2, track: bool = True, search: bool = True,
               person: Optional[Sequence[float]] = None) -> Detections:
        """MoveNet's recommended inference on whole frames of any size (letterbox, then the crop
        region from the previous frame's keypoints), in image pixels, scores below min_score zeroed.

        Which person (docs/keypoints.md): a frame where nobody is followed yet is searched (the
        letterbox and 13 smaller windows) and the largest person taken, or with person=(x, y, w, h)
        (a box in the first frame's pixels: top-left corner, size) the one overlapping it most;
        later frames are cropped around that person. search=False: the letterbox alone (MoveNet's
        own pick)."""
        if isinstance(frames, Tensor) and frames.dim() == 3:
            frames = [frames]
        k, c, r = self._native.detect(frames, min_score=min_score, crop_keypoint_score=crop_keypoint_score,
                                      track=track, search=search, person=None if person is None else list(person))
        return Detections(k, c, r)

    def extra_repr(self) -> str:
        return f"variant={self.variant!r}, input_size={self.input_size}"
