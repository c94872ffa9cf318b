"""The upper-bound limit analysis of Section 3.5 (Eqs. 15–25) on a β = ∞ Brazilian size series
(issue 18 §5): reads map files of ``jaxdem sweep brazilian``, fits σ^B = a/D + B to the BTS of
every β = ∞ member, measures each member's wedge size from its crack map up to its peak, and
prints one JSON line per map (docs/limit_analysis.md).

    python sweeps/limit_analysis.py results/brazilian_map_round_v0.6_seeds012.nc \
        results/brazilian_map_genesis_thesis.nc

The material: σ̄_c = 65.8 MPa and σ̄_t = 17.77 MPa, the model's UCS and UTS at β = ∞ (the
mean of three genesis 60 × 120 mm specimens, docs/validation.md "Table 2.2 (2D)"; the
previous packings gave 14.02 MPa, reported beside it), and φ = 37.99°, the only equivalent
Mohr–Coulomb friction angle jaxdem measured (β = 0.1, seed 0, docs/validation.md "Confined
tests and the failure envelope (Table 2.4)"; the thesis has 42.88°). θ = π/4 + φ/2.

The disk's centre is not stored in a map. It is taken from the member's whole crack cloud:
y_c = the midpoint of its y range (at β = ∞ the cracks reach to within one particle of both
walls, which lie at y_c ± D/2), x_c = the median of its x (the cracks gather on the loading
axis). The sweep's disks are built centred at (D/2, D/2) (``--centre construction`` uses
that point instead); the JSON reports the estimate's offset from it.

The record of the peak is the argmax of ``nominal_stress``; its step is the map's ``step``
variable where the map has one, else (record index + 1) · ``record_every`` (the recorder's
first record is at step ``record_every``; the script checks that the last record's step is
the member's ``steps``).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import xarray as xr

from jaxdem.analysis.limit_analysis import fit_size_series, passive_theta, wedge_size

SIGMA_C = 65.8e6  # [Pa] UCS at β = ∞, docs/validation.md "Table 2.2 (2D)" (genesis packings)
SIGMA_T = 17.77e6  # [Pa] UTS at β = ∞, same table
SIGMA_T_OLD = 14.02e6  # [Pa] UTS at β = ∞ on the previous packings (same section)
PHI_DEG = 37.99  # [deg] jaxdem's envelope, β = 0.1 (docs/validation.md, Table 2.4 section)


def _centre(pos: np.ndarray) -> np.ndarray:
    """The disk centre estimated from a member's crack cloud (see the module docstring)."""
    return np.array([float(np.median(pos[:, 0])),
                     0.5 * float(pos[:, 1].min() + pos[:, 1].max())])


def _peak_step(m, record_every: int) -> tuple[int, int]:
    """(record index, step) of the member's peak nominal stress."""
    ns = m["nominal_stress"].values
    k = int(np.nanargmax(ns))
    if "step" in m.data_vars:
        return k, int(m["step"].values[k])
    n_rec = int(np.isfinite(ns).sum())
    if "steps" in m.data_vars and np.isfinite(m["steps"].values):
        if n_rec * record_every != int(m["steps"].values):
            raise ValueError(f"{n_rec} records x {record_every} != steps {m['steps'].values}")
    return k, (k + 1) * record_every


