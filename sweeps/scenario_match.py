"""The failure scenarios of a 2D Brazilian map against the cases the thesis states (Fig. 3.3's
text, reference/seed_reference.yaml ``ch3_fig_3_3_failure_map_2d``): one JSON line per map
file with each stated case found in the map (the scenario of every seed, the cell's majority)
and the share that matches.

    python sweeps/scenario_match.py results/brazilian_map_genesis_thesis.nc
"""

from __future__ import annotations

import json
import math
import sys
from collections import Counter

import xarray as xr

# (beta, D [mm], scenario) as the thesis states them (Fig. 3.2-3.3 text, Sections 3.3, 3.7.1)
THESIS_CASES = [(0.015, 40, "I"), (0.015, 80, "I"), (0.015, 200, "I"), (0.015, 280, "I"),
                (0.05, 40, "I"), (0.1, 40, "I"), (0.05, 160, "transition"),
                (0.05, 280, "transition"), (0.1, 160, "transition"), (0.1, 280, "II"),
                (math.inf, 80, "II"), (math.inf, 160, "II"), (math.inf, 280, "II")]


def match(path: str) -> dict:
    """:func:`match_dataset` of the map file ``path``."""
    ds = xr.open_dataset(path)
    out = match_dataset(ds)
    ds.close()
    return dict(file=path, **out)


def match_dataset(ds) -> dict:
    """Each stated case found in the map ``ds`` and the share that matches."""
    betas = [float(b) for b in ds.beta.values]
    diams = [round(float(d) * 1e3) for d in ds.diameter.values]
    cases = []
    for beta, d_mm, want in THESIS_CASES:
        if beta not in betas or d_mm not in diams:
            continue
        cell = ds.scenario.isel(beta=betas.index(beta), diameter=diams.index(d_mm)).values
        got = [str(s) for s in cell.ravel() if str(s)]
        top = Counter(got).most_common(1)[0][0] if got else ""
        cases.append(dict(beta=beta, diameter_mm=d_mm, thesis=want, seeds=got, majority=top,
                          match=top == want))
    n = sum(c["match"] for c in cases)
    return dict(cases=cases, matched=n, stated_cases_in_map=len(cases),
                share=n / len(cases) if cases else math.nan)


if __name__ == "__main__":
    for p in sys.argv[1:]:
        print(json.dumps(match(p), default=str), flush=True)
