#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# smplcap developer entry point (see README.md):
#   ./dev.sh demo    install what is missing, build (Release) only the CLI it runs, run the main job on the embedded default
#   ./dev.sh test    install what is missing, build, run every test (GoogleTest via ctest, and pytest),
#                    then the io/body/data tests under ASan+UBSan and every fuzz target for 30 s
#   ./dev.sh deps | build | bench | fuzz [SECONDS]   (fuzz: ASan+UBSan io tests, then each fuzz target)
set -euo pipefail
cd "$(dirname "$0")"
BUILD_DIR=${SMPLCAP_BUILD_DIR:-build}
# The cores, whatever OMP_NUM_THREADS says (coreutils' nproc obeys it; it sets libtorch's threads).
JOBS=${JOBS:-$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)}

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache
  libtorch-dev pybind11-dev libopencv-dev libeigen3-dev libhdf5-dev libgtest-dev libbenchmark-dev
  libmatio-dev libzip-dev zipcmp zipmerge ziptool nlohmann-json3-dev libyaml-cpp-dev libcli11-dev libgloo-dev libopenblas0-openmp
  python3-dev python3-torch python3-torchvision python3-numpy python3-h5py python3-scipy python3-pytest python3-yaml
  python3-nbclient python3-nbformat python3-ipykernel python3-venv python3-setuptools python3-wheel python3-mypy git
  nodejs
  # The real clients the export is checked in (python/tests/test_export.py): Blender and headless Chromium.
  blender chromium
)
# npm: Debian's `npm` package, unless the installed nodejs brings its own (NodeSource's does).
NPM_DIR=${SMPLCAP_NPM_DIR:-$HOME/.cache/smplcap/npm}
# JavaScript references the tests compare with, pinned (installed once into $NPM_DIR).
NPM_PACKAGES=(three@0.187.0 gltf-validator@2.0.0-dev.3.10)

deps() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -ne 0 ]; then
    echo "dev.sh: installing ${missing[*]}"
    apt_install "${missing[@]}"
  fi
  command -v npm >/dev/null || { echo "dev.sh: installing npm"; apt_install npm; }
  select_blas
  npm_deps
  # MoveNet's weights and the TF.js reference (docs/keypoints.md); fetched once, checked by SHA-256.
  tools/fetch_models.sh ${SMPLCAP_FETCH_THUNDER:+--thunder}
}

# Fuzzing and sanitizers (docs/fuzzing.md): clang's libFuzzer and ASan/UBSan runtimes.
FUZZ_PACKAGES=(clang libclang-rt-14-dev llvm-14)
fuzz_deps() {
  local missing=() p
  for p in "${FUZZ_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"
}
fuzz() {
  fuzz_deps
  tools/sanitize.sh && tools/fuzz.sh "${1:-30}"
}


apt_install() {
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}

# The pinned npm packages, into $NPM_DIR (npm's own cache keeps the downloads): only those missing.
npm_deps() {
  local want=() p name
  for p in "${NPM_PACKAGES[@]}"; do
    name=${p%@*}
    [ "$(node -p "try{require('$NPM_DIR/node_modules/$name/package.json').version}catch(e){''}" 2>/dev/null)" = "${p##*@}" ] ||
      want+=("$p")
  done
  [ ${#want[@]} -eq 0 ] && return 0
  echo "dev.sh: npm install ${want[*]} into $NPM_DIR"
  mkdir -p "$NPM_DIR"
  npm install --no-audit --no-fund --loglevel=error --prefix "$NPM_DIR" "${want[@]}" >/dev/null
}

# Debian's OpenMP build of OpenBLAS shares libtorch's OpenMP thread pool. With the pthread build
# (Debian's default when both are installed) OpenBLAS's spinning worker threads slowed the work
# that alternates matrix products and OpenMP loops -- the video refinement 3.7x, SMPL's forward
# 2x when interleaved with other torch calls (docs/benchmarks.md). This points the system's
# libblas.so.3 / liblapack.so.3 / libopenblas.so.0 alternatives at the OpenMP build, so the CLI,
# C++ apps and Python all get it. SMPLCAP_KEEP_BLAS=1 leaves the system's choice alone.
select_blas() {
  [ "${SMPLCAP_KEEP_BLAS:-0}" = 1 ] && return 0
  local ma sudo="" d a
  ma=$(gcc -print-multiarch 2>/dev/null || true)
  ma=${ma:-x86_64-linux-gnu}
  d=/usr/lib/$ma/openblas-openmp
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  for a in libblas.so.3 liblapack.so.3 libopenblas.so.0; do
    [ -e "$d/$a" ] || continue
    [ "$(readlink -f "/etc/alternatives/$a-$ma" 2>/dev/null)" = "$(readlink -f "$d/$a")" ] && continue
    echo "dev.sh: using $d/$a as $a (update-alternatives; set SMPLCAP_KEEP_BLAS=1 to keep yours)"
    $sudo update-alternatives --set "$a-$ma" "$d/$a" >/dev/null
  done
}

build() {
  # ccache and precompiled headers: these options let ccache reuse PCH-using objects.
  # Arguments: targets to build (default: all).
  export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
  # Ninja: the Makefile generator rewrote every unit's flags (and so rebuilt every precompiled
  # header) whenever a source file was added; Ninja tracks each unit's real dependencies.
  # A build folder already configured with another generator keeps it.
  local gen=()
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ] && command -v ninja >/dev/null; then gen=(-G Ninja); fi
  cmake -S . -B "$BUILD_DIR" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release >/dev/null
  local targets=()
  for t in "$@"; do targets+=(--target "$t"); done
  cmake --build "$BUILD_DIR" -j "$JOBS" "${targets[@]}"
}

demo() {
  local out=${1:-demo_out}
  "$BUILD_DIR/bin/smplcap" demo --out "$out"
}

run_tests() {
  SMPLCAP_NPM_DIR=$NPM_DIR ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 1800
}

case "${1:-}" in
  deps) deps ;;
  build) deps && build ;;
  demo) deps && build smplcap_cli && demo "${2:-demo_out}" ;;
  test) deps && build && run_tests && fuzz "${SMPLCAP_FUZZ_SECONDS:-30}" ;;
  fuzz) deps && fuzz "${2:-30}" ;;
  bench) deps && build bench_body _smplcap && "$BUILD_DIR/bin/bench_body" --benchmark_counters_tabular=true &&
         PYTHONPATH="$BUILD_DIR/python" /usr/bin/python3 bench/bench_body_baseline.py ;;
  *) echo "usage: ./dev.sh demo|test|deps|build|bench|fuzz [SECONDS]" >&2; exit 2 ;;
esac
