"""Full-size scratch cuts compared over one stretch of the cutting distance (§5.3): the mean
F_h and F_v of each cut over a window (default 10–35 mm, what a 35 mm cut holds; the read-
out's own :func:`jaxdem.analysis.cutting.window_mean`; NaN for a cut that ends inside the
window), its speed, cutter stiffness factor,
contact convention, seed, time step, steps and wall time, and the thesis' mean F_h at that
speed (over 10–70 mm).

    python sweeps/scratch_short_cuts.py results/scratch_S1_L_d10_w25_v5.nc \\
        results/scratch_velocity/*.nc --window-mm 10,35 \\
        --json results/scratch_short_cuts_10-35mm.json
"""

from __future__ import annotations

import argparse
import json
import math
import os

from scratch_velocity import THESIS  # §5.3: mean F_h over 10–70 mm [kN] by V_x (run from sweeps/)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cuts", nargs="+", help="scratch result files")
    ap.add_argument("--window-mm", default="10,35")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    import xarray as xr

    from jaxdem.analysis.cutting import window_mean

    lo, hi = (float(v) * 1e-3 for v in args.window_mm.split(","))
    rows = []
    for path in args.cuts:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        at = ds.attrs
        s = ds.distance.values
        v = float(at["cutter_velocity_m_s"])
        short = float(at["cut_distance_m"]) < hi - 1e-9  # the cut ends inside the window
        rows.append(dict(
            file=os.path.basename(path), speed_m_s=v, cutter_kn_factor=at["cutter_kn_factor"],
            contact_3d=at["material_contact_3d"], seed=int(at["seed"]),
            cut_distance_mm=float(at["cut_distance_m"]) * 1e3, dt_s=float(at["dt_s"]),
            steps=int(at["steps"]), wall_time_s=float(at["wall_time_s"]),
            mean_force_h_kn=math.nan if short else window_mean(s, ds.force_h.values,
                                                               (lo, hi)) / 1e3,
            mean_force_v_kn=math.nan if short else window_mean(s, ds.force_v.values,
                                                               (lo, hi)) / 1e3,
            thesis_mean_force_h_kn_10_70=THESIS[v][0] if v in THESIS else None))
        r = rows[-1]
        print(f"{r['file']}: V {v:g} m/s, cutter x{r['cutter_kn_factor']:g}, "
              f"{r['contact_3d']}, seed {r['seed']}: F_h {r['mean_force_h_kn']:.2f} kN, F_v "
              f"{r['mean_force_v_kn']:.2f} kN over {lo * 1e3:g}-{hi * 1e3:g} mm; dt "
              f"{r['dt_s']:.3g} s, {r['steps']} steps, {r['wall_time_s']:.0f} s "
              f"(thesis F_h over 10-70 mm: {r['thesis_mean_force_h_kn_10_70']})")
    if args.json:
        tmp = args.json + ".partial"
        with open(tmp, "w") as f:
            json.dump(dict(window_mm=[lo * 1e3, hi * 1e3], rows=rows), f, indent=1)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
