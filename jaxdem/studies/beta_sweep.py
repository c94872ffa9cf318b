"""UCS and UTS of one specimen over β × bond-strength seeds, each mode in batched calls
(Fig. 2.13's strength ratio)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.runner import run_tests
from jaxdem.labtests.setup import Setup
from jaxdem.labtests.uniaxial import MODES, Uniaxial
from jaxdem.physics.materials import Material, Strength
from jaxdem.specimens.assembly import Assembly
from jaxdem.studies.maps import default_batch_size


def beta_sweep(a: Assembly, betas: list[float], seeds: list[int] = (0,),
               modes: tuple[str, ...] = MODES, material: Material = Material(),
               strengths: tuple[Strength, Strength] | None = None,
               loading: Loading | None = None, dtype=jnp.float64, progress: bool = False,
               batch_size: int | None = None):
    """UCS and UTS of one specimen for every β × seed, each mode in batched calls of
    ``batch_size`` members (:func:`jaxdem.labtests.runner.run_tests`: one compiled program for
    all members; the softening branch is compiled for all when any β is finite, and β = ∞
    members run it with 1/β = 0).

    Args:
        a: the specimen.
        betas: softening coefficients β (> 0; duplicates are run once).
        seeds: bond-strength seeds.
        modes: 'compression' and/or 'tension'.
        material: micro-parameters.
        strengths: the (normal, shear) bond-strength laws [Pa]; None: Setup's default
            (:func:`jaxdem.labtests.setup.thesis_strengths` of β).
        loading: one loading for both modes; None: each mode's default.
        dtype: float64 or float32 (refused for tension).
        progress: show a progress bar.
        batch_size: members per batched call, sharded over the local devices where they
            divide it; None: one per CPU device (a member alone runs at its lone speed; a
            batch on one CPU core is slower per member, docs/engine_notes.md), 64 on an
            accelerator (:func:`jaxdem.studies.maps.default_batch_size`).

    Returns:
        ``(summary, runs)``: an xarray Dataset over (``mode``, ``beta``, ``seed``) with
        ``peak_stress`` [Pa], ``young_modulus`` [Pa], ``poisson_ratio``, ``n_broken_at_peak``
        and ``strength_ratio`` = UCS/UTS over (``beta``, ``seed``) when both modes ran; and
        the per-member result Datasets keyed by ``(mode, beta, seed)``.
    """
    import xarray as xr

    betas = list(dict.fromkeys(float(b) for b in betas))
    seeds = list(dict.fromkeys(int(s) for s in seeds))
    for b in betas:
        check_range("beta", b, 0.0, math.inf, low_open=True)
    for m in modes:
        if m not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {m!r}")
    soft = any(not math.isinf(b) for b in betas)
    members = [(b, s) for b in betas for s in seeds]
    if batch_size is None:
        batch_size = default_batch_size()
    runs = {}
    for mode in modes:
        setups = [Setup(a, beta=b, material=material, strengths=strengths, seed=s,
                        loading=loading,
                        dtype=str(jnp.dtype(dtype)), softening=soft) for b, s in members]
        done = run_tests(Uniaxial(mode), setups, progress=progress, batch_size=batch_size,
                         devices=jax.local_device_count())
        for (b, s), ds in zip(members, done, strict=True):
            runs[(mode, b, s)] = ds
    shape = (len(modes), len(betas), len(seeds))
    fields = {k: np.full(shape, np.nan) for k in ("peak_stress", "young_modulus",
                                                  "poisson_ratio", "n_broken_at_peak")}
    for (mode, b, s), ds in runs.items():
        ix = (list(modes).index(mode), betas.index(b), seeds.index(s))
        fields["peak_stress"][ix] = ds.attrs["peak_stress_pa"]
        fields["young_modulus"][ix] = ds.attrs["young_modulus_pa"]
        fields["poisson_ratio"][ix] = ds.attrs["poisson_ratio"]
        fields["n_broken_at_peak"][ix] = ds.attrs["n_broken_at_peak"]
    dims = ("mode", "beta", "seed")
    units = {"peak_stress": "Pa", "young_modulus": "Pa", "poisson_ratio": "1",
             "n_broken_at_peak": "1"}
    first = next(iter(runs.values())).attrs
    summary = xr.Dataset({k: (dims, v, {"units": units[k]}) for k, v in fields.items()},
                         coords={"mode": list(modes), "beta": betas, "seed": seeds},
                         attrs={"n_particles": a.n_particles, "n_bonds": a.n_bonds,
                                "batched": int(min(batch_size, len(members)) > 1),
                                **{k: first[k] for k in ("dtype", "ramp_steps",
                                                         "stop_fraction", "record_every",
                                                         "density_scale", "safety")},
                                **provenance(f"jaxdem.studies.beta_sweep.beta_sweep(betas="
                                             f"{betas}, seeds={seeds}, modes={list(modes)})")})
    if set(modes) == set(MODES):
        summary["strength_ratio"] = (summary.peak_stress.sel(mode="compression")
                                     / summary.peak_stress.sel(mode="tension"))
    return summary, runs
