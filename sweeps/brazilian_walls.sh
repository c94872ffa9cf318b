#!/usr/bin/env bash
# Issue 18 §2: the loading walls of the Brazilian test. beta = 0.015, seed 0, genesis disks of
# D = 40 and 160 mm, the default quasi-static loading (walls at 0.025 m/s after seating):
# walls with friction 0.5 (the default), frictionless walls, and frictionless walls with the
# disk's rigid drift and rolling removed (--rigid-restraint).
set -euo pipefail
DISKS=${DISKS:-specimens}
for D in ${DIAMETERS:-40 160}; do
  for case in "0.5 -" "0 -" "0 --rigid-restraint"; do
    set -- $case
    tag="mu$1$([ "$2" = "-" ] || echo _restrained)"
    jaxdem brazilian --dim 2 --diameter-mm "$D" --seed 0 --assembly-dir "$DISKS" --beta 0.015 \
      --wall-friction "$1" $([ "$2" = "-" ] || echo "$2") --record-every 200 --force \
      --out "results/brazilian_D${D}_walls_${tag}.nc"
  done
done
