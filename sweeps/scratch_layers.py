"""Section 5.6's layered scratch samples: cuts of the S1 prism with a middle layer of Table
5.7's hard or soft material against the homogeneous cut on the same prism and seed, and the
comparisons the thesis makes (§5.6.2, §5.7.2):

* the mean F_h over 10–80 mm, layered against homogeneous (the thesis: about 10 % between S1
  and the soft layer of t = 20 mm, 2 % at t = 8 mm);
* where the layer shows: the relative difference of the mean F_h in 10 mm bins of s (the
  thesis: little influence below s = 20 and above 50 mm, a transition zone 20–40 mm);
* the valley of the low-passed F_h in 10–70 mm (dip and length, :mod:`jaxdem.analysis
  .force_signal`; the thesis: both linear in t, Fig. 5.31).

    taskset -c 1 python sweeps/scratch_layers.py \\
        --prism specimens/prism3d_L100xW25xH50mm_seed0.nc \\
        --baseline results/scratch_S1_L_d10_w25_v5.nc --layers soft:20,hard:20 \\
        --out-dir results/scratch_layers --json results/scratch_layers.json

Every cut is the default ``jaxdem scratch`` (L cutter, d = 10 mm, w = W, 5 m/s, S1) with the
layer added; ``--baseline`` reuses a homogeneous cut of the same prism and seed (else it is
run first). Each cut's dataset is written to ``--out-dir`` as it finishes, and the JSON
(atomically) after each, so a stopped series keeps what it finished; cuts found in
``--out-dir`` are read, not rerun.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

BINS_M = np.arange(0.0, 0.0801, 0.01)  # 10 mm bins of the cutting distance over 0–80 mm


def bin_means(ds) -> list[float]:
    """Mean F_h [N] over each 10 mm bin of s in 0–80 mm (NaN where a bin has no record)."""
    from jaxdem.analysis.cutting import window_mean

    s, f = ds["distance"].values, ds["force_h"].values
    return [window_mean(s, f, (lo, hi)) for lo, hi in zip(BINS_M[:-1], BINS_M[1:],
                                                          strict=True)]


def summary(ds) -> dict:
    """The read-outs compared: the window means of §5.3 and §5.6, the 10 mm bin means, the
    valley (layered cuts), the run."""
    at = ds.attrs
    out = dict(mean_force_h_10_70_n=float(at["mean_force_h_5_3_n"]),
               mean_force_h_10_80_n=float(at["mean_force_h_5_6_n"]),
               specific_energy_10_70_pa=float(at["specific_energy_5_3_pa"]),
               bin_mean_force_h_n=bin_means(ds), cut_distance_m=float(at["cut_distance_m"]),
               steps=int(at["steps"]), wall_time_s=float(at["wall_time_s"]),
               n_broken_end=int(ds["n_broken"].values[-1]))
    if "layer_material" in at and not np.isfinite(float(at["valley_dip_n"])):
        # a cut written before the read-out filtered the window alone (the ramp made the
        # whole record non-uniform in s, so the valley came out NaN): read it again
        from jaxdem.analysis import force_signal

        s, f = ds["distance"].values, ds["force_h"].values
        m = (s >= 0.010) & (s <= 0.070)
        try:
            v = force_signal.valley(s[m], f[m], (0.010, 0.070), float(at["valley_cutoff_m"]))
            at = dict(at, valley_dip_n=v["dip"], valley_length_m=v["length"],
                      valley_bottom_m=v["points"][1][0])
        except ValueError:
            pass
    if "layer_material" in at:
        out.update({k: (float(at[k]) if k != "layer_material" else str(at[k]))
                    for k in ("layer_material", "layer_lo_m", "layer_hi_m",
                              "layer_stiffness_factor", "valley_dip_n", "valley_length_m",
                              "valley_bottom_m", "valley_cutoff_m")},
                   n_layer_particles=int(at["n_layer_particles"]),
                   n_layer_bonds=int(at["n_layer_bonds"]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--prism", required=True, help="the prism (netCDF)")
    ap.add_argument("--baseline", default=None,
                    help="a homogeneous cut of this prism and seed (netCDF); else it is run")
    ap.add_argument("--layers", default="soft:20,hard:20",
                    help="material:thickness_mm, comma-separated")
    ap.add_argument("--centre-mm", type=float, default=None, help="layer centre (default L/2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--distance-mm", type=float, default=None,
                    help="cutting distance (default 0.8 L, as jaxdem scratch)")
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--json", required=True)
    args = ap.parse_args()
    layers = []
    for item in args.layers.split(","):
        name, t = item.split(":")
        if name not in ("hard", "soft") or not 0 < float(t) < 100:
            ap.error(f"--layers: {item!r} is not material:thickness_mm (hard or soft, "
                     "thickness in (0, 100) mm)")
        layers.append((name, float(t)))

    import xarray as xr

    from jaxdem.common.netcdf import write_netcdf
    from jaxdem.labtests.scratch import scratch
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.layer import Layer

    a = load(args.prism)
    length = float(a.info.get("length_m", a.bounds()[1][0]))
    centre = 0.5 * length if args.centre_mm is None else args.centre_mm * 1e-3
    distance = None if args.distance_mm is None else args.distance_mm * 1e-3
    os.makedirs(args.out_dir, exist_ok=True)

    def cut(path: str, **layer):
        if os.path.exists(path):
            with xr.open_dataset(path) as ds:
                return ds.load()
        t0 = time.perf_counter()
        ds = scratch(a, seed=args.seed, progress=True, distance=distance, **layer)
        print(f"{os.path.basename(path)}: {time.perf_counter() - t0:.0f} s", flush=True)
        write_netcdf(ds, path)
        return ds

    base = cut(args.baseline or os.path.join(args.out_dir, f"homogeneous_seed{args.seed}.nc"))
    rows = {"homogeneous": summary(base)}
    ref = rows["homogeneous"]

    def write() -> None:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(dict(prism=args.prism, seed=args.seed, centre_m=centre,
                           bins_m=BINS_M.tolist(), cuts=rows), fh, indent=1)
        os.replace(tmp, args.json)

    for name, t in layers:
        ds = cut(os.path.join(args.out_dir, f"{name}_t{t:g}mm_seed{args.seed}.nc"),
                 layer=Layer.centred(centre, t * 1e-3), layer_material=name)
        row = summary(ds)
        row["vs_homogeneous_10_80"] = row["mean_force_h_10_80_n"] / \
            ref["mean_force_h_10_80_n"] - 1
        row["bin_vs_homogeneous"] = [x / y - 1 for x, y in zip(
            row["bin_mean_force_h_n"], ref["bin_mean_force_h_n"], strict=True)]
        rows[f"{name}_t{t:g}mm"] = row
        write()
        print(json.dumps({f"{name}_t{t:g}mm": row}, default=float), flush=True)
    write()


if __name__ == "__main__":
    main()
