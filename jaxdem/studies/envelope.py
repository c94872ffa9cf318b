"""The complete failure envelope of Section 2.3.3 (confined compression and tension) and its
Hoek–Brown fit (Table 2.4)."""

from __future__ import annotations

import numpy as np

from jaxdem.analysis.hoek_brown import (
    fit_hoek_brown,
    hb_strength_ratio,
    hb_tensile_strength,
    mohr_coulomb_equivalent,
)
from jaxdem.common.provenance import provenance
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.uniaxial import uniaxial
from jaxdem.physics.materials import Material, Strength
from jaxdem.specimens.assembly import Assembly


def failure_envelope(a: Assembly, beta: float = 0.1,
                     compression_confining: tuple[float, ...] = (0.0, 10e6, 20e6, 40e6, 60e6),
                     tension_confining: tuple[float, ...] = (0.0, 10e6, 30e6, 60e6),
                     seed: int = 0, material: Material = Material(),
                     loading: Loading = Loading(stop_fraction=0.85, max_steps=200_000),
                     progress: bool = False,
                     strengths: tuple[Strength, Strength] | None = None):
    """The complete failure envelope of Section 2.3.3 and its Hoek–Brown fit (Table 2.4).

    Confined compression at each σ_3 in ``compression_confining`` [Pa] gives the point
    (σ_3, σ_1 = peak axial stress); confined tension at each lateral compression σ_1 in
    ``tension_confining`` gives (σ_3 = −peak tensile stress, σ_1). The Hoek–Brown envelope
    (Eq. 12) is fitted with σ_c fixed to the simulated UCS (Table 2.4's protocol, MODEL.md
    §14.4) over all points; the equivalent Mohr–Coulomb friction angle matches areas over
    σ_3 ∈ [0, max σ_3] (Hoek et al. 2002, a = 0.5); σ_t is the simulated UTS. Beside it,
    the fit of Tables 2.8 and 2.10 (s = 1 fixed, m and σ_c fitted; attributes ``hb1_*``,
    with its implied σ_t = σ_c(√(m² + 4) − m)/2 and friction angle over the same σ_3 range).
    ``strengths``: the (normal, shear) bond-strength laws (None: Eq. 10's for β).
    Returns ``(summary, runs)``: an xarray Dataset with the points over ``test`` and the fit
    in its attributes, and the datasets of every run keyed by ``(mode, confining)``.
    """
    import xarray as xr

    if 0.0 not in compression_confining or 0.0 not in tension_confining:
        raise ValueError("compression_confining and tension_confining must include 0 (the "
                         "UCS fixes σ_c and the UTS is σ_t)")
    runs = {}
    s3, s1, modes, conf = [], [], [], []
    for mode, levels in (("compression", compression_confining),
                         ("tension", tension_confining)):
        for c in levels:
            ds = uniaxial(a, mode=mode, beta=beta, material=material, strengths=strengths,
                          seed=seed, loading=loading, confining=c, progress=progress)
            runs[(mode, c)] = ds
            p = ds.attrs["peak_stress_pa"]
            s3.append(c if mode == "compression" else -p)
            s1.append(p if mode == "compression" else c)
            modes.append(mode)
            conf.append(c)
    ucs = runs[("compression", 0.0)].attrs["peak_stress_pa"]
    uts = runs[("tension", 0.0)].attrs["peak_stress_pa"]
    fit = fit_hoek_brown(np.array(s3), np.array(s1), sigma_c=ucs)
    s3max = max(compression_confining)
    mc = mohr_coulomb_equivalent(ucs, fit["m"], fit["s"], s3max)
    fit1 = fit_hoek_brown(np.array(s3), np.array(s1), s=1.0)
    mc1 = mohr_coulomb_equivalent(fit1["sigma_c"], fit1["m"], 1.0, s3max)
    summary = xr.Dataset(
        {"sigma3": ("test", np.array(s3), {"units": "Pa", "long_name": "minor principal"}),
         "sigma1": ("test", np.array(s1), {"units": "Pa", "long_name": "major principal"}),
         "mode": ("test", np.array(modes)),
         "confining": ("test", np.array(conf), {"units": "Pa"})},
        attrs=dict(beta=beta, seed=seed, hb_m=fit["m"], hb_s=fit["s"], hb_sigma_c_pa=ucs,
                   hb_rms_pa=fit["rms"], hb_m_se=fit["m_se"], hb_s_se=fit["s_se"],
                   friction_angle_deg=mc["friction_angle_deg"],
                   cohesion_pa=mc["cohesion"], sigma3_max_pa=s3max, sigma_t_pa=uts,
                   strength_ratio=ucs / uts, hb_strength_ratio=hb_strength_ratio(fit["m"],
                                                                                 fit["s"]),
                   hb1_m=fit1["m"], hb1_sigma_c_pa=fit1["sigma_c"], hb1_rms_pa=fit1["rms"],
                   hb1_sigma_t_pa=hb_tensile_strength(fit1["sigma_c"], fit1["m"], 1.0),
                   hb1_strength_ratio=hb_strength_ratio(fit1["m"], 1.0),
                   hb1_friction_angle_deg=mc1["friction_angle_deg"],
                   n_particles=a.n_particles, n_bonds=a.n_bonds,
                   **provenance(f"jaxdem.studies.envelope.failure_envelope(beta={beta}, "
                                f"seed={seed})")))
    return summary, runs
