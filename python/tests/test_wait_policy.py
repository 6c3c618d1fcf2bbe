# SPDX-License-Identifier: BSD-3-Clause
"""Idle OpenMP threads wait passively by default (issue 32, docs/install.md "Threads"): the CLI and
`import smplcap` set OMP_WAIT_POLICY=passive when it is unset, before libgomp reads it. What libgomp
took is read back from its own report (OMP_DISPLAY_ENV=verbose prints GOMP_SPINCOUNT: 0 passive,
300000 its spinning default, 3e10 active), not from the variable."""
import os
import re
import subprocess
import sys

import smplcap
from cli_util import cli


def _spin_counts(cmd, **env):
    e = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "OMP_NUM_THREADS")}
    e.update(OMP_DISPLAY_ENV="verbose", **env)
    r = subprocess.run(cmd, env=e, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return [int(v) for v in re.findall(r"GOMP_SPINCOUNT = '(\d+)'", r.stderr)], r.stdout


def test_cli_waits_passively_unless_told():
    counts, out = _spin_counts([cli(), "--version"])
    assert counts and counts[-1] == 0, counts  # the run that did the work: passive
    assert out.strip() == smplcap.version()
    counts, _ = _spin_counts([cli(), "--version"], OMP_WAIT_POLICY="active")
    assert len(counts) == 1 and counts[0] > 0, counts  # the user's choice stands (and no second start)
    counts, _ = _spin_counts([cli(), "--version"], OMP_NUM_THREADS="1")
    assert len(counts) == 1, counts  # one thread: nothing to spin, no second start


def test_import_waits_passively_unless_torch_came_first():
    pkg = os.path.dirname(os.path.dirname(smplcap.__file__))
    env = {"PYTHONPATH": pkg}
    code = "import os, smplcap; print(os.environ.get('OMP_WAIT_POLICY'))"
    counts, out = _spin_counts([sys.executable, "-c", code], **env)
    assert counts == [0] and out.strip() == "passive", (counts, out)
    # torch imported first: libgomp has read the environment already, so the import leaves it alone.
    code = "import os, torch, smplcap; print(os.environ.get('OMP_WAIT_POLICY'))"
    counts, out = _spin_counts([sys.executable, "-c", code], **env)
    assert len(counts) == 1 and counts[0] > 0 and out.strip() == "None", (counts, out)
