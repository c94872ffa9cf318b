"""Table 2.2 on the shipped 60 × 120 mm specimens: E′, ν′, UCS and UTS for β = 0.015, 0.1, ∞,
mean and spread over the three packings (seeds 0, 1, 2; each packing's bond strengths drawn
with its own seed), the thesis' micro-parameters (Table 2.1, Table 2.2's strengths), each
mode of each packing one batched call. 3D (``--dim 3``): the shipped 40 × 80 mm cylinder,
Eq. 10's exact strengths, with the bond-strength seeds 0, 1, 2 on that one packing, each mode
of the β's one batched call over the seeds (``--betas`` picks β: a batch runs as long as its
slowest member, and β = 0.015 runs the longest).

    taskset -c 1 python sweeps/table_2_2.py --out results/table_2_2.nc
    taskset -c 0 python sweeps/table_2_2.py --dim 3 --betas inf --out results/t3d_inf.nc

``--bonded-contact bilateral`` runs the diagnostic in which an intact bond's point contact
also acts in tension (``Material.bonded_contact``; not the thesis' law, docs/validation.md,
Poisson's ratio).

Prints one line per β against the thesis (reference/seed_reference.yaml's Table 2.2 in 2D)
and writes the per-member summary (mode × β × packing) as netCDF.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

BETAS = [0.015, 0.1, math.inf]
# Table 2.2 of the thesis (2D): E' [GPa], nu', UCS [MPa], UTS [MPa]
THESIS_2D = {0.015: (47.40, 0.31, 167.93, 4.75), 0.1: (51.18, 0.29, 93.53, 8.37),
             math.inf: (49.56, 0.29, 63.05, 16.42)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--betas", type=float, nargs="+", default=BETAS)
    ap.add_argument("--bonded-contact", default="unilateral", choices=("unilateral", "bilateral"))
    ap.add_argument("--out", default="table_2_2.nc")
    args = ap.parse_args()

    import xarray as xr

    from jaxdem.common.netcdf import write_netcdf
    from jaxdem.physics.materials import Material
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path
    from jaxdem.studies.beta_sweep import beta_sweep

    t0 = time.perf_counter()
    betas = list(args.betas)
    mat = Material(bonded_contact=args.bonded_contact)
    if args.dim == 3:  # one packing, the bond-strength seeds batched
        a = load(shipped_path("cyl3d_40x80mm_seed0.nc"))
        ds, _ = beta_sweep(a, betas, seeds=list(range(args.seeds)), material=mat,
                           progress=False)
    else:
        parts = []
        for s in range(args.seeds):
            a = load(shipped_path(f"rect2d_60x120mm_seed{s}.nc"))
            summary, _ = beta_sweep(a, betas, seeds=[s], material=mat, progress=False)
            parts.append(summary)
            print(f"packing {s} done at {time.perf_counter() - t0:.0f} s", flush=True)
        ds = xr.concat(parts, "seed")
    ds.attrs["wall_time_s"] = time.perf_counter() - t0
    ds.attrs["bonded_contact"] = args.bonded_contact
    write_netcdf(ds, args.out)
    rows = {}
    for b in betas:
        c = ds.sel(beta=b, mode="compression")
        t = ds.sel(beta=b, mode="tension")
        vals = dict(E_gpa=c.young_modulus.values / 1e9, nu=c.poisson_ratio.values,
                    ucs_mpa=c.peak_stress.values / 1e6, uts_mpa=t.peak_stress.values / 1e6)
        row = {k: (float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0)
               for k, v in vals.items()}
        ref = THESIS_2D.get(b) if args.dim == 2 else None
        if ref:
            row["error"] = dict(E=row["E_gpa"][0] / ref[0] - 1, nu=row["nu"][0] - ref[1],
                                ucs=row["ucs_mpa"][0] / ref[2] - 1,
                                uts=row["uts_mpa"][0] / ref[3] - 1)
        rows[str(b)] = row
        print(f"beta={b}: " + json.dumps(row), flush=True)
    print(f"wall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
