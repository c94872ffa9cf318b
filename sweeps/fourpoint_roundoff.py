"""How far roundoff alone moves an intact four-point beam's nominal strength (Section 4.5.2):
one beam, one strength draw, run as it is and with one particle, among the nearest to the
beam's centre, moved by one unit in the last place of its coordinate (about 1e-17 m).

    python sweeps/fourpoint_roundoff.py --beam specimens/beam2d_L244.92xD100mm_seed0.nc \
        --load-width-mm 20 --runs 6 --json results/bending_4pb_roundoff_D100_w20.json

Prints each run's σ_n = P/D and their mean, standard deviation and range; ``--json`` writes
them (atomically).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import math
import os
import tempfile
import time

import numpy as np

from jaxdem.labtests.runner import run_test
from jaxdem.labtests.setup import Setup
from jaxdem.specimens.assembly import load

# jaxdem.labtests exports a function named bending, which hides the module of that name
bending = importlib.import_module("jaxdem.labtests.bending")


def roundoff_runs(beam: str, load_width: float, runs: int) -> list[dict]:
    """σ_n [MPa] of ``runs`` runs of the 4PB test of ``beam`` (Table 4.1, β = ∞, seed 0)
    with load width ``load_width`` [m]: the first as made, each other with the k-th particle
    nearest the centre moved by one ulp along x (k even) or y (k odd)."""
    a = load(beam)
    test = bending.Bending("4pb", load_width=load_width)
    ref = np.asarray(a.position)
    order = np.argsort(np.sum((ref - ref.mean(0)) ** 2, 1))
    out = []
    for k in range(runs):
        pos = ref.copy()
        moved, axis = None, 0
        if k > 0:
            moved, axis = int(order[k - 1]), (k - 1) % 2
            pos[moved, axis] = np.nextafter(pos[moved, axis], np.inf)
        setup = Setup(dataclasses.replace(a, position=pos), beta=math.inf,
                      material=bending.chapter4_material(math.inf),
                      strengths=bending.chapter4_strengths(math.inf), seed=0)
        t0 = time.time()
        ds = run_test(test, setup)
        out.append(dict(moved=moved, axis=axis,
                        sigma_n_mpa=1e-6 * float(ds.attrs["nominal_strength_pa"]),
                        seconds=time.time() - t0))
        print(out[-1], flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beam", required=True, help="the beam's assembly file")
    ap.add_argument("--load-width-mm", type=float, default=20.0)
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    rows = roundoff_runs(a.beam, 1e-3 * a.load_width_mm, a.runs)
    v = [r["sigma_n_mpa"] for r in rows]
    res = dict(beam=os.path.basename(a.beam), load_width_mm=a.load_width_mm, runs=rows,
               mean=float(np.mean(v)), sd=float(np.std(v, ddof=1)), min=min(v), max=max(v))
    print(json.dumps({k: res[k] for k in ("mean", "sd", "min", "max")}))
    if a.json:
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(a.json)),
                                   suffix=".partial")
        with os.fdopen(fd, "w") as fh:
            json.dump(res, fh, indent=1)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
