# SPDX-License-Identifier: BSD-3-Clause
"""Builds the extension with CMake for `pip install .` (configuration in pyproject.toml).

The CMake build directory is $SMPLCAP_BUILD_DIR or `build/` in the source tree, configured exactly
as `./dev.sh build` configures it, so a developer's build is reused. Only the `_smplcap` target (and
libsmplcap) is built. A $SMPLCAP_BUILD_DIR already configured for another checkout of the same
version (a clean copy packaged from a developer build, python/tests/test_pip_install.py) is built
as it is configured, from that checkout's sources: it is not configured again for this one.
"""
import os
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


def _version(root=ROOT):
    with open(os.path.join(root, "CMakeLists.txt"), encoding="utf-8") as f:
        return re.search(r"project\(smplcap VERSION ([0-9.]+)", f.read()).group(1)


def _configured_source(build_dir):
    """The source tree a configured CMake build folder belongs to, or None if it is not configured."""
    try:
        with open(os.path.join(build_dir, "CMakeCache.txt"), encoding="utf-8") as f:
            for line in f:
                if line.startswith("CMAKE_HOME_DIRECTORY:INTERNAL="):
                    return line.split("=", 1)[1].strip()
    except FileNotFoundError:
        return None
    return None


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = os.environ.get("SMPLCAP_BUILD_DIR") or os.path.join(ROOT, "build")
        jobs = os.environ.get("JOBS") or str(os.cpu_count() or 1)
        env = dict(os.environ)
        # As dev.sh: lets ccache (-DSMPLCAP_USE_CCACHE=ON) reuse objects built with precompiled headers.
        env.setdefault("CCACHE_SLOPPINESS", "pch_defines,time_macros,include_file_mtime,include_file_ctime")
        # The extension is built for Debian's /usr/bin/python3 and its python3-torch
        # (python/CMakeLists.txt); a venv made from it with --system-site-packages runs the same.
        if not os.path.realpath(sys.executable).startswith("/usr/bin/python3"):
            print(f"smplcap: warning: building for /usr/bin/python3, not {sys.executable}", file=sys.stderr)
        other = _configured_source(build_dir)
        if other is not None and os.path.realpath(other) != os.path.realpath(ROOT):
            if _version(other) != _version():
                raise RuntimeError(f"SMPLCAP_BUILD_DIR {build_dir} is a build of {other}, version {_version(other)}, "
                                   f"not of this source tree's version {_version()}")
            print(f"smplcap: packaging the build in {build_dir} (configured for {other})", file=sys.stderr)
        else:
            cfg = ["cmake", "-S", ROOT, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release"]
            subprocess.run(cfg, check=True, env=env, stdout=subprocess.DEVNULL)
        subprocess.run(["cmake", "--build", build_dir, "-j", jobs, "--target", "_smplcap"], check=True, env=env)
        pkg = os.path.join(build_dir, "python", "smplcap")
        built = [f for f in os.listdir(pkg) if f.startswith("_smplcap") and f.endswith(".so")]
        if len(built) != 1:
            raise RuntimeError(f"expected one _smplcap*.so in {pkg}, found {built}")
        dest = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        shutil.copyfile(os.path.join(pkg, built[0]), dest)
        # libsmplcap beside the extension, found through its $ORIGIN RPATH (python/CMakeLists.txt).
        libdir = os.path.join(build_dir, "libsmplcap")
        sonames = [f for f in os.listdir(libdir) if re.fullmatch(r"libsmplcap\.so\.[0-9]+", f)]
        if len(sonames) != 1:
            raise RuntimeError(f"expected one libsmplcap.so.<major> in {libdir}, found {sonames}")
        shutil.copyfile(os.path.join(libdir, sonames[0]), os.path.join(os.path.dirname(dest), sonames[0]))


setup(version=_version(), ext_modules=[CMakeExtension("smplcap._smplcap")], cmdclass={"build_ext": CMakeBuild})
