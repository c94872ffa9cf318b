"""The size effect of a `jaxdem sweep bending` dataset (issue 20): the nominal strength sigma_n
against D per kind, lambda and beta, the fit of Bazant's size-effect law
sigma_n = B f_t / sqrt(1 + D/D0) (the law Chapter I cites, [10, 11, 12]; Chapter IV states its
trends in words and fits no law) and the decreases Section 4.4 states (about 50 % over
D = 60-160 mm at lambda = 0.8, about 25 % over S = 160-300 mm, D = 50-93.75 mm, at
lambda = 1.6), set against the measured decrease and the fitted law's over those ranges.

    python sweeps/bending_size_effect_fit.py SWEEP.nc [SWEEP.nc ...] [--json OUT.json]
        [--png OUT.png]

Prints one line per size and per fit; writes the figures to --json and a figure of sigma_n
against D with the fits to --png when given.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import xarray as xr

from jaxdem.analysis.size_effect import bazant, fit_bazant

# Section 4.4's statements: (lambda, D from [m], D to [m], the stated relative decrease)
THESIS_3PB = {0.8: (0.060, 0.160, 0.50), 1.6: (0.050, 0.09375, 0.25)}


def series(ds) -> list[dict]:
    """One entry per (kind, beta) of a sweep dataset: sigma_n per D (mean and standard
    deviation over the seeds, [Pa]), the measured relative change from the smallest to the
    largest D, the Bazant fit, and for 3PB the thesis' stated decrease against the fit's
    over the thesis' range."""
    lam = float(ds.attrs.get("layout_lambda", math.nan))
    out = []
    for kind in ds.kind.values:
        for beta in ds.beta.values:
            sel = ds.sel(kind=kind, beta=beta)
            s = sel.nominal_strength.values  # [depth, seed]
            d = sel.depth.values
            mean = np.nanmean(s, axis=1)
            std = np.nanstd(s, axis=1)
            dd = np.repeat(d, s.shape[1])
            fit = fit_bazant(dd, s.ravel())
            e = dict(kind=str(kind), beta=float(beta), lam=lam,
                     depth_m=d.tolist(), sigma_n_mean_pa=mean.tolist(),
                     sigma_n_std_pa=std.tolist(), n_seeds=int(s.shape[1]),
                     span_m=np.nanmean(sel.span.values, axis=1).tolist(),
                     n_particles=np.nanmean(sel.n_particles.values, axis=1).tolist(),
                     n_broken_at_peak=np.nanmean(sel.n_broken_at_peak.values, 1).tolist(),
                     n_shear_at_peak=np.nanmean(sel.n_shear_at_peak.values, 1).tolist(),
                     stopped_by=[list(map(str, r)) for r in sel.stopped_by.values],
                     measured_change=float(mean[-1] / mean[0] - 1.0), fit=fit)
            if str(kind) == "3pb-rebar" and lam in THESIS_3PB:
                d1, d2, stated = THESIS_3PB[lam]
                law = (float(bazant(d2, fit["bft_pa"], fit["d0_m"]) /
                             bazant(d1, fit["bft_pa"], fit["d0_m"]) - 1.0)
                       if math.isfinite(fit["d0_m"]) else math.nan)
                inside = d.min() <= d1 and d2 <= d.max()
                e["thesis"] = dict(d_from_m=d1, d_to_m=d2, stated_change=-stated,
                                   fitted_law_change=law,
                                   range="interpolated" if inside else "extrapolated",
                                   lefm_limit_change=float(math.sqrt(d1 / d2) - 1.0))
            out.append(e)
    return out


SCALAR_VARIABLES = ("nominal_strength", "span", "n_particles", "n_broken_at_peak",
                    "n_shear_at_peak", "stopped_by")


