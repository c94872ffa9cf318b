#!/usr/bin/env bash
# Issue 4: the whole 2D beta x D map (beta = 0.015, 0.05, 0.1, 1, inf; D = 40, 80, 160,
# 280 mm; seeds 0-2) on round-rim disks with the walls at 0.6 m/s each, the speed the thesis'
# step count implies (README). Run in three pieces and merged into one map,
# results/brazilian_map_round_v0.6_seeds012.nc, drawn by `jaxdem plot` (--force: the
# results are rewritten). Here (2 cores, each
# piece on one core): 635 s for the 40-160 mm map, 341 s for the 280 mm beta = 0.05 row;
# the 280 mm rows of the other betas are results/brazilian_D280_round_v0.6_seeds012.nc
# (sweeps/brazilian_rate_d280.sh). Disks are read from (or made into) $DISKS.
set -euo pipefail
DISKS=${DISKS:-$HOME/.cache/jaxdem-disks-round}
OUT=${OUT:-results}
TMP=${TMP:-$(mktemp -d)}
common=(--dim 2 --seeds 3 --packing round --assembly-dir "$DISKS" --wall-speed-m-per-s 0.6
        --record-every 25)
jaxdem sweep brazilian --force "${common[@]}" --diameter-mm 40,80,160 --beta 0.015,0.05,0.1,1,inf \
    --cpu-devices 1 --batch-size 5 --out "$TMP/map_D40-160.nc"
jaxdem sweep brazilian --force "${common[@]}" --diameter-mm 280 --beta 0.05 --cpu-devices 1 \
    --batch-size 3 --out "$TMP/map_D280_beta0.05.nc"
jaxdem merge --force "$TMP/map_D40-160.nc" "$OUT/brazilian_D280_round_v0.6_seeds012.nc" \
    "$TMP/map_D280_beta0.05.nc" --out "$OUT/brazilian_map_round_v0.6_seeds012.nc"
jaxdem plot --force "$OUT/brazilian_map_round_v0.6_seeds012.nc"
# 3D: slices of 10 mm between plane-strain walls, D = 40, 120 and 200 mm (the thesis'
# pattern study without 280 mm), one seed, sharded over the 2 cores: 1,511 s here
jaxdem sweep brazilian --force --dim 3 --seeds 1 --packing round --assembly-dir "$DISKS-3d" \
    --wall-speed-m-per-s 0.6 --record-every 25 --diameter-mm 40,120,200 \
    --beta 0.015,0.1,inf --out "$OUT/brazilian3d_map_round_v0.6.nc"
jaxdem plot --force "$OUT/brazilian3d_map_round_v0.6.nc"
