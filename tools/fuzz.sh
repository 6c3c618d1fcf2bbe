#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Builds the fuzz project (fuzz/, clang, ASan + UBSan + libFuzzer) and runs every io fuzz target
# for SECONDS (default 30) on a copy of its seed corpus; first it replays fuzz/regressions/<target>/.
# Prints per target: executions, coverage (cov: / ft:) and findings. Exit 1 on any crash, leak, UB
# report, timeout or out-of-memory (reproducers: $BUILD/findings/<target>/). docs/fuzzing.md.
#
#   tools/fuzz.sh [SECONDS] [TARGET...]     e.g. tools/fuzz.sh 600 pickle npz
#
# Environment: SMPLCAP_FUZZ_BUILD_DIR (default build-fuzz/), SMPLCAP_FUZZ_JOBS (ninja -j, default 2),
# SMPLCAP_FUZZ_RSS_MB (default 2048), SMPLCAP_FUZZ_STRICT=1 (third-party crashes fail the run too),
# SMPLCAP_FUZZ_SEED (libFuzzer's -seed; unset: a new seed each run; .ci/run sets 1),
# SMPLCAP_FUZZ_RUNS_FILE (a file of "<target> <executions>" lines: each target then runs that many
# executions, -runs, instead of SECONDS, with 3 x SECONDS as a cap; .ci/run sets fuzz/ci_runs.txt,
# so a slower or faster machine replays the same mutations, not as many as its time allows).
#
# A crash (an ASan report, an allocation above the RSS limit, or a timeout) whose faulting,
# allocating or (for a timeout) current frame is inside an uninstrumented system library that parses the file
# (libhdf5, libmatio, libzip, zlib) is reported as THIRD-PARTY, kept in findings/, and does not fail
# the run (smplcap cannot fix it; docs/fuzzing.md lists them); the target then goes on fuzzing for
# the rest of its time. So is an out-of-memory by RSS whose live heap (libFuzzer's list of the
# largest allocation sites) holds no smplcap frame. Any report in smplcap's own code, a leak, UB,
# timeout or OOM fails.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${SMPLCAP_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
JOBS=${SMPLCAP_FUZZ_JOBS:-2}
RSS=${SMPLCAP_FUZZ_RSS_MB:-2048}
SECS=${1:-30}
shift || true
[[ $SECS =~ ^[0-9]+$ ]] || { echo "usage: tools/fuzz.sh [SECONDS] [TARGET...]" >&2; exit 2; }

t0=$(date +%s)
SMPLCAP_FUZZ_BUILD_DIR=$BUILD SMPLCAP_FUZZ_JOBS=$JOBS "$ROOT/tools/fuzz_build.sh" fuzz_targets fuzz_make_seeds
t1=$(date +%s)
echo "fuzz: build $((t1 - t0)) s"

# One thread per process (libtorch's pools would only add noise), and every report is fatal.
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=0:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Symbolized stack traces (Debian's llvm-14 has the symbolizer under its own prefix).
if [[ -z ${ASAN_SYMBOLIZER_PATH:-} && -x /usr/lib/llvm-14/bin/llvm-symbolizer ]]; then
  export ASAN_SYMBOLIZER_PATH=/usr/lib/llvm-14/bin/llvm-symbolizer
fi
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/fuzz/lsan.supp:print_suppressions=0}