def analyse(path: str, beta: float, strength: str, sigma_c: float, sigma_t: float,
            phi: float, band: float, quantile: float, centre: str = "cracks") -> dict:
    ds = xr.open_dataset(path)
    if beta not in ds["beta"].values:
        raise SystemExit(f"{path}: no beta = {beta} in the map")
    sub = ds.sel(beta=beta)
    rec_every = int(ds.attrs["record_every"])
    theta = passive_theta(phi)
    d_all, s_all, members = [], [], []
    for d in sub["diameter"].values:
        for seed in sub["seed"].values:
            m = sub.sel(diameter=d, seed=seed)
            s = float(m[strength].values)
            if not np.isfinite(s):
                continue
            d_all.append(float(d))
            s_all.append(s)
            st = m["crack_step"].values
            pos = m["crack_position"].values[:, :2]
            ok = (st >= 0) & np.all(np.isfinite(pos), axis=1)
            k, peak = _peak_step(m, rec_every)
            row = dict(diameter_mm=round(float(d) * 1e3, 3), seed=int(seed),
                       bts_mpa=s / 1e6, scenario=str(m["scenario"].values),
                       peak_record=k, peak_step=peak, n_cracks=int(ok.sum()),
                       n_cracks_at_peak=int(np.sum(ok & (st <= peak))))
            if ok.sum() >= 2:
                c = _centre(pos[ok]) if centre == "cracks" else np.full(2, 0.5 * float(d))
                w = wedge_size(pos[ok], st[ok], c, float(d), peak, band=band,
                               quantile=quantile, theta=theta)
                row.update(centre_offset_mm=[round(float(v) * 1e3, 2) for v in c - 0.5 * d],
                           depth_mm=w["depth"] * 1e3, depth_bottom_mm=w["depth_bottom"] * 1e3,
                           depth_top_mm=w["depth_top"] * 1e3, l_mm=w["l"] * 1e3,
                           n_bottom=w["n_bottom"], n_top=w["n_top"])
            members.append(row)
    f = fit_size_series(d_all, s_all, sigma_c=sigma_c, sigma_t=sigma_t, phi=phi)
    per_size = []
    for i, d in enumerate(f["diameters"]):
        rows = [r for r in members if r["diameter_mm"] == round(d * 1e3, 3)]
        ls = np.array([r.get("l_mm", math.nan) for r in rows])
        hs = np.array([r.get("depth_mm", math.nan) for r in rows])
        per_size.append(dict(
            diameter_mm=round(d * 1e3, 3), n=len(rows), bts_mean_mpa=f["bts_mean"][i] / 1e6,
            bts_sd_mpa=f["bts_sd"][i] / 1e6, l_eq24_mm=f["l_per_size"][i] * 1e3,
            l_measured_mm=float(np.nanmean(ls)) if np.isfinite(ls).any()
            else math.nan,
            l_measured_sd_mm=float(np.nanstd(ls, ddof=1)) if np.isfinite(ls).sum() > 1
            else math.nan,
            depth_measured_mm=float(np.nanmean(hs)) if np.isfinite(hs).any() else math.nan,
            l_measured_over_d=float(np.nanmean(ls)) / (d * 1e3) if np.isfinite(ls).any()
            else math.nan))
    lo, hi = f["eq25_range"]
    return dict(
        file=path, beta=beta, strength=strength, packing=ds.attrs.get("packing"),
        centre=centre,
        wall_velocity_m_s=float(ds.attrs.get("wall_velocity_m_s", math.nan)),
        n=f["n"], dof=f["dof"],
        B_mpa=f["B"] / 1e6, B_se_mpa=f["B_se"] / 1e6,
        a_mpa_mm=f["a"] / 1e3, a_se_mpa_mm=f["a_se"] / 1e3,  # [MPa mm] = 1e3 Pa m
        residual_sd_mpa=f["residual_sd"] / 1e6,
        sigma_c_mpa=sigma_c / 1e6, sigma_t_mpa=sigma_t / 1e6, phi_deg=math.degrees(phi),
        theta_deg=math.degrees(theta), A_mpa=f["A"] / 1e6, B_theory_mpa=f["B_theory"] / 1e6,
        l_fit_mm=f["l"] * 1e3, l_fit_se_mm=f["l_se"] * 1e3,
        B_over_sigma_t=f["B_over_sigma_t"], B_over_sigma_t_se=f["B_over_sigma_t_se"],
        B_over_sigma_t_old_packings=f["B"] / SIGMA_T_OLD,
        B_theory_over_sigma_t=f["B_theory_over_sigma_t"],
        eq25_range=[lo, hi], B_in_eq25_range=bool(lo <= f["B_over_sigma_t"] <= hi),
        wedge_definition=(f"{quantile:g} quantile of the depth below each wall of the cracks "
                          f"up to the peak within |x - x_c| < {band:g} D, mean of the two "
                          "walls; l = depth / sin(theta)"),
        per_size=per_size, members=members)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("maps", nargs="+")
    p.add_argument("--beta", type=float, default=math.inf)
    p.add_argument("--strength", default="bts_peak",
                   help="the map variable fitted (bts_peak, bts_nominal, bts_initiation)")
    p.add_argument("--sigma-c-mpa", type=float, default=SIGMA_C / 1e6)
    p.add_argument("--sigma-t-mpa", type=float, default=SIGMA_T / 1e6)
    p.add_argument("--phi-deg", type=float, default=PHI_DEG)
    p.add_argument("--band", type=float, default=0.25, help="band half-width about x_c, in D")
    p.add_argument("--quantile", type=float, default=0.9)
    p.add_argument("--centre", choices=("cracks", "construction"), default="cracks",
                   help="disk centre from the crack cloud, or the sweep disks' (D/2, D/2)")
    a = p.parse_args(argv)
    for path in a.maps:
        out = analyse(path, a.beta, a.strength, a.sigma_c_mpa * 1e6, a.sigma_t_mpa * 1e6,
                      math.radians(a.phi_deg), a.band, a.quantile, a.centre)
        print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()
