"""Genesis, specimens and the laboratory tests of Chapter II, on small assemblies."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest
from helpers import triangular_lattice

from jaxdem.labtests.loading import Loading
from jaxdem.labtests.uniaxial import specimen_geometry, uniaxial
from jaxdem.physics.materials import Material
from jaxdem.specimens.assembly import (
    Assembly,
    load,
)
from jaxdem.specimens.shipped import shipped_dir
from jaxdem.studies.beta_sweep import beta_sweep

DATA = shipped_dir()
SMALL_2D = DATA / "rect2d_25x50mm_seed0.nc"


def _triangular_lattice(nx: int = 16, ny: int = 30, r: float = 1.2e-3) -> Assembly:
    return triangular_lattice(nx, ny, r)


@pytest.mark.parametrize("ratio", [4.0, 1.0])
def test_triangular_lattice_elastic_constants(ratio):
    """A bonded triangular lattice pulled by its grips (point contacts made negligible):
    ν = (1 − α)/(3 + α) and E = 2√3 k (1 + α)/(3 + α), α = k̄_s/k̄_n, k = k̄_n A = Ē_c t."""
    a = _triangular_lattice()
    mat = Material(contact_modulus=1e3, friction=0.0, bond_stiffness_ratio=ratio)
    ds = uniaxial(a, mode="tension", beta=math.inf, material=mat,
                  loading=Loading(max_steps=6000))
    alpha = 1.0 / ratio
    nu = (1 - alpha) / (3 + alpha)
    e = 2 * math.sqrt(3) * mat.bond_modulus * (1 + alpha) / (3 + alpha)
    assert ds.attrs["poisson_ratio"] == pytest.approx(nu, abs=0.015)
    assert ds.attrs["young_modulus_pa"] == pytest.approx(e, rel=0.05)


@pytest.fixture(scope="module")
def small_runs():
    a = load(SMALL_2D)
    # one batch of both members (the CPU default runs them one by one)
    summary, runs = beta_sweep(a, [0.1, math.inf], seeds=[0],
                               loading=Loading(stop_fraction=0.6, max_steps=120_000),
                               batch_size=2)
    assert summary.attrs["batched"] == 1
    return a, summary, runs


def test_compression_and_tension_fail_by_their_mechanisms(small_runs):
    a, summary, runs = small_runs
    g = specimen_geometry(a)
    comp = runs[("compression", math.inf, 0)]
    tens = runs[("tension", math.inf, 0)]
    for ds in (comp, tens):
        s = ds.axial_stress.values * (1 if ds.attrs["mode"] == "compression" else -1)
        k = ds.attrs["peak_index"]
        assert ds.attrs["stopped_by"] == "stop condition"
        assert s[-1] < 0.6 * s[k]  # run past the peak until the stress fell
        # pre-peak stress rises with the strain the loading direction gives
        assert ds.attrs["strain_at_peak"] > 0
    # tension: a few cracks at the peak, then one band whose bond normals lie along the axis
    assert tens.attrs["n_broken_at_peak"] <= 5
    n_axis = np.abs(tens.crack_normal.values[:, -1])
    assert n_axis.mean() > 0.7
    band = tens.crack_position.values[:, -1]
    assert np.percentile(band, 90) - np.percentile(band, 10) < 0.5 * g.height
    # compression: many more cracks, spread over the specimen, opening across the axis
    assert comp.sizes["crack"] > 3 * tens.sizes["crack"]
    assert np.abs(comp.crack_normal.values[:, -1]).mean() < 0.6
    # and the strength ratio of a bonded rock
    assert summary.strength_ratio.sel(beta=math.inf).item() > 2.5


def test_softening_trends_of_figure_2_13(small_runs):
    """Lowering β (with σ̄_c from Table 2.2) lowers the UTS and raises the strength ratio.
    (That it raises the UCS too needs a specimen larger than this 10-particle-wide one:
    :func:`test_lower_beta_raises_the_ucs`.)"""
    _, summary, _ = small_runs
    ps = summary.peak_stress
    assert ps.sel(mode="tension", beta=0.1).item() < ps.sel(mode="tension", beta=math.inf).item()
    assert summary.strength_ratio.sel(beta=0.1).item() > \
        1.5 * summary.strength_ratio.sel(beta=math.inf).item()


@pytest.mark.slow
def test_lower_beta_raises_the_ucs():
    """Figure 2.13: on the 60 × 120 mm specimen the UCS at β = 0.1 (σ̄_c = 15 MPa) exceeds
    the brittle bond's (σ̄_c = 50 MPa), as the thesis' 93.53 > 63.05 MPa."""
    from jaxdem.studies.beta_sweep import beta_sweep

    summary, _ = beta_sweep(load(DATA / "rect2d_60x120mm_seed0.nc"), [0.1, math.inf],
                            modes=("compression",))
    ps = summary.peak_stress.sel(mode="compression")
    assert ps.sel(beta=0.1).item() > 1.2 * ps.sel(beta=math.inf).item()


def test_batched_member_matches_its_single_run(small_runs):
    a, _, runs = small_runs
    single = uniaxial(a, mode="tension", beta=0.1, seed=0,
                      loading=Loading(stop_fraction=0.6, max_steps=120_000), softening=True)
    batched = runs[("tension", 0.1, 0)]
    # the same program up to the order of rounding: the first record agrees to round-off;
    # contacts opening and closing amplify the difference (measured 1e-3 after 700 steps),
    # so the figures a user reads are compared: peak within 1 %, modulus within 2 %
    assert single.axial_stress.values[0] == pytest.approx(batched.axial_stress.values[0],
                                                          rel=1e-9)
    assert single.attrs["peak_stress_pa"] == pytest.approx(batched.attrs["peak_stress_pa"],
                                                           rel=0.01)
    assert single.attrs["young_modulus_pa"] == pytest.approx(batched.attrs["young_modulus_pa"],
                                                             rel=0.02)


def test_confined_compression_holds_its_lateral_stress():
    a = load(SMALL_2D)
    ds = uniaxial(a, mode="compression", beta=math.inf, confining=5e6,
                  loading=Loading(max_steps=60_000, stop_fraction=0.8))
    lateral = ds.lateral_stress.values
    k = ds.attrs["peak_index"]
    # the servo holds σ_3 on the way to the peak: 1.3 % mean error, 5.2 % at worst measured
    err = np.abs(lateral[k // 2: k] - 5e6) / 5e6
    assert err.mean() < 0.02 and err.max() < 0.08
    unconfined = uniaxial(a, mode="compression", beta=math.inf,
                          loading=Loading(max_steps=60_000, stop_fraction=0.8))
    assert ds.attrs["peak_stress_pa"] > unconfined.attrs["peak_stress_pa"] + 5e6
    # the confinement stage ran first, to its servo-settled stop, and is written down
    assert ds.attrs["confinement_steps"] > 0
    assert ds.attrs["confinement_stopped_by"] == "stop condition"
    assert "confinement_steps" not in unconfined.attrs


def test_bad_input_is_refused_before_compute():
    a = load(SMALL_2D)
    with pytest.raises(ValueError, match="mode"):
        uniaxial(a, mode="shear")
    with pytest.raises(ValueError, match="confining"):
        uniaxial(a, confining=-1.0)
    with pytest.raises(ValueError, match="velocity"):
        Loading(velocity=0.0)
    with pytest.raises(ValueError, match="stop_fraction"):
        Loading(stop_fraction=1.5)




def test_confined_tension_starts_under_the_held_grips_preload_or_at_zero_when_free():
    """Confined tension of the shipped 20 x 25 mm cylinder at σ_1 = 20 MPa, first records of
    the pull only: with the grips held while the sleeve comes up the pull starts under an
    axial compression of about 2ν σ_1 (Hooke's law at zero axial strain; ν ≈ 0.2–0.3 here),
    with them free axially at zero axial stress."""
    from jaxdem.labtests.runner import run_test
    from jaxdem.labtests.setup import Setup
    from jaxdem.labtests.uniaxial import Uniaxial, default_loading

    a = load(os.path.join(DATA, "cyl3d_20x25mm_seed0.nc"))
    short = dataclasses.replace(default_loading("tension"), max_steps=1000)
    start = {}
    for held in (True, False):
        ds = run_test(Uniaxial("tension", 20e6, hold_grips=held), Setup(a, loading=short))
        assert ds.attrs["confinement_stopped_by"] == "stop condition"
        start[held] = float(ds.axial_stress.values[0])
    assert 0.2 * 2 * 20e6 < start[True] < 0.35 * 2 * 20e6
    assert abs(start[False]) < 0.02 * 20e6
