"""The static stiffness solve (against the triangular lattice's closed form and the dynamic
uniaxial test) and jaxdem.studies.calibrate (recovering known micro-parameters from the
macro-properties they produced), on small assemblies."""

from __future__ import annotations

import dataclasses
import math

import jax
import numpy as np
import pytest
import xarray as xr
from helpers import SMALL_2D, triangular_lattice

from jaxdem.analysis.stiffness import ActiveSet, closed_set, static_model, tangent_moduli
from jaxdem.common.netcdf import write_netcdf
from jaxdem.labtests.runner import run_tests
from jaxdem.labtests.setup import Setup
from jaxdem.labtests.uniaxial import Uniaxial, default_loading
from jaxdem.physics.materials import Material, Strength
from jaxdem.specimens.assembly import load
from jaxdem.studies.calibrate import ElasticFit, Micro, Runner, Targets, calibrate

UNBREAKABLE = Strength.gaussian(1e15, 0.0)


@pytest.fixture(scope="module")
def small():
    a = load(SMALL_2D)
    return a, static_model(Setup(a, beta=0.1))


@pytest.mark.parametrize("ratio", [4.0, 1.0])
def test_static_solve_of_a_triangular_lattice_gives_the_closed_form(ratio):
    """Bonds only, rigid frictionless platens: ν = (1 − α)/(3 + α), E = 2√3 k (1 + α)/(3 + α)
    with α = k̄_s/k̄_n, k = k̄_n A = Ē_c t; the rows' half-radius stagger makes the bounding
    box 33 r wide where the lattice carries its load on 32 r."""
    nx, ny = 16, 30
    a = triangular_lattice(nx, ny)
    mat = Material(contact_stiffness_ratio=ratio, bond_stiffness_ratio=ratio)
    m = static_model(Setup(a, material=mat))
    m = dataclasses.replace(m, top_k=1e4 * m.top_k, bottom_k=1e4 * m.bottom_k)
    act = ActiveSet(np.zeros(len(m.g0), bool), m.top_gap <= 1e-12, m.bottom_gap <= 1e-12)
    assert act.top.sum() == act.bottom.sum() == nx
    e, nu = tangent_moduli(m, act, 50e9, ratio)
    alpha = 1.0 / ratio
    e_closed = 2 * math.sqrt(3) * 50e9 * (1 + alpha) / (3 + alpha) * (2 * nx) / (2 * nx + 1)
    assert float(nu) == pytest.approx((1 - alpha) / (3 + alpha), abs=0.015)
    assert float(e) == pytest.approx(e_closed, rel=0.03)


def test_static_moduli_scale_with_e_c_and_differentiate_implicitly(small):
    _, m = small
    act = closed_set(m, 6e-4)
    e1, nu1 = tangent_moduli(m, act, 50e9, 4.0)
    e2, nu2 = tangent_moduli(m, act, 75e9, 4.0)
    assert float(e2) / float(e1) == pytest.approx(1.5, rel=1e-12)  # E′ exactly ∝ E_c
    assert float(nu2) == pytest.approx(float(nu1), rel=1e-12)  # ν′ on the ratio only
    # the gradient through the solve against a central difference
    g = float(jax.grad(lambda r: tangent_moduli(m, act, 50e9, r)[1])(4.0))
    h = 1e-4
    fd = (float(tangent_moduli(m, act, 50e9, 4.0 + h)[1])
          - float(tangent_moduli(m, act, 50e9, 4.0 - h)[1])) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-5)
    assert g > 0  # softer shear springs: a larger ν′


@pytest.mark.parametrize("solver", ["sparse", "cg"])
def test_the_sparse_and_iterative_solves_match_the_dense_one(small, solver):
    """The solvers of large specimens (scipy's sparse LU on the host, the default above
    DENSE_MAX_DOF unknowns, and conjugate gradients) give the dense solve's E′, ν′, closed
    set and gradient in the stiffness ratio."""
    _, m = small
    act = closed_set(m, 6e-4)
    other = closed_set(m, 6e-4, solver=solver)
    for field in ("contacts", "top", "bottom", "stick"):
        np.testing.assert_array_equal(getattr(other, field), getattr(act, field))
    want = [float(v) for v in tangent_moduli(m, act, 50e9, 3.0, solver="dense")]
    got = [float(v) for v in tangent_moduli(m, act, 50e9, 3.0, solver=solver)]
    assert got == pytest.approx(want, rel=1e-6)
    grad = [float(jax.grad(lambda r, s=s: tangent_moduli(m, act, 50e9, r, solver=s)[1])(3.0))
            for s in ("dense", solver)]
    assert grad[1] == pytest.approx(grad[0], rel=1e-5)


