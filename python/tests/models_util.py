# SPDX-License-Identifier: BSD-3-Clause
"""The MoveNet files for the tests that need them: the path, or a skip naming the fetch command, or a
failure where SMPLCAP_REQUIRE_MODELS asks for the models (.ci/run sets it to "all")."""
import os

import pytest

import smplcap


def require_movenet(variant="lightning"):
    """Path of movenet-<variant>.json (skip/fail as the module docstring says)."""
    path = smplcap.keypoints.movenet_model_path(variant)
    if not os.path.exists(path):
        msg = f"MoveNet {variant} model not found ({path}); fetch it with ./dev.sh deps (or tools/fetch_models.sh)"
        if os.environ.get("SMPLCAP_REQUIRE_MODELS") in ("1", "all"):
            pytest.fail(msg)
        pytest.skip(msg)
    return path
