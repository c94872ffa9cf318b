"""Figure 2.13: UCS/UTS against β for the 2D 60 × 120 mm specimen, each mode through beta_sweep.

    .venv/bin/python sweeps/fig2_13_strength_ratio.py [--seeds N] [--out FILE.nc]

Reads the shipped specimen ``data/specimens/rect2d_60x120mm_seed0.nc`` and writes the summary
dataset
(peak stresses, E, ν and the strength ratio over mode × β × seed) and a figure next to it.
"""

from __future__ import annotations

import argparse
import math
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
BETAS = [0.015, 0.05, 0.1, 1.0, 3.5, math.inf]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--out", default="fig2_13.nc")
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jaxdem.common.netcdf import write_netcdf
    from jaxdem.plots.figures import save_figure
    from jaxdem.specimens.assembly import load
    from jaxdem.studies.beta_sweep import beta_sweep

    a = load(ROOT / "data" / "specimens" / "rect2d_60x120mm_seed0.nc")
    summary, _ = beta_sweep(a, BETAS, seeds=list(range(args.seeds)), progress=True)
    write_netcdf(summary, args.out)
    ratio = summary.strength_ratio.mean("seed")
    fig, ax = plt.subplots(figsize=(5, 4))
    x = [b if math.isfinite(b) else 1e3 for b in BETAS]
    ax.semilogx(x, ratio.values, "o-")
    ax.set_xlabel("β (∞ drawn at 10³)")
    ax.set_ylabel("UCS / UTS")
    save_figure(fig, str(pathlib.Path(args.out).with_suffix(".png")))
    for b, r in zip(BETAS, ratio.values, strict=True):
        print(f"beta={b:<6} UCS/UTS={r:.2f}")


if __name__ == "__main__":
    main()