# Seed corpora: the library's writers (fuzz_make_seeds), numpy/scipy pickles of
# tests/io/make_pickles.py when /usr/bin/python3 has them, and sample files of tests/samples.
SEEDS=$BUILD/seeds
rm -rf "$SEEDS"
"$BUILD/fuzz_make_seeds" "$SEEDS" >/dev/null
mkdir -p "$SEEDS"/{pickle,model_pkl,npy,npz,hdf5,mat,openpose,bvh,tfjs_graph,coco,datasets,config,checkpoint}
if /usr/bin/python3 -c 'import numpy, scipy' 2>/dev/null; then
  py=$BUILD/seeds_py
  rm -rf "$py" && mkdir -p "$py"
  /usr/bin/python3 "$ROOT/tests/io/make_pickles.py" "$py" >/dev/null
  cp "$py"/*.pkl "$SEEDS/pickle/" && cp "$py"/*.pkl "$SEEDS/model_pkl/"
  cp "$py"/*.npy "$SEEDS/npy/" 2>/dev/null || true
  cp "$py"/*.npz "$SEEDS/npz/" 2>/dev/null || true
else
  echo "fuzz: /usr/bin/python3 without numpy/scipy: no numpy-written pickle seeds"
fi
S=$ROOT/tests/samples
cp "$S/h36m/test_h36m.npz" "$S/smpl_mean/smpl_mean_params.npz" "$SEEDS/npz/"
cp "$S/bvh/bvh_test2.bvh" "$SEEDS/bvh/"   # 47 kB; the larger two only slow every execution down
cp "$S/coco/test_coco.json" "$SEEDS/coco/"
cp "$ROOT"/configs/*.yaml "$SEEDS/config/"
# datasets.cpp: the first byte picks the reader (3 = SPIN .npz; mpii/valid.h5, 1.3 MB, would only
# slow every execution down).
{ printf '\x03'; cat "$S/h36m/test_h36m.npz"; } >"$SEEDS/datasets/sample_h36m_spin"

if [[ $# -gt 0 ]]; then
  targets=("$@")
else
  targets=()
  for f in "$ROOT"/fuzz/targets/*.cpp; do targets+=("$(basename "$f" .cpp)"); done
fi

# The first frame of the first stack trace in a log that is not the sanitizer, libFuzzer or libc:
# prints the library's name when that frame is in a third-party parser library, else nothing.
third_party_frame() {
  awk '/^    #[0-9]+ 0x/ {
         line = $0
         if (line ~ /(__asan|__sanitizer|__interceptor|__ubsan|fuzzer::|libc\.so|__libc_|sysdeps\/|in (malloc|calloc|realloc|free|memcpy|memmove|memset|strlen|posix_memalign) |in operator new|libstdc\+\+\.so)/) next
         if (match(line, /lib(hdf5[a-z_]*|matio|zip|z|sz|torch_cpu|c10|yaml-cpp)\.so[.0-9]*/)) print substr(line, RSTART, RLENGTH)
         exit
       }' "$1"
}

# For an out-of-memory by RSS (no single huge malloc): the owner of the live heap libFuzzer lists.
# Prints nothing when a listed allocation comes from smplcap's code (a finding), else the first
# third-party parser library among them, else "unattributed (no smplcap frame)".
rss_owner() {
  awk '/Live Heap Allocations/ {live = 1; next}
       live && /^SUMMARY/ {exit}
       live && /^    #[0-9]+ 0x/ {
         if ($0 ~ /smplcap::|\/libsmplcap\//) {ours = 1; exit}
         if (lib == "" && match($0, /lib(hdf5[a-z_]*|matio|zip|z|sz|yaml-cpp)\.so[.0-9]*/)) lib = substr($0, RSTART, RLENGTH)
       }
       END { if (!ours) print (lib != "" ? lib : "unattributed (no smplcap frame)") }' "$1"
}

