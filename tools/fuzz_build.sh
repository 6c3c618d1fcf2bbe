#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Configures (once) and builds the sanitized project of fuzz/ (clang; ASan + UBSan + libFuzzer):
#
#   tools/fuzz_build.sh [TARGET...]     default: test_san fuzz_targets fuzz_make_seeds
#
# tools/sanitize.sh and tools/fuzz.sh build what they run through it.
# Environment: SMPLCAP_FUZZ_BUILD_DIR (default build-fuzz/), SMPLCAP_FUZZ_JOBS (ninja -j, default 2).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${SMPLCAP_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
JOBS=${SMPLCAP_FUZZ_JOBS:-2}
if [[ ! -f $BUILD/build.ninja ]]; then
  CC=${CC:-clang} CXX=${CXX:-clang++} cmake -G Ninja -S "$ROOT/fuzz" -B "$BUILD" -DCMAKE_BUILD_TYPE=Debug >/dev/null
fi
[[ $# -gt 0 ]] || set -- test_san fuzz_targets fuzz_make_seeds
ninja -C "$BUILD" -j "$JOBS" "$@"
