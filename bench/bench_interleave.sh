#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# bench_interleave.py once with each OpenBLAS build Debian offers (libopenblas0-pthread, the
# default, and libopenblas0-openmp, which shares libtorch's OpenMP pool), in one session.
#   bench/bench_interleave.sh [build-dir] [extra bench_interleave.py arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
shift || true
LIB=/usr/lib/x86_64-linux-gnu
for v in openblas-pthread openblas-openmp; do
  [ -e "$LIB/$v/libopenblas.so.0" ] || { echo "missing $LIB/$v (apt-get install lib${v/openblas-/openblas0-})" >&2; exit 1; }
  env LD_LIBRARY_PATH="$LIB/$v${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" PYTHONPATH="$B/python" \
    /usr/bin/python3 bench/bench_interleave.py "$@"
done