def grouped(paths: list[str]) -> list[tuple[list[str], object]]:
    """The sweeps' per-member read-outs (:data:`SCALAR_VARIABLES`), the files of one layout
    (lambda, kinds, depths, betas) and other seeds joined along ``seed``."""
    groups: dict[tuple, list] = {}
    for path in paths:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds = ds.load()
        key = (float(ds.attrs.get("layout_lambda", math.nan)), tuple(ds.kind.values),
               tuple(ds.depth.values), tuple(ds.beta.values))
        groups.setdefault(key, []).append((path, ds[list(SCALAR_VARIABLES)]
                                           .assign_attrs(ds.attrs)))
    out = []
    for items in groups.values():
        ds = xr.concat([d for _, d in items], dim="seed") if len(items) > 1 else items[0][1]
        if len(set(ds.seed.values.tolist())) != ds.sizes["seed"]:
            raise SystemExit(f"{', '.join(p for p, _ in items)}: one seed in two files")
        out.append(([p for p, _ in items], ds.sortby("seed")))
    return out


def _print(e: dict) -> None:
    head = f"{e['kind']} lambda={e['lam']:g} beta={e['beta']:g}"
    for d, m, s, n, sp in zip(e["depth_m"], e["sigma_n_mean_pa"], e["sigma_n_std_pa"],
                              e["n_particles"], e["span_m"], strict=True):
        print(f"{head} D={d * 1e3:g} mm S={sp * 1e3:.4g} mm ({n:.0f} particles): sigma_n "
              f"{m / 1e6:.3f} MPa (std {s / 1e6:.3f} over {e['n_seeds']} seed(s))")
    f = e["fit"]
    print(f"{head}: measured change D={e['depth_m'][0] * 1e3:g} -> "
          f"{e['depth_m'][-1] * 1e3:g} mm {100 * e['measured_change']:+.1f} %; Bazant fit "
          f"B f_t = {f['bft_pa'] / 1e6:.3f} MPa, D0 = {f['d0_m'] * 1e3:.4g} mm, rms "
          f"{f['rms_pa'] / 1e6:.3f} MPa" + {
              1: " (D0 at its upper bound: no size effect resolved)",
              -1: " (D0 at its lower bound: the points fall at least as fast as the LEFM "
                  "limit D^-1/2)", 0: ""}[f["bounded"]])
    t = e.get("thesis")
    if t:
        print(f"{head}: thesis Section 4.4 D={t['d_from_m'] * 1e3:g} -> "
              f"{t['d_to_m'] * 1e3:g} mm about {100 * t['stated_change']:+.0f} %; the fitted "
              f"law there {100 * t['fitted_law_change']:+.1f} % ({t['range']}); the LEFM "
              f"limit D^-1/2 there {100 * t['lefm_limit_change']:+.1f} %")


def _figure(entries: list[dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.6))
    for e in entries:
        d = np.array(e["depth_m"]) * 1e3
        m = np.array(e["sigma_n_mean_pa"]) / 1e6
        s = np.array(e["sigma_n_std_pa"]) / 1e6
        lab = f"{e['kind']} $\\lambda$={e['lam']:g}"
        h = ax.errorbar(d, m, yerr=s if e["n_seeds"] > 1 else None, marker="o", ls="",
                        label=lab)
        f = e["fit"]
        if math.isfinite(f["d0_m"]):
            x = np.linspace(d.min(), d.max(), 100)
            ax.plot(x, bazant(x * 1e-3, f["bft_pa"], f["d0_m"]) / 1e6,
                    color=h[0].get_color(), lw=1,
                    label=f"Bažant fit, $D_0$ = {f['d0_m'] * 1e3:.3g} mm")
    ax.set_xlabel("D (mm)")
    ax.set_ylabel(r"$\sigma_n$ (MPa)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=150)


def main() -> None:
    """Print (and write) the size effect of the sweeps given."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweeps", nargs="+")
    p.add_argument("--json")
    p.add_argument("--png")
    a = p.parse_args()
    entries = []
    for paths, ds in grouped(a.sweeps):
        for e in series(ds):
            e["files"] = paths
            entries.append(e)
            _print(e)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(entries, f, indent=1)
    if a.png:
        _figure(entries, a.png)


if __name__ == "__main__":
    main()
