"""Section 4.3's UCS size series: unconfined compression of W × 2W rectangles of Chapter IV's
material (Table 4.1, β = ∞), σ_c = P/W (Eq. 30: the peak of the platen stress at unit
thickness), for each width and packing seed; with the stress at the first broken bond as a
fraction of the peak (the thesis: no micro-crack below about 80 % of the peak at W = 120 mm),
and where and how the first bonds broke.

    taskset -c 1 python sweeps/ucs_size_series.py --widths-mm 20,40,60,80 --seeds 3 \
        --json results/ucs_size_series.json

The 60 × 120 mm packings are the shipped ones; other widths are made by the genesis and kept
in ``--assembly-dir`` (jaxdem.specimens.beams.cached_beam with L = W, D = 2W). Widths run in
the order given; the JSON is rewritten (atomically) after each width, so a stopped series
keeps what it finished. ``--velocity-mps`` and ``--density-scale`` replace the default
loading's platen speed (0.05 m/s) and density scaling (× 2), to see what moves the
first-break fraction.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np


def first_crack_fraction(ds) -> float:
    """The platen stress at the first record with a broken bond over the peak stress (NaN when
    no bond broke)."""
    nb = np.asarray(ds["n_broken"].values)
    stress = np.asarray(ds["axial_stress"].values)
    hit = np.flatnonzero(nb > 0)
    if not hit.size:
        return float("nan")
    return float(stress[hit[0]] / ds.attrs["peak_stress_pa"])


def first_cracks(ds, a, n: int = 10) -> dict:
    """The first ``n`` broken bonds of the crack catalog in break order: the platen stress at
    their record over the peak, their mode (``crack_mode``: 1 tension, 2 shear) and their
    distance [mm] to the nearest platen and the nearest side; and the counts of breaks before
    the peak (all, in shear, within 5 mm of a platen)."""
    from jaxdem.analysis.crack_orientation import SHEAR

    step = np.asarray(ds["crack_step"].values)
    pos = np.asarray(ds["crack_position"].values)
    mode = np.asarray(ds["crack_mode"].values)
    stress = np.asarray(ds["axial_stress"].values)
    every = int(ds.attrs["record_every"])
    x = np.asarray(a.position)
    lo, hi = x.min(0), x.max(0)
    to_platen = np.minimum(pos[:, -1] - lo[-1], hi[-1] - pos[:, -1]) * 1e3
    to_side = np.minimum(pos[:, 0] - lo[0], hi[0] - pos[:, 0]) * 1e3
    order = np.argsort(step, kind="stable")
    peak = float(stress.max())
    pre = step <= int(np.argmax(stress)) * every
    return {"first": [{"stress_over_peak": float(stress[min(int(step[k]) // every,
                                                             len(stress) - 1)] / peak),
                       "mode": int(mode[k]), "to_platen_mm": float(to_platen[k]),
                       "to_side_mm": float(to_side[k])} for k in order[:n]],
            "before_peak": int(pre.sum()), "before_peak_shear": int((pre & (mode == SHEAR)).sum()),
            "before_peak_near_platen": int((pre & (to_platen < 5.0)).sum())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--widths-mm", default="20,40,60,80")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--assembly-dir", default="specimens")
    ap.add_argument("--velocity-mps", type=float, default=None,
                    help="platen speed [m/s] (default: the uniaxial default, 0.05)")
    ap.add_argument("--density-scale", type=float, default=None,
                    help="density scaling [-] (default: the uniaxial default, 2)")
    ap.add_argument("--json", default="ucs_size_series.json")
    args = ap.parse_args()

    from jaxdem.bench.throughput import write_json
    from jaxdem.labtests.bending import chapter4_material, chapter4_strengths
    from jaxdem.labtests.uniaxial import default_loading, uniaxial
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.beams import cached_beam
    from jaxdem.specimens.shipped import shipped_path

    widths = [float(w) for w in args.widths_mm.split(",")]
    loading = default_loading("compression")
    if args.velocity_mps is not None:
        loading = dataclasses.replace(loading, velocity=args.velocity_mps)
    if args.density_scale is not None:
        loading = dataclasses.replace(loading, density_scale=args.density_scale)
    material, strengths = chapter4_material(math.inf), chapter4_strengths(math.inf)
    t0 = time.perf_counter()
    rows, summary = [], []
    for w_mm in widths:
        for s in range(args.seeds):
            t = time.perf_counter()
            name = f"rect2d_{w_mm:g}x{2 * w_mm:g}mm_seed{s}.nc"
            try:
                a = load(shipped_path(name))
            except (FileNotFoundError, OSError, ValueError):
                a = cached_beam(args.assembly_dir, w_mm * 1e-3, 2 * w_mm * 1e-3, s)
            made = time.perf_counter() - t
            ds = uniaxial(a, mode="compression", beta=math.inf, material=material,
                          strengths=strengths, seed=s, loading=loading)
            row = {"width_mm": w_mm, "seed": s, "particles": int(a.n_particles),
                   "ucs_mpa": float(ds.attrs["peak_stress_pa"]) / 1e6,
                   "e_gpa": float(ds.attrs["young_modulus_pa"]) / 1e9,
                   "nu": float(ds.attrs["poisson_ratio"]),
                   "first_crack_fraction": first_crack_fraction(ds),
                   "first_cracks": first_cracks(ds, a),
                   "stopped_by": str(ds.attrs.get("stopped_by", "")),
                   "specimen_s": made, "test_s": time.perf_counter() - t - made}
            rows.append(row)
            print(f"W {w_mm:g} mm seed {s} ({row['particles']} disks): sigma_c "
                  f"{row['ucs_mpa']:.2f} MPa, E' {row['e_gpa']:.2f} GPa, first break at "
                  f"{row['first_crack_fraction']:.2f} of the peak ({row['stopped_by']}; "
                  f"specimen {made:.0f} s, test {row['test_s']:.0f} s)", flush=True)
        v = np.array([r["ucs_mpa"] for r in rows if r["width_mm"] == w_mm])
        fc = np.array([r["first_crack_fraction"] for r in rows if r["width_mm"] == w_mm])
        summary.append({"width_mm": w_mm, "ucs_mean_mpa": float(v.mean()),
                        "ucs_std_mpa": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                        "first_crack_fraction_mean": float(np.nanmean(fc))})
        print(f"W {w_mm:g} mm: sigma_c {v.mean():.2f} ± {summary[-1]['ucs_std_mpa']:.2f} MPa "
              f"over {v.size} seeds", flush=True)
        write_json({"rows": rows, "summary": summary, "wall_time_s": time.perf_counter() - t0,
                    "assembly_dir": args.assembly_dir, "velocity_mps": loading.velocity,
                    "density_scale": loading.density_scale}, args.json)


if __name__ == "__main__":
    main()
