# SPDX-License-Identifier: BSD-3-Clause
"""The extension's type stubs: current with the bindings, typed with torch.Tensor, usable by mypy."""
import os
import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
STUBS = REPO / "python" / "smplcap" / "_smplcap"

USAGE = '''
import torch
import smplcap
from smplcap import _smplcap as C

t: torch.Tensor = C.theta_cam(torch.zeros(1, 85))
a: torch.Tensor = C.io.read_image("x.png")
body = C.SMPL("model.h5", 10, "torch.float32", "cpu")
out = body.forward(None, None, None, None, None, True, True)
v: torch.Tensor = out.vertices
h = C.Hmr(18, None, None, 128, 3, True)
z: torch.Tensor = h.encode(torch.zeros(1, 3, 128, 128))
n: int = h.input_size
'''


def _env():
    env = dict(os.environ)
    env.setdefault("PYTHONPATH", "")
    return env


def test_no_untyped_tensor_functions():
    # The signatures name torch.Tensor, not libtorch's at::Tensor (which stubgen cannot parse).
    text = "".join(p.read_text() for p in STUBS.glob("*.pyi"))
    assert "at::" not in text
    assert "torch.Tensor" in text
    untyped = [line.strip() for line in text.splitlines() if "(*args, **kwargs) -> Any" in line]
    # Left open by stubgen (63 before the rewrite): constructors and methods taking py::kwargs, static
    # methods, and signatures with keyword-only arguments it cannot parse. Tensor functions are typed.
    assert len(untyped) <= 12, "untyped stubs:\n" + "\n".join(untyped)


def test_stubs_are_current(tmp_path):
    pytest.importorskip("mypy.stubgen", reason="python3-mypy (./dev.sh deps installs it)")
    r = subprocess.run([sys.executable, str(REPO / "python" / "make_stubs.py"), "--out", str(tmp_path)],
                       capture_output=True, text=True, env=_env(), timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    fresh = {p.name: p.read_text() for p in tmp_path.glob("*.pyi")}
    committed = {p.name: p.read_text() for p in STUBS.glob("*.pyi")}
    assert sorted(fresh) == sorted(committed)
    stale = [n for n in fresh if fresh[n] != committed[n]]
    assert not stale, (f"stubs out of date: {stale}; run PYTHONPATH=build/python /usr/bin/python3 "
                       f"python/make_stubs.py and commit the result")


def test_mypy_accepts_a_usage_file(tmp_path):
    pytest.importorskip("mypy.api", reason="python3-mypy (./dev.sh deps installs it)")
    from mypy import api
    f = tmp_path / "usage.py"
    f.write_text(USAGE)
    bad = tmp_path / "bad.py"
    bad.write_text(USAGE + "\nwrong: str = h.input_size\nC.theta_cam(torch.zeros(1, 85), 3)\n")
    import smplcap
    os.environ["MYPYPATH"] = str(pathlib.Path(smplcap.__file__).resolve().parents[1])
    args = ["--no-incremental", "--cache-dir", str(tmp_path / "cache"), "--follow-imports=silent"]
    # One run for both files (most of its time is reading torch's own annotations): the usage file
    # passes, and it is the stubs that decide, since the same text with a wrong annotation and a
    # wrong argument count appended fails on exactly those two lines.
    out, err, rc = api.run(args + [str(f), str(bad)])
    errors = [line for line in out.splitlines() if ": error:" in line]
    assert rc == 1, out + err
    assert not [e for e in errors if not e.startswith(str(bad))], out + err
    n = USAGE.count("\n") + 1
    assert sorted(int(e.split(":")[1]) for e in errors) == [n + 1, n + 2], out + err
    assert "incompatible types" in out.lower() and "too many arguments" in out.lower(), out + err
