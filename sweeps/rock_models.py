"""The thesis' rock models (Section 2.4): Lac du Bonnet granite (2D and 3D) and Berea
sandstone (3D; 2D as well, which the thesis does not have).

Two studies per model and dimension:

* ``thesis``: the thesis' calibrated micro-parameters (Table 2.7, Table 2.9; the rest from
  Table 2.1: k_n/k_s = k̄_n/k̄_s = 4, μ = 0.5, λ̄ = 1) on the new genesis' specimen, three
  bond-strength seeds, against the thesis' macro-properties;
* ``calibrate``: jaxdem.studies.calibrate to the laboratory values of Tables 2.5 and 2.6. The
  tables give no Poisson's ratio, so ν′ is no target and k_n/k_s stays at Table 2.1's 4; β is
  found from UCS/UTS, as the thesis found it for the granite, with τ̄_c = 25 σ̄_c held (the
  thesis' calibrated models keep τ̄_c = 320 MPa, 21–25 σ̄_c, so that the bonds break in
  tension; at calibrate's default 10 σ̄_c the granite's UCS/UTS stayed at 16.3–16.8 for
  β = 0.014–0.05, short of its 26.2: bond shear failure caps the UCS);
* ``envelope``: the failure envelope (confined compression at σ_3 = 0, 10, 20, 40, 60 MPa,
  confined tension at σ_1 = 0, 10, 30, 60 MPa) with the thesis' micro-parameters, bond-strength
  seed 0, and its Hoek–Brown fits, against Tables 2.8 and 2.10 (s = 1 fixed, σ_c fitted).

    taskset -c 1 python sweeps/rock_models.py --model ldb --dim 2 --study thesis \\
        --out results/ldb_2d_thesis.nc

Prints one JSON line of the macro-properties (mean, spread over the seeds) against the
thesis' model and the laboratory ranges, and writes the study's netCDF.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

GPA, MPA = 1e9, 1e6
# the specimens (Table 2.7: 60 x 150 mm in 2D, 40 x 100 mm in 3D; Table 2.9: 40 x 80 mm)
SPECIMEN = {("ldb", 2): "rect2d_60x150mm_seed0.nc", ("ldb", 3): "cyl3d_40x100mm_seed0.nc",
            ("berea", 2): "rect2d_60x120mm_seed0.nc", ("berea", 3): "cyl3d_40x80mm_seed0.nc"}
# the thesis' calibrated micro-parameters: E_c = Ebar_c [Pa], sigma_c, tau_c [Pa] (std 10 %), beta
THESIS_MICRO = {("ldb", 2): (67.59 * GPA, 13 * MPA, 320 * MPA, 0.03),
                ("ldb", 3): (78.79 * GPA, 15 * MPA, 320 * MPA, 0.045),
                ("berea", 3): (20.0 * GPA, 15 * MPA, 320 * MPA, 0.15)}
# and the macro-properties they gave: E' [GPa], UCS, UTS [MPa]
THESIS_MACRO = {("ldb", 2): (67.52, 218.6, 9.05), ("ldb", 3): (69.08, 230.0, 11.3),
                ("berea", 3): (17.98, 108.35, 6.80)}
# the thesis' Hoek-Brown fits of its models (Tables 2.8, 2.10; s = 1): m, sigma_c [MPa], phi [deg],
# sigma_t [MPa]
THESIS_HB = {("ldb", 2): dict(m=24.25, sigma_c_mpa=229.28, phi_deg=51.41, sigma_t_mpa=9.44),
             ("ldb", 3): dict(m=18.14, sigma_c_mpa=211.9, phi_deg=50.83, sigma_t_mpa=11.65),
             ("berea", 3): dict(m=10.56, sigma_c_mpa=97.67, phi_deg=37.36, sigma_t_mpa=9.17)}
# laboratory ranges (Tables 2.5, 2.6): E' [GPa], UCS, UTS [MPa], UCS/UTS
LAB = {"ldb": dict(E=(60, 70), UCS=(136, 250), UTS=(6, 12), ratio=(20, 30)),
       "berea": dict(E=(8, 24), UCS=(79, 79), UTS=(4.9, 7.3), ratio=(10, 16))}
# the calibration targets taken from them: E' the range's middle; the granite's UCS and UTS
# the laboratory Hoek-Brown sigma_c and sigma_t of Table 2.8 (ratio 26.22, as Section 2.4.1
# states); the sandstone's UCS Table 2.6's value and UTS the middle of its range
LAB_TARGET = {"ldb": (65.0, 229.45, 8.75), "berea": (16.0, 79.0, 6.1)}
SHEAR_RATIO = 25.0  # tau_c / sigma_c held while beta is found (see the docstring)


def _summary(values: dict) -> dict:
    return {k: (float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0)
            for k, v in values.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", choices=("ldb", "berea"), required=True)
    ap.add_argument("--dim", type=int, choices=(2, 3), required=True)
    ap.add_argument("--study", choices=("thesis", "calibrate", "envelope"), required=True)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--max-simulations", type=int, default=30)
    ap.add_argument("--contact-3d", choices=("series", "literal"), default="series",
                    help="the 3D point-contact stiffness: 'series' 4E_c R_A R_B/(R_A + R_B) "
                         "(jaxdem's default), 'literal' Eq. 1's 2E_c(R_A + R_B) (PFC3D's)")
    ap.add_argument("--start-beta", type=float, default=0.1,
                    help="calibrate: the first estimate of β")
    ap.add_argument("--start-sigma-mpa", type=float, default=None,
                    help="calibrate: the first estimate of σ̄_c [MPa] (default 2 UTS)")
    ap.add_argument("--static-e-factor", type=float, default=1.0,
                    help="calibrate: E_dyn/E_static of the static predictor, as an earlier "
                         "calibration on the same specimen measured it (a warm start)")
    ap.add_argument("--spread", type=float, default=2.0,
                    help="calibrate: the first round's candidates are β × 1/spread … spread")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    key = (args.model, args.dim)
    if args.study in ("thesis", "envelope") and key not in THESIS_MICRO:
        ap.error(f"--study thesis: the thesis has no {args.dim}D {args.model} model")

    import xarray as xr

    from jaxdem.common.netcdf import write_netcdf
    from jaxdem.physics.materials import Material
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path
    from jaxdem.studies.calibrate import Micro, Runner, Targets, calibrate

    a = load(shipped_path(SPECIMEN[key]))
    seeds = list(range(args.seeds))
    t0 = time.perf_counter()
    lab = LAB[args.model]
    if args.study == "envelope":
        from jaxdem.studies.envelope import failure_envelope

        e_c, sigma, tau, beta = THESIS_MICRO[key]
        micro = Micro(e_c=e_c, ratio=4.0, sigma_c=sigma, tau_c=tau, beta=beta)
        ds, _ = failure_envelope(a, beta=beta, material=micro.material(),
                                 strengths=micro.strengths())
        at = ds.attrs
        row = dict(table_2_4_fit=dict(m=at["hb_m"], s=at["hb_s"],
                                      sigma_c_mpa=at["hb_sigma_c_pa"] / MPA,
                                      phi_deg=at["friction_angle_deg"]),
                   s1_fit=dict(m=at["hb1_m"], sigma_c_mpa=at["hb1_sigma_c_pa"] / MPA,
                               phi_deg=at["hb1_friction_angle_deg"],
                               sigma_t_mpa=at["hb1_sigma_t_pa"] / MPA,
                               ratio=at["hb1_strength_ratio"]),
                   ucs_mpa=at["hb_sigma_c_pa"] / MPA, uts_mpa=at["sigma_t_pa"] / MPA,
                   thesis=THESIS_HB[key],
                   points_mpa=[(float(a3) / MPA, float(a1) / MPA) for a3, a1 in
                               zip(ds.sigma3.values, ds.sigma1.values, strict=True)])
        ds.attrs["wall_time_s"] = time.perf_counter() - t0
        ds.attrs["summary_json"] = json.dumps(row, default=float)
        write_netcdf(ds, args.out)
        print(json.dumps(dict(model=args.model, dim=args.dim, study=args.study,
                              wall_time_s=round(time.perf_counter() - t0, 1), **row),
                         default=float), flush=True)
        return
    if args.study == "thesis":
        e_c, sigma, tau, beta = THESIS_MICRO[key]
        micro = Micro(e_c=e_c, ratio=4.0, sigma_c=sigma, tau_c=tau, beta=beta)
        macros = Runner(a, base=Material(contact_3d=args.contact_3d)).run(
            [micro], seeds=seeds, stage="thesis")
        vals = {k: np.array([m[k] for m in macros]) for k in macros[0]}
        ds = xr.Dataset({k: ("seed", v) for k, v in vals.items()}, coords={"seed": seeds},
                        attrs=dict(model=args.model, dim=args.dim, e_c_pa=e_c,
                                   sigma_c_pa=sigma, tau_c_pa=tau, beta=beta, ratio=4.0,
                                   n_particles=a.n_particles, specimen=SPECIMEN[key],
                                   contact_3d=args.contact_3d))
    else:
        e, ucs, uts = LAB_TARGET[args.model]
        targets = Targets(e * GPA, None, ucs * MPA, uts * MPA)
        sigma0 = 2 * targets.uts if args.start_sigma_mpa is None else args.start_sigma_mpa * MPA
        ds = calibrate(a, targets, beta=None, seeds=seeds, max_simulations=args.max_simulations,
                       start=Micro(ratio=4.0, sigma_c=sigma0, tau_c=SHEAR_RATIO * sigma0,
                                   beta=args.start_beta),
                       static_correction=(args.static_e_factor, 0.0), spread=args.spread,
                       progress=True)
        vals = {k: ds[k].values for k in ("young_modulus", "poisson_ratio", "ucs", "uts")}
    ref = (dict(zip(("E_gpa", "ucs_mpa", "uts_mpa"), THESIS_MACRO[key], strict=True))
           if key in THESIS_MACRO else {})
    row = _summary(dict(E_gpa=vals["young_modulus"] / GPA, nu=vals["poisson_ratio"],
                        ucs_mpa=vals["ucs"] / MPA, uts_mpa=vals["uts"] / MPA,
                        ratio=vals["ucs"] / vals["uts"]))
    row["thesis_model"] = ref
    row["vs_thesis_model"] = {k: row[k][0] / v - 1 for k, v in ref.items()}
    row["in_lab_range"] = {
        name: bool(lo * 0.999 <= row[k][0] <= hi * 1.001)
        for name, k in (("E", "E_gpa"), ("UCS", "ucs_mpa"), ("UTS", "uts_mpa"),
                        ("ratio", "ratio")) for lo, hi in [lab[name]]}
    if args.study == "calibrate":
        at = ds.attrs
        row["micro"] = dict(e_c_gpa=at["e_c_pa"] / GPA, ratio=at["ratio"],
                            sigma_c_mpa=at["sigma_c_pa"] / MPA, tau_c_mpa=at["tau_c_pa"] / MPA,
                            beta=at["beta"], converged=int(at["converged"]),
                            simulations=int(at["simulations"]))
        if key in THESIS_MICRO:
            e_c, sigma, tau, beta = THESIS_MICRO[key]
            row["thesis_micro"] = dict(e_c_gpa=e_c / GPA, sigma_c_mpa=sigma / MPA,
                                       tau_c_mpa=tau / MPA, beta=beta)
    ds.attrs["wall_time_s"] = time.perf_counter() - t0
    ds.attrs["summary_json"] = json.dumps(row, default=float)
    write_netcdf(ds, args.out)
    print(json.dumps(dict(model=args.model, dim=args.dim, study=args.study,
                          wall_time_s=round(time.perf_counter() - t0, 1), **row),
                     default=lambda v: None if isinstance(v, float) and math.isnan(v)
                     else float(v)), flush=True)


if __name__ == "__main__":
    main()
