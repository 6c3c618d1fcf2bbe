# SPDX-License-Identifier: BSD-3-Clause
"""SMPL motion as BVH files (docs/outputs.md)::

    import smplcap
    body = smplcap.SMPL("SMPL_NEUTRAL.pkl")
    smplcap.bvh.write("walk.bvh", body=body, betas=betas, poses=poses, transl=transl, fps=30)  # [1|T,10], [T,72], [T,3] m
    smplcap.bvh.write("capture.bvh", "result.h5")          # a capture result: root motion over the floor
    m = smplcap.bvh.read("walk.bvh")
    m.names, m.parents, m.offsets, m.positions.shape, m.frame_time   # positions [T, J, 3] in file units

The skeleton is SMPL's 24 joints (names as ``smplcap.smpl_joint_names()``), OFFSETs from the shaped
rest joints, the root's position channels the posed pelvis, every joint's local rotation as Euler
angles in ``order`` (unwrapped across frames), in ``unit`` ("cm" or "m").
"""
import os as _os

import numpy as _np

from . import _smplcap as _body  # body/bvh_kinematics.h is bound at the top level, with the body model
from ._smplcap import io as _io
from ._smplcap import mocap as _C


class BvhMotion:
    """A BVH file read back: ``names`` [J], ``parents`` (J,) (-1 = root), ``offsets`` (J, 3),
    ``positions`` (T, J, 3) world joint positions in file units, ``frame_time`` (s), ``channels``,
    ``motion`` (T, C) raw channel values, ``end_sites`` (E, 3) world positions per frame (T, E, 3)."""

    def __init__(self, d):
        self.names = list(d["names"])
        self.parents = _np.asarray(d["parents"])
        self.offsets = _np.asarray(d["offsets"])
        self.channels = d["channels"]
        self.motion = _np.asarray(d["motion"])
        self.frame_time = float(d["frame_time"])
        self.num_frames = int(d["num_frames"])
        self.source = d["source"]
        self.positions = _np.asarray(_body.bvh_global_positions(d))
        self.end_sites = _np.asarray(_body.bvh_end_site_positions(d))
        self._dict = d

    @property
    def fps(self):
        return 1.0 / self.frame_time if self.frame_time > 0 else float("nan")

    def __repr__(self):
        return "BvhMotion(%d joints, %d frames, frame_time=%g, source=%r)" % (
            len(self.names), self.num_frames, self.frame_time, self.source)


def read(path):
    """Reads a BVH file (io's reader) and its forward kinematics into a :class:`BvhMotion`."""
    return BvhMotion(_io.read_bvh(str(path)))


def write(path, result=None, *, body=None, betas=None, poses=None, transl=None, fps=30.0, order="ZXY", unit="cm",
          precision=6, focal=0.0, up="body"):
    """Writes a BVH file atomically.

    Either ``result`` (a path to RESULT.h5, a ``smplcap.io.CaptureResult``, or a dict of its fields:
    theta or poses, betas, cameras, ...; ``body`` optional: an SMPL or a model path, default the one the
    result names) with the root motion recovered from the weak-perspective camera (``focal`` px,
    0 = max(image width, height); ``up`` "body" estimates the vertical from the standing subject,
    "camera" takes the camera as level); or SMPL motion given directly: ``body`` (SMPL), ``betas`` [1|T, 10],
    ``poses`` [T, 72], ``transl`` [T, 3] (metres, optional), ``fps``. Tensors or numpy arrays.
    """
    if not isinstance(path, (str, _os.PathLike)):
        hint = " (did you swap the arguments? bvh.write(path, result))" if isinstance(result, (str, _os.PathLike)) else ""
        raise TypeError(f"smplcap.bvh.write: the first argument is the .bvh file to write, got a "
                        f"{type(path).__name__}{hint}")
    path = _os.fspath(path)
    if isinstance(result, (str, _os.PathLike)) and _os.fspath(result).lower().endswith(".bvh"):
        raise TypeError(f"smplcap.bvh.write: result is the capture result to export (result.h5 or a "
                        f"smplcap.io.CaptureResult), got the BVH path {_os.fspath(result)!r}; the file to write comes first: "
                        f"bvh.write('motion.bvh', result)")
    if result is not None:
        if poses is not None or betas is not None or transl is not None:
            raise TypeError("smplcap.bvh.write: give either a capture result or body/betas/poses/transl, not both")
        _C.write_result_bvh(path, str(result) if hasattr(result, "__fspath__") else result, body, order, unit, focal,
                            precision, str(up))
        return path
    if body is None or poses is None or betas is None:
        raise TypeError("smplcap.bvh.write: needs body=, betas= and poses= (or a capture result)")
    _C.write_smpl_bvh(path, body, betas, poses, transl, float(fps), order, unit, int(precision))
    return path