declare -A dict=([pickle]=pickle [model_pkl]=pickle [npy]=npy [npz]=npy [bvh]=bvh [openpose]=openpose [tfjs_graph]=tfjs_graph)
declare -A budget=()
if [[ -n ${SMPLCAP_FUZZ_RUNS_FILE:-} ]]; then
  [[ -f $SMPLCAP_FUZZ_RUNS_FILE ]] || { echo "fuzz: SMPLCAP_FUZZ_RUNS_FILE: no file $SMPLCAP_FUZZ_RUNS_FILE" >&2; exit 2; }
  while read -r name n _; do
    [[ -z $name || $name == \#* ]] && continue
    [[ $n =~ ^[0-9]+$ ]] || { echo "fuzz: $SMPLCAP_FUZZ_RUNS_FILE: '$name' needs a number of executions, got '$n'" >&2; exit 2; }
    budget[$name]=$n
  done <"$SMPLCAP_FUZZ_RUNS_FILE"
fi
for t in "${targets[@]}"; do
  [[ -x $BUILD/fuzz_$t ]] || { echo "fuzz: no target fuzz_$t" >&2; exit 2; }
  if [[ -n ${SMPLCAP_FUZZ_RUNS_FILE:-} && -z ${budget[$t]:-} ]]; then
    echo "fuzz: $SMPLCAP_FUZZ_RUNS_FILE has no line for target $t" >&2
    exit 2
  fi
done
# One target: regressions, then the bounded run. Writes its summary line to $BUILD/logs/<t>/summary
# and returns 1 on a finding or a failing regression.
fuzz_one() {
  local t=$1 status=0
  exe=$BUILD/fuzz_$t
  logs=$BUILD/logs/$t findings=$BUILD/findings/$t corpus=$BUILD/corpus/$t
  rm -rf "$logs" "$findings" "$corpus"
  mkdir -p "$logs" "$findings" "$corpus"
  # 1. The regressions: every committed reproducer, run once each.
  reg=$ROOT/fuzz/regressions/$t
  nreg=0 regfail=0
  if [[ -d $reg ]] && compgen -G "$reg/*" >/dev/null; then
    mapfile -t files < <(find "$reg" -maxdepth 1 -type f ! -name '*.md' | sort)
    nreg=${#files[@]}
    rrc=0
    "$exe" -rss_limit_mb="$RSS" -timeout=10 "${files[@]}" >"$logs/regressions.log" 2>&1 &
    pid=$!
    wait $pid || rrc=$?
    rm -f /dev/shm/smplcap_fuzz_"$pid"[._]*
    if [[ $rrc -ne 0 ]]; then
      regfail=1
      echo "fuzz: $t: a regression reproducer fails again:" >&2
      tail -40 "$logs/regressions.log" >&2
    fi
  fi
  # 2. The bounded run, on a copy of the seeds (new inputs go to the copy, not to the seeds).
  cp -r "$SEEDS/$t/." "$corpus/"
  # A budget of executions (SMPLCAP_FUZZ_RUNS_FILE) is spent over the runs below; the time cap is
  # then 3 x SECS.
  local runs=${budget[$t]:-} secs=$SECS
  [[ -n $runs ]] && secs=$((3 * SECS))
  args=(-max_total_time="$secs" -rss_limit_mb="$RSS" -timeout=10 -print_final_stats=1
        -artifact_prefix="$findings/")
  [[ -n ${dict[$t]:-} ]] && args+=(-dict="$ROOT/fuzz/dict/${dict[$t]}.dict")
  # A fixed seed (CI sets one) replays the same mutations on every run, as far as the time reaches.
  [[ -n ${SMPLCAP_FUZZ_SEED:-} ]] && args+=(-seed="$SMPLCAP_FUZZ_SEED")
  # Runs until the time is spent; a third-party crash ends one run, and the next goes on from the
  # corpus so far (at most 8 runs).
  execs=0 cov='' ft='' result=ok third=() run=0 start=$(date +%s)
  while :; do
    run=$((run + 1))
    left=$((secs - ($(date +%s) - start)))
    [[ $left -lt 1 ]] && break
    runargs=("${args[@]/#-max_total_time=*/-max_total_time=$left}")
    if [[ -n $runs ]]; then
      [[ $((runs - execs)) -lt 1 ]] && break
      runargs+=(-runs=$((runs - execs)))
    fi
    rc=0
    log=$logs/run$run.log
    "$exe" "${runargs[@]}" "$corpus" >"$log" 2>&1 &
    pid=$!
    wait $pid || rc=$?
    rm -f /dev/shm/smplcap_fuzz_"$pid"[._]*   # the input file of a process that crashed (fuzz_util.h)
    n=$({ grep -ao 'stat::number_of_executed_units: [0-9]*' "$log" || true; } | tail -1 | awk '{print $2}')
    execs=$((execs + ${n:-0}))
    last=$({ grep -aE '^#[0-9]+.*cov:' "$log" || true; } | tail -1)
    [[ -n $last ]] && cov=$(sed -nE 's/.*cov: ([0-9]+).*/\1/p' <<<"$last") ft=$(sed -nE 's/.*ft: ([0-9]+).*/\1/p' <<<"$last")
    [[ $rc -eq 0 ]] && break
    lib=$(third_party_frame "$log")
    kind=$({ grep -aoE 'ERROR: AddressSanitizer: [A-Za-z-]+|ERROR: libFuzzer: (out-of-memory \((malloc|used)|timeout)' "$log" || true; } |
           head -1 | sed -E 's/ERROR: AddressSanitizer: //; s/ERROR: libFuzzer: out-of-memory \(malloc/out-of-memory in malloc/;
                             s/ERROR: libFuzzer: out-of-memory \(used/out-of-memory by RSS/; s/ERROR: libFuzzer: //')
    [[ $kind == "out-of-memory by RSS" ]] && lib=$(rss_owner "$log")
    if [[ -n $lib && -n $kind && -z ${SMPLCAP_FUZZ_STRICT:-} ]]; then
      third+=("$lib: $kind")
      echo "fuzz: $t: THIRD-PARTY crash in $lib (not failing; reproducer in $findings, log $log)" >&2
      [[ $run -ge 8 ]] && break
      continue
    fi
    result="FINDING (exit $rc): $(find "$findings" -type f -printf '%f ' )"
    grep -aE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY:|non-smplcap exception' \
      "$log" | head -5 | sed "s/^/fuzz: $t: /" >&2 || true
    status=1
    break
  done
  [[ ${#third[@]} -gt 0 && $result == ok ]] && result="ok; THIRD-PARTY: $(printf '%s; ' "${third[@]}")"
  [[ $regfail -ne 0 ]] && { result="REGRESSION FAILS; $result"; status=1; }
  line=$(printf '%-10s execs %-9s cov %-6s ft %-6s corpus %-5s regressions %-3s %s' "$t" "${execs:-?}" \
         "${cov:-?}" "${ft:-?}" "$(find "$corpus" -type f | wc -l)" "$nreg" "$result")
  echo "fuzz: $line"
  echo "$line" >"$logs/summary"
  return $status
}

# SMPLCAP_FUZZ_PARALLEL targets at a time (default: the number of cores, at most 2), each one process.
# (`nproc` without OMP_NUM_THREADS, which coreutils' nproc obeys and which is 1 here.)
cores=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)
par=${SMPLCAP_FUZZ_PARALLEL:-$(( cores < 2 ? 1 : 2 ))}
status=0
pids=()
for t in "${targets[@]}"; do
  while [[ $(jobs -rp | wc -l) -ge $par ]]; do wait -n || status=1; done
  fuzz_one "$t" &
done
while [[ $(jobs -rp | wc -l) -gt 0 ]]; do wait -n || status=1; done
summary=()
for t in "${targets[@]}"; do summary+=("$(cat "$BUILD/logs/$t/summary" 2>/dev/null || echo "$t: no summary")"); done
t2=$(date +%s)
echo
if [[ -n ${SMPLCAP_FUZZ_RUNS_FILE:-} ]]; then
  per="the executions of $(basename "$SMPLCAP_FUZZ_RUNS_FILE") per target (at most $((3 * SECS)) s)"
else
  per="${SECS} s per target"
fi
echo "fuzz: summary ($per, seed ${SMPLCAP_FUZZ_SEED:-random}, build $((t1 - t0)) s, runs $((t2 - t1)) s; logs in $BUILD/logs)"
printf '  %s\n' "${summary[@]}"
exit $status
