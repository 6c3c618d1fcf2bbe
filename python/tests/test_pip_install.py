# SPDX-License-Identifier: BSD-3-Clause
"""`pip install --no-build-isolation .` from a clean copy of the tree into a fresh venv (made with
`--system-site-packages` from Debian's python3), then `import smplcap` from `/` (docs/install.md).

The copy is `git clone` of the repository when the working tree is clean, else the tracked and
untracked-but-not-ignored files as they are on disk (what a clone of the next commit would hold).
When the smplcap under test comes from a CMake build tree (ctest, PYTHONPATH=build/python), pip is
given that build (SMPLCAP_BUILD_DIR): setup.py packages it without configuring it for the copy, so
the test checks the packaging -- pyproject.toml, setup.py, the package files and stubs, libsmplcap
beside the extension, the RPATH, no source tree needed afterwards -- in seconds, and runs in CI.
Without a build tree it builds the extension in the copy from nothing (minutes on 2 cores), so it
then runs only with SMPLCAP_TEST_PIP_INSTALL=1."""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _git(*args, cwd=ROOT):
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout


@pytest.fixture
def work_dir():
    base = pathlib.Path(os.environ.get("SMPLCAP_PIP_TEST_DIR", ROOT / "build" / "pip-test"))
    if base.exists():
        shutil.rmtree(base)
    base.mkdir(parents=True)
    yield base
    shutil.rmtree(base, ignore_errors=True)


def _build_tree():
    """The CMake build folder the imported smplcap was built in (build/python/smplcap/...), or None."""
    import smplcap
    build = pathlib.Path(smplcap.__file__).resolve().parents[2]
    return build if (build / "CMakeCache.txt").is_file() else None


def test_pip_install_into_fresh_venv(work_dir):
    build = _build_tree()
    if build is None and os.environ.get("SMPLCAP_TEST_PIP_INSTALL") != "1":
        pytest.skip("smplcap is not imported from a CMake build tree, so this would build the extension again "
                    "in a fresh clone (minutes); set SMPLCAP_TEST_PIP_INSTALL=1")
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs git and a git checkout of smplcap")
    src = work_dir / "src"
    if _git("status", "--porcelain", "--untracked-files=normal").strip() == "":
        _git("clone", "-q", str(ROOT), str(src), cwd=work_dir)
    else:
        for rel in _git("ls-files", "-z", "--cached", "--others", "--exclude-standard").split("\0"):
            if rel and (ROOT / rel).is_file():
                (src / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(ROOT / rel, src / rel)
    assert not (src / "build").exists()
    venv = work_dir / "venv"
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(venv)], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.setdefault("JOBS", str(os.cpu_count() or 1))
    if build is not None:
        env["SMPLCAP_BUILD_DIR"] = str(build)
    r = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-index", "--no-build-isolation", str(src)],
                       env=env, capture_output=True, text=True, timeout=3000)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    assert build is None or not (src / "build" / "CMakeCache.txt").exists(), "the build tree was reused, not a new one made"
    shutil.rmtree(src)  # the installed package must not need the source or build tree
    code = ("import os, pathlib, torch, smplcap; p = pathlib.Path(smplcap.__file__).parent; "
            "print(p); print(smplcap.version()); "
            "print((p / 'py.typed').exists(), (p / '_smplcap' / '__init__.pyi').exists()); "
            "b = smplcap.SMPL(smplcap.make_synthetic_model(pathlib.Path(os.environ['TMPF']))); "
            "print(tuple(b(body_pose=torch.zeros(1, 69)).vertices.shape))")
    env["TMPF"] = str(work_dir / "m.h5")
    r = subprocess.run([str(venv / "bin" / "python"), "-c", code], cwd="/", env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-4000:]
    lines = r.stdout.split("\n")
    assert pathlib.Path(lines[0]).is_relative_to(venv), lines[0]
    assert lines[2] == "True True"
    assert lines[3].startswith("(1, ") and lines[3].endswith(", 3)")
