# SPDX-License-Identifier: BSD-3-Clause
"""`cmake --install <build> --prefix <tmp>`, then the installed CLI and Python package run from that
prefix with nothing set but the PYTHONPATH docs/install.md names (issue 32): no LD_LIBRARY_PATH, no
build or source tree on any path. The CLI writes the synthetic model, Python poses it.

    install_prefix.py BUILD_DIR WORK_DIR PYTHON_REL DEFAULT_PREFIX

PYTHON_REL is SMPLCAP_INSTALL_PYTHONDIR (relative to the prefix); under DEFAULT_PREFIX (the build's
CMAKE_INSTALL_PREFIX) it must be on this python's own sys.path when that prefix is /usr/local or /usr."""
import os
import pathlib
import shutil
import subprocess
import sys

build, work, rel, default_prefix = sys.argv[1:5]
work = pathlib.Path(work)
shutil.rmtree(work, ignore_errors=True)
prefix = work / "prefix"
subprocess.run(["cmake", "--install", build, "--prefix", str(prefix)], check=True, stdout=subprocess.DEVNULL)

# The default prefix's package folder is where Debian's python3 looks without any PYTHONPATH.
if default_prefix in ("/usr/local", "/usr"):
    assert os.path.join(default_prefix, rel) in sys.path, (os.path.join(default_prefix, rel), sys.path)

# The installed binaries find libsmplcap through $ORIGIN, never through the build tree.
if shutil.which("readelf"):
    for f in [prefix / "bin" / "smplcap", *(prefix / rel / "smplcap").glob("_smplcap*.so")]:
        d = subprocess.run(["readelf", "-d", str(f)], check=True, capture_output=True, text=True).stdout
        paths = [line for line in d.splitlines() if "RUNPATH" in line or "RPATH" in line]
        assert paths and all("$ORIGIN" in p and str(pathlib.Path(build).resolve()) not in p for p in paths), (f, paths)

env = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/"), "OMP_NUM_THREADS": "1",
       "PYTHONPATH": str(prefix / rel)}
cli = prefix / "bin" / "smplcap"
r = subprocess.run([str(cli), "--version"], env=env, cwd="/", capture_output=True, text=True)
assert r.returncode == 0, r.stderr
version = r.stdout.strip()
model = work / "m.h5"
r = subprocess.run([str(cli), "-q", "make-synthetic-model", str(model)], env=env, cwd="/", capture_output=True, text=True)
assert r.returncode == 0 and model.is_file(), r.stderr
code = ("import pathlib, sys, torch, smplcap; p = pathlib.Path(smplcap.__file__).resolve(); "
        "print(p); print(smplcap.version()); "
        "b = smplcap.SMPL(sys.argv[1]); print(tuple(b(body_pose=torch.zeros(1, 69)).vertices.shape))")
r = subprocess.run(["/usr/bin/python3", "-c", code, str(model)], env=env, cwd="/", capture_output=True, text=True)
assert r.returncode == 0, r.stderr[-4000:]
path, py_version, shape = r.stdout.split("\n")[:3]
assert pathlib.Path(path).is_relative_to(prefix.resolve()), (path, prefix)
assert py_version == version, (py_version, version)
assert shape == "(1, 6890, 3)", shape
shutil.rmtree(work)
print("install prefix ok:", version, "CLI and import smplcap from", prefix / rel)
