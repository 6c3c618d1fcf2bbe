#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The io, body and data unit tests (tests/{io,body,data}/*_test.cpp) built with
# AddressSanitizer + UndefinedBehaviorSanitizer against the sanitized library of fuzz/,
# and run; exit non-zero on a failing test or any sanitizer report (every report aborts).
#
#   tools/sanitize.sh [GTEST_FILTER]
#
# Environment: SMPLCAP_FUZZ_BUILD_DIR (default build-fuzz/, shared with tools/fuzz.sh),
# SMPLCAP_FUZZ_JOBS (ninja -j, default 2), SMPLCAP_SAN_SHARDS (test processes at a time, default 2).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${SMPLCAP_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
JOBS=${SMPLCAP_FUZZ_JOBS:-2}
t0=$(date +%s)
SMPLCAP_FUZZ_BUILD_DIR=$BUILD SMPLCAP_FUZZ_JOBS=$JOBS "$ROOT/tools/fuzz_build.sh" test_san
t1=$(date +%s)
echo "sanitize: build $((t1 - t0)) s"
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/fuzz/lsan.supp:print_suppressions=0}
log=$BUILD/logs/test_san.log
mkdir -p "$(dirname "$log")"
# SMPLCAP_SAN_SHARDS processes (GoogleTest's sharding; default: the cores, at most 2), one core
# each; their logs are joined into $log, shard by shard.
# (`nproc` without OMP_NUM_THREADS, which coreutils' nproc obeys and which is 1 here.)
cores=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)
shards=${SMPLCAP_SAN_SHARDS:-$(( cores < 2 ? 1 : 2 ))}
set +e
pids=()
for ((i = 0; i < shards; i++)); do
  GTEST_TOTAL_SHARDS=$shards GTEST_SHARD_INDEX=$i "$BUILD/test_san" --gtest_filter="${1:-*}" >"$log.$i" 2>&1 &
  pids+=($!)
done
rc=0
for p in "${pids[@]}"; do wait "$p" || rc=1; done
for ((i = 0; i < shards; i++)); do cat "$log.$i"; rm -f "$log.$i"; done >"$log"
grep -E '^\[ *(PASSED|FAILED|SKIPPED) *\]|^\[==========\]|ERROR: |runtime error:|SUMMARY: ' "$log"
set -e
t2=$(date +%s)
if grep -qE 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$log"; then
  echo "sanitize: sanitizer report (see $log)" >&2
  rc=1
fi
echo "sanitize: tests $((t2 - t1)) s, exit $rc (log: $log)"
exit $rc
