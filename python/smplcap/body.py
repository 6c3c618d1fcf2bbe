# SPDX-License-Identifier: BSD-3-Clause
"""smplcap.body: the body model and the joint table, as C++ ``smplcap::body`` (docs/python.md
"One name each"). The top-level names (``smplcap.SMPL``, ``smplcap.smpl_joint_names``, ...) are
the same objects, kept as the short form.

    body = smplcap.body.SMPL("model.npz")
    smplcap.body.joint_map("body25")          # the joint table (body/joint_sets.h)
"""
from ._modules import SMPL  # noqa: F401
from ._smplcap import (  # noqa: F401
    SMPLOutput, convert_model, make_synthetic_model, smpl_joint_names, keypoint_names, smpl_parents,
    bvh_local_transforms, bvh_global_transforms, bvh_global_positions, bvh_end_site_positions,
)
from ._smplcap.data import flip_permutation, joint_map, joint_map_names, map_joints, unmap_joints  # noqa: F401

__all__ = ["SMPL", "SMPLOutput", "convert_model", "make_synthetic_model", "smpl_joint_names", "keypoint_names",
           "smpl_parents", "bvh_local_transforms", "bvh_global_transforms", "bvh_global_positions",
           "bvh_end_site_positions", "flip_permutation", "joint_map", "joint_map_names", "map_joints", "unmap_joints"]
