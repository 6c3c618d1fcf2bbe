# SPDX-License-Identifier: BSD-3-Clause
import os
import pathlib

import pytest


@pytest.fixture(scope="session")
def synthetic_model_path(tmp_path_factory):
    """The synthetic SMPL-format model written once per test session (.h5)."""
    import smplcap
    d = tmp_path_factory.mktemp("model")
    return smplcap.make_synthetic_model(str(d / "synthetic.h5"))


@pytest.fixture(scope="session")
def shared_data():
    """Path of ../shared/data (the real sample files)."""
    p = os.environ.get("SMPLCAP_SHARED_DATA",
                       str(pathlib.Path(__file__).resolve().parents[3] / "shared" / "data"))
    return pathlib.Path(p)
