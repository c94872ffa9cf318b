"""The intact four-point series (thesis Section 4.5.2) read from `jaxdem sweep bending --kind
4pb` datasets: the nominal strength P/D per depth, load width and seed, its mean and spread
over the seeds, and where the bonds broken by the peak lie (over the bottom-left or top-right
outer support, within 0.3 D of the beam's end, or between them); the variant without the
outer supports (`--no-outer-supports`) is told apart (`outer_supports`), and so is a member
whose load fell away with too few bonds broken for a fracture (`lost`,
`jaxdem.labtests.bending.lost_without_fracture`, read off the histories).

    python sweeps/fourpoint_series.py results/bending_4pb_*.nc --json out.json

Prints a markdown table; ``--json`` writes the same figures.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile

import numpy as np
import xarray as xr

from jaxdem.labtests.bending import lost_without_fracture
from jaxdem.studies.bending_sweep import MADE_MEAN_DIAMETER

END_REGION = 0.3  # [D] how far from a beam end a crack counts as the outer support's


def members(path: str) -> list[dict]:
    """One row per member of the dataset at ``path``."""
    out = []
    with xr.open_dataset(path) as ds:
        w = float(ds.attrs["layout_load_width_m"])
        outer = bool(ds.attrs.get("layout_outer_supports", 1))
        fraction = float(ds.attrs["stop_fraction"])
        for d in ds.depth.values:
            for b in ds.beta.values:
                for s in ds.seed.values:
                    m = ds.sel(kind="4pb", depth=d, beta=b, seed=s)
                    load = np.asarray(m["load"])
                    ok = np.isfinite(load)
                    if not ok.any():
                        continue
                    k = int(np.nanargmax(load))
                    peak_step = int(np.asarray(m.step)[k])
                    step = np.asarray(m.crack_step)
                    pos = np.asarray(m.crack_position)[:, 0]
                    by_peak = (step >= 0) & (step <= peak_step)
                    length = float(m.length)
                    x = pos[by_peak]  # the beam's left end is at x = 0
                    out.append(dict(
                        file=os.path.basename(path), depth_mm=1e3 * float(d),
                        load_width_mm=1e3 * w, outer_supports=outer, beta=float(b),
                        seed=int(s),
                        nominal_strength_mpa=1e-6 * float(m.nominal_strength),
                        n_broken_at_peak=int(by_peak.sum()),
                        **_regions(x, length, float(d)),
                        lost=lost_without_fracture(load, int(np.nanmax(m.n_broken)),
                                                   float(m.measured_depth),
                                                   MADE_MEAN_DIAMETER, fraction),
                        steps=int(m.steps), stopped_by=str(m.stopped_by.values)))
    return out


def _regions(x: np.ndarray, length: float, depth: float) -> dict:
    """Counts of crack positions ``x`` [m] (from the beam's left end) over the bottom-left
    outer support, over the top-right one, and between."""
    lo = x < END_REGION * depth
    hi = x > length - END_REGION * depth
    return dict(left_outer=int(lo.sum()), right_outer=int(hi.sum()),
                between=int((~lo & ~hi).sum()))


def table(rows: list[dict]) -> str:
    """The members and, per depth and width, the seeds' mean and standard deviation."""
    lines = ["| w (mm) | outer supports | D (mm) | β | seed | σ_n (MPa) | broken by the "
             "peak: left outer / between / right outer | lost its load without fracture |",
             "|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=_key):
        lines.append(f"| {r['load_width_mm']:.0f} | {_yes(r['outer_supports'])} | "
                     f"{r['depth_mm']:.0f} | {r['beta']:g} | "
                     f"{r['seed']} | {r['nominal_strength_mpa']:.2f} | {r['left_outer']} / "
                     f"{r['between']} / {r['right_outer']} | {_yes(r['lost'])} |")
    lines += ["", "| w (mm) | outer supports | β | D (mm) | seeds | mean σ_n (MPa) | s.d. | "
              "left out: lost their load without fracture |",
              "|---|---|---|---|---|---|---|---|"]
    for key, v in sorted(summary(rows).items(), key=lambda kv: (kv[0][0], not kv[0][1],
                                                                 *kv[0][2:])):
        lines.append(f"| {key[0]:.0f} | {_yes(key[1])} | {key[2]:g} | {key[3]:.0f} | "
                     f"{v['seeds']} | {v['mean']:.2f} | {v['sd']:.2f} | {v['lost']} |")
    return "\n".join(lines)


def _key(r: dict) -> tuple:
    return r["load_width_mm"], not r["outer_supports"], r["beta"], r["depth_mm"], r["seed"]


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def summary(rows: list[dict]) -> dict:
    """Mean and sample standard deviation of σ_n per (w, outer supports, β, D) [MPa] over
    the members that did not lose their load without fracture (``lost``: how many did)."""
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["load_width_mm"], r["outer_supports"], r["beta"],
                           r["depth_mm"]), []).append(r)
    out = {}
    for k, g in groups.items():
        v = [r["nominal_strength_mpa"] for r in g if not r["lost"]]
        out[k] = dict(seeds=len(v), lost=len(g) - len(v),
                      mean=float(np.mean(v)) if v else float("nan"),
                      sd=float(np.std(v, ddof=1)) if len(v) > 1 else float("nan"))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    rows = [r for f in a.files for r in members(f)]
    print(table(rows))
    if a.json:
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(a.json)) or ".",
                                   suffix=".partial")
        with os.fdopen(fd, "w") as fh:
            json.dump(dict(rows=rows, summary=[dict(load_width_mm=k[0], outer_supports=k[1],
                                                    beta=k[2], depth_mm=k[3], **v)
                                               for k, v in sorted(summary(rows).items())]),
                      fh, indent=1)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