def test_static_solve_brackets_the_dynamic_test(small):
    """The dynamic test (bonds that never break, 10–50 % of the final stress) lies between
    the static solve with every closed contact sticking and the one that lets the contacts
    slide where one proportional step overloads them; measured 41.4 / 35.4 GPa and
    0.359 / 0.470 around 37.9 GPa and 0.423 (docs/calibration.md)."""
    a, m = small
    act = closed_set(m, 6e-4)
    stick = dataclasses.replace(act, stick=None)
    e_stick, nu_stick = (float(v) for v in tangent_moduli(m, stick, 50e9, 4.0))
    e_slip, nu_slip = (float(v) for v in tangent_moduli(m, act, 50e9, 4.0))
    assert act.counts(m)["sliding"] > 0
    loading = dataclasses.replace(default_loading("compression"), max_steps=8000)
    (ds,) = run_tests(Uniaxial("compression"),
                      [Setup(a, strengths=(UNBREAKABLE, UNBREAKABLE), loading=loading)])
    e_dyn, nu_dyn = ds.attrs["young_modulus_pa"], ds.attrs["poisson_ratio"]
    assert e_slip < e_dyn < e_stick
    assert nu_stick < nu_dyn < nu_slip
    assert abs(e_slip / e_dyn - 1) < 0.10 and abs(nu_slip - nu_dyn) < 0.07


@pytest.mark.slow
def test_calibration_recovers_known_micro_parameters(tmp_path):
    """(About 50 s.) Run the tests at known E_c, r, σ̄_c, τ̄_c; calibrate from the default
    start (50 GPa, r = 4, σ̄_c = 2 UTS, τ̄_c = 20 UTS) and get them back."""
    a = load(SMALL_2D)
    truth = Micro(e_c=40e9, ratio=2.5, sigma_c=12e6, tau_c=40e6, beta=0.1)
    (macro,) = Runner(a).run([truth])
    targets = Targets(macro["young_modulus"], macro["poisson_ratio"], macro["ucs"],
                      macro["uts"])
    ds = calibrate(a, targets, beta=0.1, seeds=[0], tolerance=0.03, max_simulations=30)
    at = ds.attrs
    assert at["converged"] == 1 and at["simulations"] <= 30
    for key in ("young_modulus", "poisson_ratio", "ucs", "uts"):
        assert abs(at[f"{key}_error"]) <= 0.03
    assert at["e_c_pa"] == pytest.approx(truth.e_c, rel=0.03)
    assert at["ratio"] == pytest.approx(truth.ratio, rel=0.06)
    assert at["sigma_c_pa"] == pytest.approx(truth.sigma_c, rel=0.05)
    # τ̄_c is seen through the UCS alone (most bonds fail in tension): the loosest
    assert at["tau_c_pa"] == pytest.approx(truth.tau_c, rel=0.2)
    # the history has every simulation, and the file is written and read back
    assert ds.sizes["run"] == at["simulations"]
    assert set(np.unique(ds.history_mode.values)) == {"compression", "tension"}
    assert np.all(ds.history_wall_time.values > 0)
    write_netcdf(ds, tmp_path / "cal.nc")
    with xr.open_dataset(tmp_path / "cal.nc", engine="netcdf4") as back:
        assert back.attrs["sigma_c_pa"] == at["sigma_c_pa"]
        assert "jaxdem_commit" in back.attrs


