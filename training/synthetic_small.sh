#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Writes the synthetic sets of configs/synthetic_small.yaml (if missing) and trains on them.
#   training/synthetic_small.sh [extra smplcap train arguments, e.g. --set run.dir=runs/x]
# SMPLCAP (default build/bin/smplcap) names the CLI.
set -euo pipefail
cd "$(dirname "$0")/.."
SMPLCAP=${SMPLCAP:-build/bin/smplcap}
D=data/synthetic
make_set() {  # format count seed folder
  [ -e "$D/$4/.done" ] && return 0
  rm -rf "$D/$4"
  "$SMPLCAP" -q make-synthetic-data --format "$1" --count "$2" --seed "$3" --width 256 --height 256 --focal 480 --out "$D/$4" >/dev/null
  touch "$D/$4/.done"
}
make_set h36m 600 1 h36m_train
make_set h36m 100 2 h36m_val
make_set lsp 200 3 lsp
make_set mocap 2000 4 mocap
exec "$SMPLCAP" train --config configs/synthetic_small.yaml "$@"
