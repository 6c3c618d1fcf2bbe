# SPDX-License-Identifier: BSD-3-Clause
"""smplcap: markerless motion capture from RGB video (SMPL pose and shape), on a libtorch core.

    import smplcap
    smplcap.make_synthetic_model("synthetic.h5")   # or bring your own SMPL .pkl/.npz
    body = smplcap.SMPL("synthetic.h5")
    out = body(betas=torch.zeros(1, 10), body_pose=torch.zeros(1, 69))
"""
import torch as _torch  # noqa: F401  (registers torch's tensor type casters before the extension loads)

from . import _smplcap
from ._smplcap import (  # noqa: F401
    Error, IoError, FormatError, ConfigError, LogLevel,
    version, set_num_threads, num_threads, set_log_level, set_log_sink,
    set_caching_allocator, caching_allocator_enabled, caching_allocator_stats, empty_cache,
    SMPL, SMPLOutput, convert_model, make_synthetic_model, smpl_joint_names, keypoint_names, smpl_parents,
    geometry, camera, lbs, io,
)
from ._smplcap import (  # noqa: F401  (networks and losses, issue 3)
    Hmr, Discriminator, losses,
    theta_cam, theta_pose, theta_global_orient, theta_body_pose, theta_betas, make_theta, rot6d_to_rotmat,
    load_mean_theta, read_state_dict, save_state_dict, load_checkpoint_into, THETA_DIM, CHECKPOINT_VERSION,
)
from ._smplcap import render  # noqa: F401,E402  (rasteriser, overlays, image files)
from . import data  # noqa: F401,E402  (dataset readers, preprocessing, mixed loader; issue 4)
from . import video  # noqa: F401,E402  (video refinement, OpenPose input, capture results; issue 9)
from .video import refine_video, VideoRefiner  # noqa: F401,E402

__version__ = version()

import atexit as _atexit

# A Python log sink must not outlive the interpreter.
_atexit.register(set_log_sink, None)

# libtorch here defaults to one thread; use every core unless the user says otherwise.
set_num_threads(0)
