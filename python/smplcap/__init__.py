# SPDX-License-Identifier: BSD-3-Clause
"""smplcap: markerless motion capture from RGB video (SMPL pose and shape), on a libtorch core.

    import smplcap
    smplcap.make_synthetic_model("synthetic.h5")   # or bring your own SMPL .pkl/.npz
    body = smplcap.SMPL("synthetic.h5")            # a torch.nn.Module (str or pathlib.Path)
    out = body(betas=torch.zeros(1, 10), body_pose=torch.zeros(1, 69))

Import has one documented side effect (docs/python.md): when torch still runs on its single-thread
default (Debian's libtorch starts with 1) and OMP_NUM_THREADS is unset, the intra-op thread count
is raised to all cores. Set OMP_NUM_THREADS or call torch.set_num_threads() before the import to
keep your own. Imported before torch with OMP_WAIT_POLICY unset, it sets OMP_WAIT_POLICY=passive
(idle OpenMP threads sleep instead of spinning; docs/install.md).
"""
import os as _os
import sys as _sys

# OpenMP's idle threads spin by default, and on a machine busy with other work they take the cores
# the working threads need (docs/install.md "Threads"). libgomp reads OMP_WAIT_POLICY once, when
# torch loads it, so "passive" is set here when nobody chose one and torch is not imported yet.
if "OMP_WAIT_POLICY" not in _os.environ and "torch" not in _sys.modules:
    _os.environ["OMP_WAIT_POLICY"] = "passive"

import torch as _torch  # noqa: E402  (registers torch's tensor type casters before the extension loads)

from . import _smplcap
from . import _pathlike as _pathlike

if not _os.environ.get("_SMPLCAP_STUBGEN"):  # (python/make_stubs.py reads the unwrapped signatures)
    _pathlike.accept_pathlike(_smplcap)  # every path argument takes str or os.PathLike

from ._smplcap import (  # noqa: E402
    Error, IoError, FormatError, ConfigError, LogLevel,
    version, set_num_threads, num_threads, default_num_threads, set_log_level, set_log_sink,
    set_caching_allocator, caching_allocator_enabled, caching_allocator_stats, empty_cache, allocator_decision,
    SMPLOutput, convert_model, make_synthetic_model, smpl_joint_names, keypoint_names, smpl_parents,
    bvh_local_transforms, bvh_global_transforms, bvh_global_positions, bvh_end_site_positions,
    geometry, camera, lbs, io,
)
from ._smplcap import (  # noqa: E402  (networks and losses)
    losses,
    theta_cam, theta_pose, theta_global_orient, theta_body_pose, theta_betas, make_theta,
    load_mean_theta, read_state_dict, save_state_dict, write_prediction, THETA_DIM, CHECKPOINT_VERSION,
)
rot6d_to_rotmat = geometry.rot6d_to_rotmat  # noqa: E305  (geometry/rotation.h; top-level as before)
from ._modules import (  # noqa: E402  (torch.nn.Module faces, so they nest, move and train as PyTorch modules)
    Hmr, Discriminator, SMPL, Prediction, CropResult, CheckpointInfo,
    save_checkpoint, load_checkpoint,
)
from . import body, nets  # noqa: E402  (C++ smplcap::body and smplcap::nets; the names above are their short form)
from ._smplcap import render  # noqa: E402  (rasteriser, overlays, image files)
from ._smplcap import eval  # noqa: E402  (MPJPE, PA-MPJPE, PCK, acceleration error)
from . import keypoints  # noqa: E402  (MoveNet 2D keypoints)
from . import data  # noqa: E402  (dataset readers, preprocessing, mixed loader)
from ._smplcap import mocap  # noqa: E402  (motion outputs: BVH export, fusion, comparison, overlays)
from . import bvh  # noqa: E402
from ._mocap import fuse, compare, write_motion_outputs, write_capture_folder, export, view  # noqa: E402
from . import video  # noqa: E402  (video refinement, OpenPose input, capture results)
from .video import refine_video, VideoRefiner  # noqa: E402
from .training import train, evaluate, resolve_config  # noqa: E402  (the C++ trainer)
from ._smplcap import demo  # noqa: E402  (the demo and the paper's experiments)

__version__ = version()

__all__ = [
    "Error", "IoError", "FormatError", "ConfigError", "LogLevel",
    "version", "set_num_threads", "num_threads", "default_num_threads", "set_log_level", "set_log_sink",
    "set_caching_allocator", "caching_allocator_enabled", "caching_allocator_stats", "empty_cache",
    "allocator_decision",
    "SMPL", "SMPLOutput", "convert_model", "make_synthetic_model", "smpl_joint_names", "keypoint_names",
    "smpl_parents", "body", "nets", "geometry", "camera", "lbs", "io", "losses", "render", "eval", "keypoints", "data", "mocap", "bvh", "fuse", "compare", "write_motion_outputs", "write_capture_folder", "export", "view", "video", "refine_video", "VideoRefiner", "train", "evaluate", "resolve_config", "demo",
    "Hmr", "Discriminator", "Prediction", "CropResult", "CheckpointInfo",
    "save_checkpoint", "load_checkpoint",
    "theta_cam", "theta_pose", "theta_global_orient", "theta_body_pose", "theta_betas", "make_theta",
    "rot6d_to_rotmat", "load_mean_theta", "read_state_dict", "save_state_dict", "write_prediction", "THETA_DIM",
    "CHECKPOINT_VERSION", "__version__",
]

import atexit as _atexit  # noqa: E402

# A Python log sink must not outlive the interpreter.
_atexit.register(set_log_sink, None)


def _default_threads() -> None:
    # Only when nobody chose: torch still on its single-thread default and OMP_NUM_THREADS unset.
    if "OMP_NUM_THREADS" not in _os.environ and _torch.get_num_threads() == 1 and (_os.cpu_count() or 1) > 1:
        set_num_threads(0)


_default_threads()