def test_without_a_poisson_target_the_ratio_is_kept_and_e_is_met(small):
    """Tables 2.5–2.6 give no ν′: the fit then moves E_c alone, k_n/k_s stays at the start's,
    and ν′ is reported but is no target."""
    a, _ = small
    targets = Targets(30e9, None, 100e6, 10e6)
    assert targets.keys == ("young_modulus", "ucs", "uts")
    assert set(targets.errors(dict(young_modulus=33e9, poisson_ratio=0.9, ucs=1e8,
                                   uts=1e7))) == {"young_modulus", "ucs", "uts"}
    fit = ElasticFit(a, targets, Micro(ratio=2.5))
    e_c, ratio = fit.fit(50e9, 2.5)
    assert ratio == pytest.approx(2.5, rel=1e-12)
    e, _ = fit.predict(e_c, ratio)
    assert e == pytest.approx(30e9, rel=1e-9)
    # E′ ∝ E_c at a fixed ratio: the fitted E_c is the proportional one
    e50, _ = fit.predict(50e9, 2.5)
    assert e_c == pytest.approx(50e9 * 30e9 / e50, rel=1e-9)


def test_bad_targets_are_refused():
    with pytest.raises(ValueError, match="uts"):
        Targets(50e9, 0.3, 10e6, 20e6)
    with pytest.raises(ValueError, match="poisson_ratio"):
        Targets(50e9, 1.2, 100e6, 10e6)
    with pytest.raises(ValueError, match="tolerance"):
        calibrate(load(SMALL_2D), Targets(50e9, 0.3, 100e6, 10e6), tolerance=0.0)
    with pytest.raises(ValueError, match="spread"):
        calibrate(load(SMALL_2D), Targets(50e9, 0.3, 100e6, 10e6), spread=1.0)
    with pytest.raises(ValueError, match="E_dyn/E_static"):
        calibrate(load(SMALL_2D), Targets(50e9, 0.3, 100e6, 10e6), static_correction=(0, 0))


def test_a_warm_start_correction_moves_the_first_fit(small):
    """A static correction measured earlier (E_dyn/E_static = f) divides the first fit's
    E_c by f: with no ν′ target the fit is E_c · E′_target / (f · E′_static)."""
    a, _ = small
    targets = Targets(30e9, None, 100e6, 10e6)
    fit = ElasticFit(a, targets, Micro(ratio=2.5))
    cold, _ = fit.fit(50e9, 2.5)
    fit.e_factor = 1.8
    warm, _ = fit.fit(50e9, 2.5)
    assert warm == pytest.approx(cold / 1.8, rel=1e-9)


def test_closed_set_says_whether_it_converged(small):
    """The unilateral iteration reports its iterations; stopped after one while the set still
    changes, it warns and says it did not converge."""
    from jaxdem.analysis.stiffness import closed_set

    _, model = small
    act = closed_set(model, 1e-3)
    assert act.converged and 1 < act.iterations <= 30
    with pytest.warns(UserWarning, match="still changed"):
        one = closed_set(model, 1e-3, max_iter=1)
    assert not one.converged and one.iterations == 1


def test_closed_set_of_a_3d_cylinder_settles_with_its_platens_closed():
    """On the 20 × 25 mm cylinder (3D, 3,390 unknowns) the frictional iteration settles in a
    few solves (the friction forces applied as loads still changed after 30), and every
    particle that starts within 1 µm of a platen stays pressed by it: the platen moves
    37.5 µm, so none can lose it (on 40 × 80 mm the diverging iteration kept 42 of 169)."""
    from jaxdem.specimens.shipped import shipped_path

    m = static_model(Setup(load(shipped_path("cyl3d_20x25mm_seed0.nc")), beta=0.1))
    act = closed_set(m, 1.5e-3)
    assert act.converged and act.iterations <= 15
    near_top, near_bottom = m.top_gap < 1e-6, m.bottom_gap < 1e-6
    assert near_top.sum() > 20 and near_bottom.sum() > 20
    assert act.top[near_top].all() and act.bottom[near_bottom].all()
    assert 0 < act.counts(m)["sliding"] < act.contacts.sum()


