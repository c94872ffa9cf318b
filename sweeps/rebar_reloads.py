"""How long the load of a rebar beam stays down before it reloads: for every fall of the
load below a fraction of its running peak in `jaxdem sweep bending --kind 3pb-rebar`
datasets, the peak it fell from, the lowest load of the fall, and the further deflection
until the load came back above that peak (or the run ended), in units of the deflection at
that peak. A stop rule that waits a fixed multiple of that deflection can only tell a kink
the rebar bridges from the collapse if every recovery is shorter than its window.

    python sweeps/rebar_reloads.py results/bending_3pb_*_stop0.3.nc [--fraction 0.7]

Prints one line per member with its falls.
"""

from __future__ import annotations

import argparse

import numpy as np
import xarray as xr


def falls(load: np.ndarray, deflection: np.ndarray, fraction: float) -> list[dict]:
    """The falls below ``fraction`` of the running peak of one load history.

    Args:
        load: [records] the stripe's load [N/m] (NaN past the run's end).
        deflection: [records] its deflection [m].
        fraction: of the running peak.

    Returns:
        [dict(peak_n_per_m, deflection_at_peak_m, lowest_n_per_m, length_over_peak_deflection,
        recovered)] in order.
    """
    ok = np.isfinite(load)
    p, u = load[ok], deflection[ok]
    run = np.maximum.accumulate(p)
    out, i = [], 0
    while i < len(p):
        if p[i] < fraction * run[i]:
            k = int(np.argmax(p[:i + 1]))
            j = i
            while j < len(p) and p[j] < run[i]:
                j += 1
            end = min(j, len(p) - 1)
            out.append(dict(peak_n_per_m=float(run[i]), deflection_at_peak_m=float(u[k]),
                            lowest_n_per_m=float(p[i:j].min()) if j > i else float(p[i]),
                            length_over_peak_deflection=float((u[end] - u[i]) / u[k]),
                            recovered=bool(j < len(p))))
            i = j
        i += 1
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--fraction", type=float, default=0.7)
    a = ap.parse_args()
    for path in a.files:
        with xr.open_dataset(path) as ds:
            lam = float(ds.attrs.get("layout_lambda", np.nan))
            for d in ds.depth.values:
                for s in ds.seed.values:
                    m = ds.sel(kind="3pb-rebar", depth=d, seed=s).isel(beta=0)
                    ev = falls(np.asarray(m["load"]), np.asarray(m["deflection"]), a.fraction)
                    text = "; ".join(
                        f"{e['peak_n_per_m'] / 1e3:.0f} -> {e['lowest_n_per_m'] / 1e3:.0f} kN/m "
                        f"over {e['length_over_peak_deflection']:.2f} u_peak "
                        f"({'reloaded' if e['recovered'] else 'to the end'})" for e in ev)
                    print(f"lambda {lam:g} D {1e3 * float(d):g} mm seed {int(s)}: peak "
                          f"{float(np.nanmax(m['load'])) / 1e3:.0f} kN/m; falls: {text}")


if __name__ == "__main__":
    main()
