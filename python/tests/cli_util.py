# SPDX-License-Identifier: BSD-3-Clause
"""The `smplcap` CLI for the tests that run it: SMPLCAP_BIN (set by ctest) or build/bin beside the
package; a test skips, naming the path, when the CLI is not built."""
import os
import pathlib
import subprocess

import pytest

import smplcap


def cli():
    d = os.environ.get("SMPLCAP_BIN")
    default = pathlib.Path(smplcap.__file__).resolve().parents[2] / "bin" / "smplcap"
    p = pathlib.Path(d) / "smplcap" if d else default
    if not p.exists():
        p = default
    if not p.exists():
        pytest.skip(f"smplcap CLI not built ({p})")
    return str(p)


def run(*args):
    # Threads: the CLI's default (OMP_NUM_THREADS, which ctest sets to 1: one core per test).
    r = subprocess.run([cli(), *map(str, args)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"smplcap {' '.join(map(str, args))} failed:\n{r.stdout}\n{r.stderr}"
    return r
