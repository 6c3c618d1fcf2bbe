#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# One run comparing CPU allocators on the networks (through Python, batch 16 inference) and the body
# model (C++ bench_body): glibc malloc, smplcap's caching allocator, Debian's jemalloc
# (libjemalloc2) and tcmalloc (libgoogle-perftools4), the last two through LD_PRELOAD as PyTorch's
# CPU performance guides do it. Results: docs/benchmarks.md.
#   bench/bench_allocators.sh [build-dir] [seconds]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
S=${2:-4}
LIB=/usr/lib/x86_64-linux-gnu
JE=$LIB/libjemalloc.so.2
TC=$LIB/libtcmalloc_minimal.so.4
for f in "$JE" "$TC"; do [ -e "$f" ] || { echo "missing $f (apt-get install libjemalloc2 libgoogle-perftools4)" >&2; exit 1; }; done
nets() {  # $1 = LD_PRELOAD value, rest = extra args
  local pre=$1; shift
  env LD_PRELOAD="$pre" SMPLCAP_CACHING_ALLOCATOR=0 PYTHONPATH="$B/python:bench" \
    /usr/bin/python3 bench/bench_nets_python.py --batches 16 --no-train --seconds "$S" "$@" |
    /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); print("  nets b16 %.2f img/s" % d["infer_b16_img_s"])'
}
body() {  # $1 = LD_PRELOAD value, $2 = benchmark filter
  env LD_PRELOAD="$1" SMPLCAP_CACHING_ALLOCATOR=0 "$B/bin/bench_body" --benchmark_filter="$2" \
    --benchmark_min_time=1 2>/dev/null | grep -E '^BM_' | sed 's/^/  /'
}
echo "== glibc malloc";       nets "";    body "" 'BM_FullForward(Backward)?/(64|1024)/'
echo "== caching allocator";  nets "" --caching-allocator; body "" 'BM_FullForward(Backward)?_Caching/(64|1024)/'
echo "== jemalloc ($JE)";     nets "$JE"; body "$JE" 'BM_FullForward(Backward)?/(64|1024)/'
echo "== tcmalloc ($TC)";     nets "$TC"; body "$TC" 'BM_FullForward(Backward)?/(64|1024)/'
