"""Section A.5's eccentric notch in 2D: where the beam cracks, read from the result files of

    for g in "1 6 24.222" "2 12 24.222" "3 12 48.444"; do set -- $g
      taskset -c 1 jaxdem notched-beam --dim 2 --crack-mm $2 --notch-width-mm 4 \\
        --notch-offset-mm $3 --force-balance 0.05 --assembly-dir specimens --out ecc_g$1.nc
    done
    python sweeps/eccentric_notch_2d.py ecc_g1.nc ecc_g2.nc ecc_g3.nc --json summary.json

(the groups (η, ζ) = (0.1, 0.33), (0.2, 0.33), (0.2, 0.66) of the text on the 160 × 60 mm
beam, S = 146.8 mm: a = η H with H = 60 mm, s = ζ S/2). Per file: the peak, the broken
bonds (tensile, shear) and where they lie: within 10 mm of the notch tip, within 10 mm of the
loading point (top, mid-span), within 5 mm of the straight path from the tip to the loading
point (a mixed-mode crack), and their spread in x about mid-span; the zone grown from the
notch tip at the peak in grains; the cylinder's mean speed over its nominal one (what the
force balance left of it). Prints one line per file and writes the JSON (atomically).
"""

from __future__ import annotations

import argparse

import numpy as np

NEAR = 10e-3  # [m] "near" the notch tip or the loading point
PATH = 5e-3  # [m] half-width of the tip-to-load path


def summary(path: str) -> dict:
    """The crack locations and read-outs of one notched-beam result file."""
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as f:
        ds = f.load()
    at = ds.attrs
    xc, a, y0 = at["crack_x_m"], at["crack_depth_m"], at["mouth_y_m"]
    xm = xc - at["notch_offset_m"]  # mid-span, under the cylinder
    top = y0 + at["depth_m"]
    pos = ds.crack_position.values.reshape(ds.sizes["crack"], -1)[:, :2]
    mode = ds.crack_mode.values
    tip, load_pt = np.array([xc, y0 + a]), np.array([xm, top])
    d = load_pt - tip
    t = np.clip(((pos - tip) @ d) / (d @ d), 0.0, 1.0)
    on_path = np.linalg.norm(pos - (tip + t[:, None] * d), axis=1) < PATH
    steps = ds.step.values
    nominal = at["load_velocity_m_s"] * at["dt_s"] * (steps[-1] - 0.5 * at["ramp_steps"])
    x_rel = (pos[:, 0] - xm) * 1e3
    return dict(
        file=path, notch_offset_mm=at["notch_offset_m"] * 1e3, notch_depth_mm=a * 1e3,
        peak_kn_per_m=at["peak_load_n_per_m"] / 1e3, cmod_at_peak_um=at["cmod_at_peak_m"] * 1e6,
        peak_step=int(steps[at["peak_index"]]), steps=int(at["steps"]),
        n_cracks=int(len(mode)), tensile=int(np.sum(mode == 1)), shear=int(np.sum(mode == 2)),
        near_notch_tip=int(np.sum(np.linalg.norm(pos - tip, axis=1) < NEAR)),
        near_loading_point=int(np.sum(np.linalg.norm(pos - load_pt, axis=1) < NEAR)),
        on_tip_to_load_path=int(on_path.sum()),
        crack_x_from_mid_span_mm=[float(v) for v in np.percentile(x_rel, [0, 50, 100])]
        if len(x_rel) else None,
        zone_events_at_peak=int(at["peak_zone_n_events"]),
        zone_width_grains=at["peak_zone_width_m"] / at["grain_m"],
        particles=int(at["n_particles"]), stopped_by=at["stopped_by"],
        mean_speed_over_nominal=float(ds.deflection.values[-1] / nominal))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="jaxdem notched-beam result files")
    ap.add_argument("--json", default=None, help="write the summaries here (atomically)")
    args = ap.parse_args()
    rows = [summary(p) for p in args.results]
    for r in rows:
        print(r)
    if args.json:
        from jaxdem.bench.throughput import write_json

        write_json(rows, args.json)


if __name__ == "__main__":
    main()
