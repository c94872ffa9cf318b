"""Section 5.3's cutting-velocity series on the full-size S1 prism (L cutter, d = 10 mm,
w = W = 25 mm): for each V_x the mean F_h over 10–70 mm against the thesis' 4.41, 7.49,
13.75 and 21.12 kN (V_x = 0.5, 1, 2.5, 5 m/s), the specific energy ε = F_h/(w d) (84.48 MPa
at 5 m/s) and ε/σ_c (1.35, with σ_c = the S1 index test's UCS, ``--ucs-mpa``), and what tells
a brittle cut from a ductile one in §5.3.2: the histogram of F_h/F̄_h over the window (ductile:
within 0.5–1.5; brittle: right-skewed, nothing above 3) and the spectral exponent of F_h up to
k = 1/d̄ (about 1.8–1.9).

    taskset -c 1 python sweeps/scratch_velocity.py \\
        --prism specimens/prism3d_L100xW25xH50mm_seed0.nc --speeds 5,2.5 \\
        --reuse 5=results/scratch_S1_L_d10_w25_v5.nc --ucs-mpa 51.30 \\
        --out-dir results/scratch_velocity --json results/scratch_velocity.json

Each cut is ``jaxdem scratch``'s default on the prism at that speed; ``--reuse V=FILE`` reads
a cut already run at V instead of running it. Cuts are written to ``--out-dir`` as they finish
(and read from there when found), the JSON (atomically) after each.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

#: §5.3.2: mean F_h over 10–70 mm [kN] by V_x [m/s], and the mode the thesis reports
THESIS = {0.5: (4.41, "brittle"), 1.0: (7.49, "brittle"), 2.5: (13.75, "ductile"),
          5.0: (21.12, "ductile")}
THESIS_EPS_5 = 84.48  # MPa, ε at 5 m/s
THESIS_EPS_OVER_UCS = 1.35


def signal_readouts(ds) -> dict:
    """The §5.3 window's read-outs as a sweep reads them
    (:func:`jaxdem.studies.scratch_sweep.window_readouts`: mean F_h, ε, the spectral exponent
    up to k = 1/d̄) and the histogram's shape: the fraction of F_h/F̄_h within 0.5–1.5, its
    extremes and skewness."""
    from jaxdem.studies.scratch_sweep import window_readouts

    at = ds.attrs
    lo, hi = (float(v) for v in np.ravel(at["window_5_3_m"]))
    s, fh = ds["distance"].values, ds["force_h"].values
    m = (s >= lo) & (s <= hi)
    if m.sum() < 2:
        raise SystemExit(f"the cut ({float(at['cut_distance_m']) * 1e3:.1f} mm) has fewer "
                         f"than 2 records in its window {lo * 1e3:g}-{hi * 1e3:g} mm")
    w = window_readouts(ds, (lo, hi))
    r = fh[m] / fh[m].mean()
    return dict(mean_force_h_kn=w["mean_force_h"] / 1e3,
                mean_force_v_kn=w["mean_force_v"] / 1e3,
                specific_energy_mpa=w["specific_energy"] / 1e6,
                drilling_strength_mpa=w["drilling_strength"] / 1e6,
                force_h_cv=w["force_h_cv"], records_in_window=w["window_records"],
                fraction_within_0p5_1p5=float(np.mean((r >= 0.5) & (r <= 1.5))),
                max_over_mean=float(r.max()), min_over_mean=float(r.min()),
                skewness=float(np.mean((r - r.mean()) ** 3) / np.std(r) ** 3),
                spectral_exponent=w["spectral_exponent"], spectral_bins=w["spectral_bins"],
                cut_distance_mm=float(at["cut_distance_m"]) * 1e3, steps=int(at["steps"]),
                wall_time_s=float(at["wall_time_s"]), n_broken_end=w["n_broken_end"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--prism", required=True)
    ap.add_argument("--speeds", default="5", help="V_x [m/s], comma-separated")
    ap.add_argument("--reuse", default="", help="V=FILE,... cuts already run")
    ap.add_argument("--ucs-mpa", type=float, default=None,
                    help="S1's UCS from its index test (sweeps/scratch_index_tests.py)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--json", required=True)
    args = ap.parse_args()
    speeds = [float(v) for v in args.speeds.split(",")]
    reuse = {float(k): v for k, v in (item.split("=") for item in args.reuse.split(",")
                                      if item)}

    import xarray as xr

    from jaxdem.common.netcdf import write_netcdf
    from jaxdem.labtests.scratch import scratch
    from jaxdem.specimens.assembly import load

    a = None
    os.makedirs(args.out_dir, exist_ok=True)
    rows = {}
    for v in speeds:
        path = reuse.get(v, os.path.join(args.out_dir, f"v{v:g}_seed{args.seed}.nc"))
        if os.path.exists(path):
            with xr.open_dataset(path) as ds:
                ds = ds.load()
        else:
            a = load(args.prism) if a is None else a
            t0 = time.perf_counter()
            ds = scratch(a, velocity=v, seed=args.seed, progress=True)
            write_netcdf(ds, path)
            print(f"V_x = {v:g} m/s: {time.perf_counter() - t0:.0f} s", flush=True)
        if "mean_diameter_m" not in ds.attrs:  # a cut written before the test recorded it
            a = load(args.prism) if a is None else a
            ds.attrs["mean_diameter_m"] = 2.0 * float(np.mean(a.radius))
        row = signal_readouts(ds)
        row["file"] = path
        if v in THESIS:
            f, mode = THESIS[v]
            row.update(thesis_mean_force_h_kn=f, thesis_mode=mode,
                       vs_thesis=row["mean_force_h_kn"] / f - 1)
        if args.ucs_mpa:
            row["eps_over_ucs"] = row["specific_energy_mpa"] / args.ucs_mpa
        rows[f"{v:g}"] = row
        print(json.dumps({f"{v:g} m/s": row}, default=float), flush=True)
        tmp = args.json + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(dict(prism=args.prism, seed=args.seed, ucs_mpa=args.ucs_mpa,
                           thesis=dict(eps_5_mpa=THESIS_EPS_5,
                                       eps_over_ucs=THESIS_EPS_OVER_UCS), rows=rows),
                      fh, indent=1, default=float)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