def test_strengths_split_the_miss_where_the_ratio_cannot_reach_its_target():
    """Synthetic rounds with UCS = c σ̄_c f(q) and UTS = k σ̄_c. Where UCS/UTS reaches its
    target the next σ̄_c gives the target UTS (and so the target UCS); where the ratio does not
    respond to q (β = ∞ here) the next σ̄_c makes UCS and UTS miss by equal and opposite
    relative errors, and no other σ̄_c has a smaller worse error."""
    from jaxdem.studies.calibrate import _next_strengths

    t = Targets(50e9, None, 63.05e6, 16.42e6)

    def macro(s, q, slope):
        uts = 0.39 * s
        return {"uts": uts, "ucs": uts * 3.0 * (q / 5.0) ** slope}

    s0 = 40e6
    near = [(s0, q, math.inf, macro(s0, q, 0.2)) for q in (2.5, 5.0, 10.0)]
    q, s = _next_strengths(near, t, find_beta=False)
    assert macro(s, q, 0.2)["uts"] == pytest.approx(t.uts, rel=1e-9)
    assert macro(s, q, 0.2)["ucs"] == pytest.approx(t.ucs, rel=1e-9)
    flat = [(s0, q, math.inf, macro(s0, q, 0.0)) for q in (2.5, 5.0, 10.0)]
    q, s = _next_strengths(flat, t, find_beta=False)
    got = macro(s, q, 0.0)
    assert got["ucs"] / t.ucs - 1 == pytest.approx(1 - got["uts"] / t.uts, rel=1e-9)
    assert got["ucs"] < t.ucs  # the ratio 3 is below the target 3.84
    worst = max(abs(got["ucs"] / t.ucs - 1), abs(got["uts"] / t.uts - 1))
    for f in (0.97, 0.99, 1.01, 1.03):
        other = macro(f * s, q, 0.0)
        assert max(abs(other["ucs"] / t.ucs - 1), abs(other["uts"] / t.uts - 1)) > worst


def test_a_calibration_whose_ucs_ignores_the_shear_strength(small, monkeypatch):
    """A material (closed-form stand-in for the simulations) whose UTS is 0.39 σ̄_c and UCS
    3.5 UTS whatever τ̄_c is, as Table 2.2's β = ∞ packing behaves: the target ratio 3.84
    cannot be met, yet both strengths can be within 5 % (±4.6 %). The calibration splits the
    miss, stops varying τ̄_c after the first round and converges within 16 simulations; had
    it set σ̄_c for the UTS alone, the UCS would stay 8.9 % low."""
    from jaxdem.studies import calibrate as cal

    a, _ = small
    k_e = ElasticFit(a, Targets(50e9, None, 100e6, 10e6), Micro()).predict(1.0, 4.0)[0]

    class Closed(cal.Runner):
        def run(self, micros, seeds=None, stage=""):
            out = []
            for m in micros:
                for s in ([0] if seeds is None else seeds):
                    uts = 0.39 * m.sigma_c
                    mac = dict(young_modulus=1.05 * k_e * m.e_c, poisson_ratio=0.3,
                               ucs=3.5 * uts, uts=uts)
                    for mode in ("compression", "tension"):
                        self.history.append(dict(
                            method=self.method, stage=stage, mode=mode, seed=s, e_c=m.e_c,
                            ratio=m.ratio, sigma_c=m.sigma_c, tau_c=m.tau_c, beta=m.beta,
                            peak_stress=mac["ucs" if mode == "compression" else "uts"],
                            young_modulus=mac["young_modulus"], poisson_ratio=0.3,
                            wall_time=0.0, elapsed=0.0))
                    out.append(mac)
            return out

    monkeypatch.setattr(cal, "Runner", Closed)
    t = Targets(1.05 * k_e * 40e9, None, 63.05e6, 16.42e6)
    ds = calibrate(a, t, beta=math.inf)
    assert bool(ds.attrs["converged"]) and int(ds.attrs["simulations"]) <= 16
    err_ucs, err_uts = ds.attrs["ucs_error"], ds.attrs["uts_error"]
    assert abs(err_ucs) <= 0.05 and abs(err_uts) <= 0.05 and err_ucs < 0 < err_uts
    assert ds.attrs["e_c_pa"] == pytest.approx(40e9, rel=0.05)
    stages = list(ds["history_stage"].values)
    assert stages.count("round 1") == 6 and stages.count("round 2") == 2


def test_the_static_model_refuses_bilateral_bonded_contacts():
    """The static predictor iterates Eq. 3's unilateral contacts; the bilateral diagnostic is
    refused, naming the material parameter, before any solve."""
    a = triangular_lattice(4, 4)
    with pytest.raises(ValueError, match="bonded_contact"):
        static_model(Setup(a, material=Material(bonded_contact="bilateral")))
