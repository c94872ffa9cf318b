#!/usr/bin/env bash
# Issue 18 §3: the 280 mm genesis disk (seed 0) under the default quasi-static loading (walls
# at 0.025 m/s after seating, friction 0.5), beta = 0.015, 0.1, inf: how much of the gap to
# the thesis' 13.13 / 10.42 / 6.45 MPa the material closes before anything else changes.
set -euo pipefail
DISKS=${DISKS:-specimens}
for b in 0.015 inf 0.1; do
  jaxdem brazilian --dim 2 --diameter-mm 280 --seed 0 --assembly-dir "$DISKS" --beta "$b" \
    --record-every 200 --force --out "results/brazilian_D280_genesis_qs_beta$b.nc"
done
