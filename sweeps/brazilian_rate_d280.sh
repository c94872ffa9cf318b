#!/usr/bin/env bash
# Issue 4: how the 280 mm Brazilian disk's strength depends on the loading walls' speed and
# friction (2D, packed disk, seed 0). Each line is one `jaxdem sweep brazilian` call; the
# default run (walls at 0.025 m/s, friction 0.5) is results/brazilian_map_pack_D280.nc.
# Disks are read from (or made into) $DISKS; about 10-40 minutes per line on 2 CPU cores.
set -euo pipefail
DISKS=${DISKS:-$HOME/.cache/jaxdem-disks}
OUT=${OUT:-results}
common=(--dim 2 --diameter-mm 280 --seeds 1 --packing pack --assembly-dir "$DISKS")
# walls 10x faster than the default
jaxdem sweep brazilian --force "${common[@]}" --beta 0.015,0.1,1,inf --wall-speed-m-per-s 0.25 \
    --record-every 50 --out "$OUT/brazilian_D280_v0.25.nc"
# walls at 0.6 m/s each (the speed the thesis' step count implies), one member at a time
jaxdem sweep brazilian --force "${common[@]}" --beta 0.015,0.1,1,inf --wall-speed-m-per-s 0.6 \
    --record-every 25 --cpu-devices 1 --out "$OUT/brazilian_D280_v0.6.nc"
# three seeds at 0.6 m/s, sharded over the cores
jaxdem sweep brazilian --force --dim 2 --diameter-mm 280 --seeds 3 --packing pack --assembly-dir "$DISKS" \
    --beta 0.015,0.1,1,inf --wall-speed-m-per-s 0.6 --record-every 25 \
    --out "$OUT/brazilian_D280_v0.6_seeds012.nc"
# the smaller disks at 0.6 m/s
jaxdem sweep brazilian --force --dim 2 --diameter-mm 40,80,160 --seeds 1 --packing pack \
    --assembly-dir "$DISKS" --beta 0.015,0.1,1,inf --wall-speed-m-per-s 0.6 --record-every 25 \
    --cpu-devices 1 --batch-size 4 --out "$OUT/brazilian_map_pack_D40-160_v0.6.nc"
# frictionless walls (MODEL.md A16) at the default speed, beta = 0.015 (the shipped file was
# the beta = 0.015 member of a `jaxdem sweep brazilian ... --beta 0.015,0.1 --wall-friction 0
# --cpu-devices 1` call, stopped before its beta = 0.1 member)
jaxdem brazilian --force --dim 2 --diameter-mm 280 --seed 0 --packing pack --assembly-dir "$DISKS" \
    --beta 0.015 --wall-friction 0 --record-every 200 \
    --out "$OUT/brazilian_D280_mu0_beta0.015.nc"
# walls at half the default speed (is the default converged?), beta = 0.015
jaxdem brazilian --force --dim 2 --diameter-mm 280 --seed 0 --packing pack --assembly-dir "$DISKS" \
    --beta 0.015 --wall-speed-m-per-s 0.0125 --record-every 400 --max-steps 600000 \
    --out "$OUT/brazilian_D280_v0.0125_beta0.015.nc"
# disks packed inside their rim ('round', smooth rim; a carved disk's rough rim let the wall's
# contact particles roll out, seed 1 at beta = 0.1 above): 40-160 mm at the default speed,
# one core, and the 280 mm disk at 0.6 m/s for seeds 0-2 sharded over the cores
jaxdem sweep brazilian --force --dim 2 --diameter-mm 40,80,160 --seeds 1 --packing round \
    --assembly-dir "$DISKS" --beta 0.015,0.1,1,inf --record-every 100 --cpu-devices 1 \
    --batch-size 4 --out "$OUT/brazilian_map_round_D40-160.nc"
jaxdem sweep brazilian --force --dim 2 --diameter-mm 280 --seeds 3 --packing round --assembly-dir "$DISKS" \
    --beta 0.015,0.1,1,inf --wall-speed-m-per-s 0.6 --record-every 25 \
    --out "$OUT/brazilian_D280_round_v0.6_seeds012.nc"
