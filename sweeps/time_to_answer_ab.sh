#!/usr/bin/env bash
# Issue 19, time to the answer: a small map's wall time with two source trees side by side,
# each with its own fresh XLA cache, first cold (empty cache) and then warm (twice), old and
# new alternating, pinned to one core (docs/engine_notes.md, "Time to the answer").
#   bash sweeps/time_to_answer_ab.sh OLD_TREE NEW_TREE [CORE]
# OLD_TREE, NEW_TREE: checkouts of jaxdem (e.g. `git worktree add /tmp/old <commit>`); the
# `python` on PATH must have jaxdem's dependencies. CORE may be a list (0,1). The map and the
# passes can be set by environment: BETAS (0.015,inf), DIAMETERS_MM (40,80), SEEDS (1), DISKS
# (default a fresh folder: the shipped disks), PASSES ("cold warm warm"). Prints one line per
# run: its wall time, the sweep's own, and the largest peak BTS difference from old's first.
set -euo pipefail
old=$1 new=$2 core=${3:-0}
betas=${BETAS:-0.015,inf} diameters=${DIAMETERS_MM:-40,80} seeds=${SEEDS:-1}
passes=${PASSES:-cold warm warm}
work=$(mktemp -d)
disks=${DISKS:-$work/disks}
trap 'rm -rf "$work"' EXIT
run() {  # tag tree
  local t0 t1 rc=0
  t0=$(date +%s.%N)
  # run from $work: `python -m` puts the working directory first on sys.path, so a jaxdem
  # tree there would shadow PYTHONPATH's
  (cd "$work" && JAXDEM_CACHE="$work/cache_$1" PYTHONPATH="$2" taskset -c "$core" \
    python -m jaxdem.cli.main \
    sweep brazilian --dim 2 --beta "$betas" --diameter-mm "$diameters" --seeds "$seeds" \
    --loading thesis --assembly-dir "$disks" --out "$work/$1_$3_$(date +%s%N).nc" \
    > /dev/null 2>&1) || rc=$?
  t1=$(date +%s.%N)
  local out first
  out=$(ls -t "$work/$1_$3_"*.nc | head -n 1)
  first=$(ls -tr "$work"/*.nc | head -n 1)
  echo "$1 $3 rc=$rc wall_s=$(python -c "print(round($t1 - $t0, 1))")" \
    "$(python "$work/compare.py" "$out" "$first")"
}
cat > "$work/compare.py" <<'EOF'
import sys

import numpy as np
import xarray as xr

a, b = (xr.open_dataset(p) for p in sys.argv[1:])
d = np.abs(a["bts_peak"].values - b["bts_peak"].values) / np.abs(b["bts_peak"].values)
print(f"members={a['bts_peak'].size} sweep_s={float(a.attrs['wall_time_s']):.1f} "
      f"peak_vs_first_max={np.nanmax(d):.4f}")
EOF
for pass in $passes; do
  run old "$old" "$pass"
  run new "$new" "$pass"
done
