#!/usr/bin/env bash
# Issue 18 §2: the softening onset (centre stretch, Eq. 5 as printed, against the edge stretch
# of PFC's stress check) on the 280 mm genesis disk, beta = 0.015, seed 0, walls at 0.6 m/s
# (the rate of the thesis' step count, docs/brazilian.md) and at the default 0.025 m/s.
# Reads: sweeps/brazilian_onset.py prints N_d at the first crack and where the first cracks are.
set -euo pipefail
DISKS=${DISKS:-specimens}
SPEED=${SPEED:-0.6}
EVERY=${EVERY:-25}
for onset in centre edge; do
  jaxdem brazilian --dim 2 --diameter-mm 280 --seed 0 --assembly-dir "$DISKS" --beta 0.015 \
    --wall-speed-m-per-s "$SPEED" --record-every "$EVERY" --softening-onset "$onset" \
    --force --out "results/brazilian_D280_onset_${onset}_v${SPEED}.nc"
done
