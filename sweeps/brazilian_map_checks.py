"""Issue 18's checks on a 2D Brazilian map against the thesis: one JSON document.

    python sweeps/brazilian_map_checks.py results/brazilian_map_fig3_3_2d_seeds012.nc

Several map files are merged first (:func:`jaxdem.studies.maps.merge_maps`). Printed, seed
means and sds over the map's seeds [MPa]:

- the peak, nominal and crack-initiation BTS of every cell, and each β's size series
  normalised by its value at the largest D;
- β = 0.015: the largest deviation of the peak BTS from its mean over D = 40–280 mm (the
  thesis: no size effect; issue 18 asks ±15 %);
- β = 0.1 and ∞: the change of the peak over 40→120, 120→240 and 240→320 mm (the thesis: a
  fall, then a plateau from D ≈ 120–250 mm);
- D = 280 mm: the peak against the thesis' 13.13, 10.42 and 6.45 MPa (β = 0.015, 0.1, ∞;
  "the BTS based on the peak forces", Section 3.3.2), and the crack initiation at β = 0.015
  against 6.4 MPa;
- BTS/UTS at crack initiation (Section 3.6: 0.5–1.36), with the UTS jaxdem measured on the
  genesis 60 × 120 mm specimens (docs/validation.md, Table 2.2 (2D): 4.72, 7.96, 17.77 MPa);
- the scenarios against the cases the thesis states (``scenario_match.py``).
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
from scenario_match import match_dataset

from jaxdem.studies.maps import merge_maps, open_map

THESIS_PEAK_280 = {0.015: 13.13, 0.1: 10.42, math.inf: 6.45}  # MPa, Section 3.3.2
THESIS_INITIATION_280 = 6.4  # MPa, beta = 0.015 (Section 3.6.1)
UTS_GENESIS = {0.015: 4.72, 0.1: 7.96, math.inf: 17.77}  # MPa, docs/validation.md
RATIO_RANGE = (0.5, 1.36)  # BTS/UTS at crack initiation, Section 3.6


def _key(b: float) -> str:
    return "inf" if math.isinf(b) else f"{b:g}"


def checks(ds) -> dict:
    """The checks of the module docstring on the map ``ds``."""
    betas = [float(b) for b in ds.beta.values]
    diams = [round(float(d) * 1e3) for d in ds.diameter.values]

    def stat(var: str, b: float, d: int) -> tuple[float, float]:
        cell = ds[var].sel(beta=b).sel(diameter=d * 1e-3, method="nearest")
        v = np.asarray(cell.values, float) / 1e6
        v = v[np.isfinite(v)]
        return float(np.mean(v)), float(np.std(v, ddof=1)) if v.size > 1 else math.nan

    cells = {}
    for b in betas:
        row = {}
        for d in diams:
            row[str(d)] = {v: stat("bts_" + v, b, d) for v in ("peak", "nominal", "initiation")}
        big = row[str(diams[-1])]["peak"][0]
        for d in diams:
            row[str(d)]["peak_over_largest"] = row[str(d)]["peak"][0] / big
        cells[_key(b)] = row
    out = {"seeds": int(ds.sizes["seed"]), "diameters_mm": diams, "cells": cells}

    def peak(b, d):
        return cells[_key(b)][str(d)]["peak"][0]

    if 0.015 in betas:
        ds_ = [d for d in diams if 40 <= d <= 280]
        vals = np.array([peak(0.015, d) for d in ds_])
        dev = vals / vals.mean() - 1
        out["beta_0.015_flat"] = {"diameters_mm": ds_, "mean": float(vals.mean()),
                                  "largest_deviation": float(dev[np.argmax(abs(dev))]),
                                  "within_15_percent": bool(np.all(abs(dev) <= 0.15))}
    falls = {}
    for b in (0.1, math.inf):
        if b not in betas:
            continue
        falls[_key(b)] = {f"{a}-{c}": peak(b, c) / peak(b, a) - 1
                          for a, c in ((40, 120), (120, 240), (240, 320))
                          if a in diams and c in diams}
    out["falls"] = falls
    if 280 in diams:
        out["D280"] = {_key(b): {"peak": peak(b, 280), "thesis": t,
                                 "error": peak(b, 280) / t - 1}
                       for b, t in THESIS_PEAK_280.items() if b in betas}
        if 0.015 in betas:
            i = cells["0.015"]["280"]["initiation"][0]
            out["D280_initiation_beta_0.015"] = {"initiation": i,
                                                 "thesis": THESIS_INITIATION_280,
                                                 "error": i / THESIS_INITIATION_280 - 1}
    ratios = {}
    for b, uts in UTS_GENESIS.items():
        if b in betas:
            r = {str(d): cells[_key(b)][str(d)]["initiation"][0] / uts for d in diams}
            ratios[_key(b)] = {"ratios": r, "in_range": [d for d, v in r.items()
                                                         if RATIO_RANGE[0] <= v <= RATIO_RANGE[1]]}
    out["bts_over_uts_at_initiation"] = ratios
    return out


if __name__ == "__main__":
    paths = sys.argv[1:]
    ds = open_map(paths[0]) if len(paths) == 1 else merge_maps([open_map(p) for p in paths])
    res = checks(ds)
    res["files"] = paths
    res["scenarios"] = match_dataset(ds)
    print(json.dumps(res, indent=1, default=float))
