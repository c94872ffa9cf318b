#!/usr/bin/env bash
# Issue 19, where a map's time goes: the same Brazilian map two ways on N cores, each run with
# a fresh XLA cache and output, the disks already made:
#   sharded: in this process, each batch of N members sharded over N CPU devices (the map
#            bench's way, `--cpu-devices N`);
#   workers: N single-device Dask worker processes, one member per task (`--workers N
#            --batch-size 1`), each member on the plain (unbatched) path.
# The XLA cache is given by environment (JAX_COMPILATION_CACHE_DIR), so the workers use it too.
#   bash sweeps/map_workers_ab.sh DISKS DIAMETERS_MM [SEEDS] [N] [BETAS]
# e.g. bash sweeps/map_workers_ab.sh /work/runs/disks 120,160 3 2
# Prints one line per run and the largest relative difference of the members' peak BTS.
set -euo pipefail
disks=$1 diameters=$2 seeds=${3:-3} n=${4:-2} betas=${5:-0.015,0.02,0.05,0.1,1,100,inf}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # tag, extra flags...
  local tag=$1 t0 t1 rc=0
  shift
  t0=$(date +%s.%N)
  JAXDEM_CACHE="$work/cache_$tag" JAX_COMPILATION_CACHE_DIR="$work/cache_$tag" \
    JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS=0 \
    python -m jaxdem.cli.main sweep brazilian --dim 2 --beta "$betas" \
    --diameter-mm "$diameters" --seeds "$seeds" --loading thesis --assembly-dir "$disks" \
    --out "$work/$tag.nc" "$@" > "$work/$tag.log" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  echo "$tag rc=$rc wall_s=$(python -c "print(round($t1 - $t0, 1))") $(tail -n 1 "$work/$tag.log")"
}
run sharded --cpu-devices "$n"
run workers --workers "$n" --batch-size 1
python - "$work/sharded.nc" "$work/workers.nc" <<'EOF'
import sys

import numpy as np
import xarray as xr

a, b = (xr.open_dataset(p) for p in sys.argv[1:])
pa, pb = a["bts_peak"].values, b["bts_peak"].values
sa, sb = a["steps"].values, b["steps"].values
psteps = float((a["n_particles"] * a["steps"]).sum())
print(f"members {pa.size}; peak BTS: largest relative difference "
      f"{np.nanmax(np.abs(pa - pb) / np.abs(pa)):.4f}, median "
      f"{np.nanmedian(np.abs(pa - pb) / np.abs(pa)):.4f}; steps equal in "
      f"{int((sa == sb).sum())} of {sa.size}; particle-steps (sharded) {psteps:.4g}")
EOF
