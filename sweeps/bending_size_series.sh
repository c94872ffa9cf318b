#!/usr/bin/env bash
# Issue 20: the three-point bending size series of Section 4.4 (Table 4.1's material,
# beta = inf, the bottom rebar, sigma_n = P_u/(2BD) Eq. 31, the load stripe at 0.04 m/s, the
# default stop rule: 70 % of the peak) at the two span-depth ratios the thesis uses,
# lambda = S/(2D) = 0.8 and 1.6, on depths this machine runs on one core: D = 25, 50, 100 mm
# (the thesis: 60-160 mm at lambda = 0.8, 50-94 mm at lambda = 1.6). Seed 0 at both lambdas,
# then seeds 1 and 2 at lambda = 0.8 (the thesis tests at least three per size). Here, on one
# busy core: 329 s (lambda 0.8, seed 0), 546 s (lambda 1.6, seed 0), 411 s (seeds 1, 2).
# sweeps/bending_size_effect_fit.py prints sigma_n against D, the fit of Bazant's law and
# the thesis' stated decreases (docs/bending.md). Beams are read from (or made into)
# $BEAMS; rerunning a command resumes a stopped sweep (its .parts folder).
set -euo pipefail
BEAMS=${BEAMS:-specimens}
OUT=${OUT:-results}
JAXDEM=${JAXDEM:-jaxdem}
common=(--force --kind 3pb-rebar --depth-mm 25,50,100 --beta inf --max-steps 400000
        --cpu-devices 1 --assembly-dir "$BEAMS")
for lam in 0.8 1.6; do
    $JAXDEM sweep bending "${common[@]}" --lambda "$lam" --seeds 1 \
        --out "$OUT/bending_3pb_lambda${lam}_D25-50-100.nc"
done
$JAXDEM sweep bending "${common[@]}" --lambda 0.8 --seeds 1,2 \
    --out "$OUT/bending_3pb_lambda0.8_D25-50-100_seeds12.nc"
python sweeps/bending_size_effect_fit.py "$OUT"/bending_3pb_lambda0.8_D25-50-100.nc \
    "$OUT"/bending_3pb_lambda0.8_D25-50-100_seeds12.nc \
    "$OUT"/bending_3pb_lambda1.6_D25-50-100.nc \
    --json "$OUT/bending_3pb_size_series.json" --png "$OUT/bending_3pb_size_series.png"
# The same series read to a 30 % fall (--stop-fraction 0.3): with an unbreakable rebar the
# load drops at a crack and rises again, and the default 70 % rule can read such a kink as
# P_u (docs/bending.md). 292 s (lambda 0.8, seeds 0-2) and 414 s (lambda 1.6) here.
$JAXDEM sweep bending "${common[@]}" --lambda 0.8 --seeds 3 --stop-fraction 0.3 \
    --out "$OUT/bending_3pb_lambda0.8_D25-50-100_seeds012_stop0.3.nc"
$JAXDEM sweep bending "${common[@]}" --lambda 1.6 --seeds 1 --stop-fraction 0.3 \
    --out "$OUT/bending_3pb_lambda1.6_D25-50-100_stop0.3.nc"
python sweeps/bending_size_effect_fit.py \
    "$OUT"/bending_3pb_lambda0.8_D25-50-100_seeds012_stop0.3.nc \
    "$OUT"/bending_3pb_lambda1.6_D25-50-100_stop0.3.nc \
    --json "$OUT/bending_3pb_size_series_stop0.3.json" \
    --png "$OUT/bending_3pb_size_series_stop0.3.png"
