#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# `smplcap capture` end to end on the demo's clip configuration: a rendered 264-frame 640 x 480
# arm-raise clip (camera 0 of detail::clip_options: make-synthetic-data ipi, seed 7, focal 650),
# MoveNet lightning, a ResNet-18 generator at 128 px, overlay off. The demo's trained generator
# (~/.cache/smplcap/demo/generator_v*.pt) is used when present, else an untrained one of the same
# architecture (init-checkpoint: the same speed). Prints capture's per-stage table (seconds and
# frames/s: load, decode, detect, crop, encode, refine, world motion, outputs, outside the stages,
# total), also kept in result.h5 (report_stage_seconds). Results: docs/benchmarks.md.
#   bench/bench_capture.sh [build-dir] [work-dir] [depth] [input-size]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
W=${2:-/tmp/smplcap-bench-capture}
DEPTH=${3:-18}
SIZE=${4:-128}
S="$B/bin/smplcap"
mkdir -p "$W"
CLIP="$W/clip/subject01/frames/cam0"
[ -d "$CLIP" ] || "$S" -q make-synthetic-data --format ipi --count 264 --sequences 1 --seed 7 --width 640 --height 480 \
  --focal 650 --motion arm_raise --camera-separation 75 --camera-tilt 5 --floor --out "$W/clip"
CKPT=""
if [ "$DEPTH" = 18 ] && [ "$SIZE" = 128 ]; then
  CKPT=$(ls -t "${HOME}"/.cache/smplcap/demo/generator_v*.pt 2>/dev/null | head -1 || true)
fi
if [ -z "$CKPT" ]; then
  CKPT="$W/untrained_r${DEPTH}_${SIZE}.pt"
  [ -e "$CKPT" ] || "$S" -q init-checkpoint --depth "$DEPTH" --input-size "$SIZE" --seed 0 "$CKPT"
  echo "generator: untrained ResNet-$DEPTH at $SIZE px ($CKPT; the demo's cache is absent)"
else
  echo "generator: $CKPT"
fi
rm -rf "$W/out"
"$S" -q capture "$CLIP" --checkpoint "$CKPT" --model synthetic --fps 30 --detector lightning --no-overlay \
  --out "$W/out" | grep '^time:'
