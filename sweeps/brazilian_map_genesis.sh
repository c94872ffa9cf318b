#!/usr/bin/env bash
# Issue 18 §3-§5: the 2D map on the genesis material (the one material of every specimen),
# bond-strength/packing seed 0, beta = 0.015, 0.1, inf x D = 40, 80, 160, 280 mm, under the
# thesis' loading (--loading thesis: each wall at 0.644 m/s) and at the thesis' strain rate
# (--loading thesis-strain-rate). Disks missing from $DISKS are made there by the genesis.
# DIAMETERS=40,80 SEEDS=3 LOADINGS=thesis TAG=_D40-80_seeds012 runs the three-seed small rows.
set -euo pipefail
DISKS=${DISKS:-specimens}
SEEDS=${SEEDS:-1}
for loading in ${LOADINGS:-thesis thesis-strain-rate}; do
  jaxdem sweep brazilian --dim 2 --beta 0.015,0.1,inf --diameter-mm ${DIAMETERS:-40,80,160,280} \
    --seeds "$SEEDS" --assembly-dir "$DISKS" --loading "$loading" --record-every 25 \
    --cpu-devices 1 --out "results/brazilian_map_genesis_${loading}${TAG:-}.nc"
done
