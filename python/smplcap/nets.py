# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.nets: the generator, the discriminators, Θ and checkpoints, as C++ ``smplcap::nets``
(docs/python.md "One name each"). The top-level names (``smplcap.Hmr``, ``smplcap.load_checkpoint``,
...) are the same objects, kept as the short form.

    hmr = smplcap.nets.Hmr(depth=50)
    info = smplcap.nets.load_checkpoint("generator.pt", hmr)
"""
from ._modules import (  # noqa: F401
    Hmr, Discriminator, Prediction, CropResult, CheckpointInfo, save_checkpoint, load_checkpoint,
)
from ._smplcap import (  # noqa: F401
    theta_cam, theta_pose, theta_global_orient, theta_body_pose, theta_betas, make_theta,
    load_mean_theta, read_state_dict, save_state_dict, write_prediction, THETA_DIM, CHECKPOINT_VERSION,
)

__all__ = ["Hmr", "Discriminator", "Prediction", "CropResult", "CheckpointInfo", "save_checkpoint", "load_checkpoint",
           "theta_cam", "theta_pose", "theta_global_orient", "theta_body_pose", "theta_betas", "make_theta",
           "load_mean_theta", "read_state_dict", "save_state_dict", "write_prediction", "THETA_DIM",
           "CHECKPOINT_VERSION"]
