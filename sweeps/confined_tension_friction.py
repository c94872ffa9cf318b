"""Why does the 3D confined tensile strength rise with the lateral compression, where the 2D
one falls (issue 16)? A test of one mechanism: the lateral stress presses the unbonded
contacts together, and their friction then carries part of the axial pull. Confined tension
of one specimen (a 3D cylinder or a 2D rectangle) with the Lac du Bonnet micro-parameters of
Table 2.7 of its dimension (3D: E_c = Ē_c = 78.79 GPa, σ̄_c = 15 MPa, β = 0.045; 2D: 67.59 GPa,
13 MPa, β = 0.03; both k_n/k_s = 4, τ̄_c = 320 MPa), at lateral stresses σ_1 = 0 and 60 MPa,
with the particles' friction μ = 0.5 (the thesis') and μ = 0 (no frictional load path). If
friction carries the rise, it vanishes with μ = 0. A second mechanism: the grips are held
axially while the lateral stress comes up, so the pull starts from an axial compression
(about 2ν σ_1); ``--grips held,free`` also runs each case with the grips left free axially
during the confinement (the pull then starts at zero axial stress).

    taskset -c 0 python sweeps/confined_tension_friction.py \\
        --specimen specimens/cyl3d_25x50mm_r0.8-1.33mm_seed0.nc \\
        --lateral-mpa 0,60 --friction 0.5,0 --grips held,free \
        --json results/confined_tension_friction.json

Each run is ``Uniaxial('tension', σ_1, hold_grips=...)`` with the test's default loading;
the JSON (written atomically after each run) holds the peak axial tension, the axial stress
when the loading began (the preload the held grips took during confinement), what the crack
catalog says of the bonds broken before the peak (how many, and N_d, the bonds softened by
then; the axial tension when the 10th and the 50th broke; the median and 90th percentile of
their normals' angle from the axis, the last coordinate) and the wall time of each run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

MPA, GPA = 1e6, 1e9


def cracks_before_peak(ds) -> dict:
    """What a tension run's crack catalog says of the bonds broken up to the peak: how many
    (and N_d, how many had entered softening by then), the axial tension [MPa] when the 10th
    and the 50th bond of the run broke (NaN if fewer broke), and the median and 90th
    percentile of their normals' angle from the axis [deg]."""
    import numpy as np

    s = -ds["axial_stress"].values  # tension positive
    step, cs = ds.step.values, ds.crack_step.values
    pre = (cs >= 0) & (cs <= int(step[ds.attrs["peak_index"]]))
    order = np.sort(cs[cs >= 0])
    out = dict(n_broken_before_peak=int(pre.sum()),
               n_damaged_at_peak=int(ds["n_damaged"].values[ds.attrs["peak_index"]]))
    for q in (10, 50):
        k = min(int(np.searchsorted(step, order[q - 1])), len(s) - 1) if len(order) >= q \
            else None
        out[f"tension_at_break_{q}_mpa"] = float("nan") if k is None else float(s[k]) / MPA
    axial = ds.crack_normal.values[pre][:, -1]  # the loading axis: z in 3D, y in 2D
    ang = np.degrees(np.arccos(np.clip(np.abs(axial), 0, 1)))
    out.update(crack_angle_median_deg=float(np.median(ang)) if ang.size else None,
               crack_angle_p90_deg=float(np.percentile(ang, 90)) if ang.size else None)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--specimen", "--cylinder", required=True,
                    help="a 3D cylinder or a 2D rectangle (netCDF)")
    ap.add_argument("--lateral-mpa", default="0,60")
    ap.add_argument("--friction", default="0.5,0")
    ap.add_argument("--grips", default="held", help="held, free or held,free")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", required=True)
    args = ap.parse_args()

    import jax

    jax.config.update("jax_enable_x64", True)
    from jaxdem.labtests.runner import run_test
    from jaxdem.labtests.setup import Setup
    from jaxdem.labtests.uniaxial import Uniaxial
    from jaxdem.specimens.assembly import load
    from jaxdem.studies.calibrate import Micro

    a = load(args.specimen)
    e_c, sigma_c, beta = {3: (78.79 * GPA, 15 * MPA, 0.045), 2: (67.59 * GPA, 13 * MPA, 0.03)
                          }[a.dim]  # Table 2.7
    micro = Micro(e_c=e_c, ratio=4.0, sigma_c=sigma_c, tau_c=320 * MPA, beta=beta)
    rows = []
    cases = [(float(mu), float(lat), grips) for mu in args.friction.split(",")
             for lat in args.lateral_mpa.split(",") for grips in args.grips.split(",")
             if not (float(lat) == 0 and grips == "free")]  # no confinement: as 'held'
    for mu, lat, grips in cases:
        t0 = time.perf_counter()
        mat = dataclasses.replace(micro.material(), friction=mu)
        test = Uniaxial("tension", lat * MPA, hold_grips=grips == "held")
        ds = run_test(test, Setup(a, beta=micro.beta, material=mat,
                                  strengths=micro.strengths(), seed=args.seed))
        s = ds["axial_stress"].values
        rows.append(dict(friction=mu, lateral_mpa=lat, grips=grips,
                         peak_tension_mpa=float(ds.attrs["peak_stress_pa"]) / MPA,
                         axial_stress_at_start_mpa=float(s[0]) / MPA,
                         **cracks_before_peak(ds),
                         n_particles=int(a.n_particles), seed=args.seed,
                         wall_time_s=round(time.perf_counter() - t0, 1)))
        print(json.dumps(rows[-1]), flush=True)
        tmp = args.json + ".partial"
        with open(tmp, "w") as f:
            json.dump(dict(specimen=os.path.basename(args.specimen), rows=rows), f, indent=1)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
