"""Numerical stress tests (issue 5, section 5): the time step at and just above its limits,
β down to 10⁻³, a 100× stiffness contrast between neighbours, large initial overlaps, impacts
and a wall near the wave speed. Each case runs stably (finite, with a physical bound checked)
or stops with a clear error naming the step (or the parameter) and the cause; none writes NaN
as a result. Then the energy balance: an undamped elastic specimen conserves its energy over
a long run, and in a damped (α = 0.7) compression into the post-peak the work of the platens
equals the kinetic + strain energy + damping + friction + bond dissipation (Eq. 40) + the
shear/bending energy released at breakage (``jaxdem.engine.records.energy_balance``).

Two compiled programs serve all cases (their configurations and shapes are shared): a
bonded pair (2 disks, 1 bond slot, softening branch compiled) and the shipped 212-disk 2D
specimen (25 × 50 mm, 349 bonds) between two platens. No neighbor list (``free_contacts=
False``: jax-md is not imported); a pair of unbonded disks touches through a bond slot that is
already broken (its point contact acts alone, MODEL.md §7). Fixed seeds throughout.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import KN_BAR, R, bond_area

from jaxdem.engine.loop import SimulationUnstable, load_below, run
from jaxdem.engine.records import BALANCE_RECORDS, energy_balance, kinetic_energy, strain_energy
from jaxdem.engine.scene import Scene, build_scene
from jaxdem.engine.state import (
    CAUSE_ENERGY,
    CAUSE_PAIR_OVERLAP,
    CAUSE_WALL_OVERLAP,
    CAUSES,
    ENERGY_FACTOR,
    State,
)
from jaxdem.labtests.uniaxial import specimen_geometry
from jaxdem.physics.bonds import triangle_energy
from jaxdem.physics.contacts import MAX_OVERLAP
from jaxdem.physics.materials import Material, Strength, scaled_strength
from jaxdem.physics.particles import make_particles, prescribe
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import load
from jaxdem.specimens.shipped import shipped_path

SPECIMEN = shipped_path("rect2d_25x50mm_seed0.nc")
NEVER = Strength.gaussian(1e300, 0.0)  # [Pa] a bond no stretch of these runs breaks
KN_C = 5.0e10  # [N/m] 2D point contact K_n = E_c t ("series", Table 2.1)
K_BOND = KN_BAR * bond_area(2)  # [N/m] k̄_n A = 5.0e10
SIGMA_INF = 50e6  # [Pa] σ̄_c(∞), Table 2.2
RECORDS = ("step", "kinetic_energy", "max_speed", "bond_counts") + BALANCE_RECORDS
EVERY = 10  # pair scenes: steps per record (50 records per compiled chunk)
CHUNK = 50


def _finite(records: dict[str, np.ndarray]) -> bool:
    return all(np.all(np.isfinite(v)) for v in records.values())


def _stops_unstable(scene, steps: int, causes, step_below: int, **run_kw):
    """Run ``scene`` and check it stops with SimulationUnstable before ``step_below``, with the
    step in the message, a cause among ``causes`` (codes of CAUSES) and only finite records
    kept; returns the error."""
    with pytest.raises(SimulationUnstable) as info:
        run(scene, steps, **run_kw)
    err = info.value
    assert 0 < err.step < step_below and f"step {err.step}" in str(err)
    assert any(err.cause.startswith(CAUSES[c]) for c in causes)
    assert _finite(err.records)
    return err



# ---------------------------------------------------------------------------------------
# a bonded pair: particle 0 at the origin, particle 1 at 2R + gap on x


def pair(gap: float = 0.0, v1: float = 0.0, v0: float = 0.0, fix0: bool = True,
         beta: float = math.inf, strength: Strength = NEVER,
         material: Material = Material(friction=0.0), **kw) -> Scene:
    """Two disks (R = 1.23 mm) on the x axis joined by one bond slot, undamped; particle 1
    moves along x only (y and rotation held), particle 0 is fixed (``fix0``) or moves along x
    only. ``v0``, ``v1`` initial x-velocities [m/s]. One configuration for every pair."""
    pos = np.array([[0.0, 0.0], [2 * R + gap, 0.0]])
    vel = np.array([[v0, 0.0], [v1, 0.0]])
    p = make_particles(pos, [R, R], velocity=vel)
    p = prescribe(p, np.array([False, True]), (np.nan, 0.0), hold_rotation=True)
    p = prescribe(p, np.array([True, False]), (0.0, 0.0) if fix0 else (np.nan, 0.0),
                  hold_rotation=True)
    return build_scene(p, np.array([[0, 1]]), material=material, beta=beta,
                       normal_strength=strength, shear_strength=NEVER, damping=0.0,
                       free_contacts=False, records=RECORDS, record_every=EVERY,
                       softening=True, **kw)


def broken(scene: Scene) -> State:
    """The scene's initial state with its bond slot already broken: a plain contact."""
    st = scene.state
    return st.set(bonds=st.bonds.set(break_step=jnp.zeros_like(st.bonds.break_step)))


def energy(rec: dict[str, np.ndarray]) -> np.ndarray:
    """Kinetic (central-difference pair, records.kinetic_energy_step) + strain energy [J]."""
    return rec["kinetic_energy_step"] + rec["strain_energy"]


@functools.partial(jax.jit, static_argnums=0)
def _energy_now(cfg, prm, st):
    return kinetic_energy(prm, st) + strain_energy(cfg, prm, st)


def initial_energy(scene: Scene, state: State | None = None) -> float:
    """Kinetic + strain energy of the scene's initial state (or ``state``) [J]."""
    return float(_energy_now(scene.config, scene.params,
                             scene.state if state is None else state))


def with_dt(scene: Scene, dt: float) -> Scene:
    """The scene with its time step replaced after the input checks."""
    return dataclasses.replace(scene, params=scene.params.set(
        dt=jnp.asarray(dt, scene.params.dt.dtype)))


# ---------------------------------------------------------------------------------------
# 1. the time step at and just above the critical one


def test_time_step_at_and_above_the_critical_one():
    """A linear spring (the bond, point contact made negligible, E_c = 1 kPa) between a
    fixed disk and a disk free along x only, launched at 0.01 m/s, undamped.

    The scene's Δt_crit (PFC's min √(m/Σk) over particles, here set by the rotational springs
    although rotation is held) lies below the central-difference limit 2/ω of the x motion,
    ω = √(k̄_n A/m). At Δt = Δt_crit (safety 1) and at 0.98 × 2/ω the run is stable for
    5,000 steps: the scheme's invariant ½m v₋v₊ + ½k x² is conserved to 1e-6 and the
    half-step kinetic energy stays below ½m v₀²/(1 − (ωΔt/2)²), its bound for a launch from
    x = 0 (1.33 and 25 × ½m v₀² at these steps). At 1.02 × 2/ω (forced past the input check)
    the oscillation grows 1.5× a step and the run stops with SimulationUnstable naming the
    step (measured 28: the disks are driven half a radius into each other before the
    velocities overflow) and the cause, keeping only finite records. Δt = 1.0001 Δt_crit is
    refused, naming dt and Δt_crit."""
    mat = Material(friction=0.0, contact_modulus=1e3)
    v = 0.01
    scene = pair(v1=v, material=mat, safety=1.0)
    m = float(scene.state.particles.mass[1])
    omega = math.sqrt((K_BOND + 1e3) / m)
    limit = 2.0 / omega
    assert float(scene.params.dt) == scene.dt_crit
    assert 1.8 * scene.dt_crit < limit < 2.5 * scene.dt_crit  # the estimate is conservative
    e_launch = 0.5 * m * v**2
    for dt in (scene.dt_crit, 0.98 * limit):
        res = run(with_dt(scene, dt), 5000, chunk_records=CHUNK, check_dt=False)
        rec = res.records
        assert _finite(rec)
        e = energy(rec)
        assert np.max(np.abs(e - e_launch)) < 1e-6 * e_launch
        # the half-step velocity peaks at v₀/cos(θ/2), sin(θ/2) = ωΔt/2
        assert rec["kinetic_energy"].max() <= e_launch / (1 - (omega * dt / 2) ** 2) * (1 + 1e-9)
        assert int(res.state.bad_step) == -1
    err = _stops_unstable(with_dt(scene, 1.02 * limit), 5000, CAUSES, 100, chunk_records=CHUNK,
                          check_dt=False)
    assert len(err.records["step"]) == err.step // EVERY
    p = scene.state.particles
    with pytest.raises(ValueError, match=r"dt = .* above the critical time step"):
        build_scene(p, np.array([[0, 1]]), material=mat, free_contacts=False,
                    dt=1.0001 * scene.dt_crit)


def test_a_bounded_blow_up_stops_on_its_kinetic_energy():
    """The spring of the test above, recorded every step, at Δt = 1.00001 × 2/ω (forced past
    the input check): the oscillation grows a few per cent a step, and the velocities stay
    finite and the disks apart (by less than half a radius) for some 780 steps. The scene
    keeps the energy ledger, so the step stops it once its kinetic energy exceeds
    ENERGY_FACTOR × (work supplied + initial energy + floor): with that cause, within a few
    steps (measured: step 5), the records before it kept (finite, below the bound). The same
    scene without the ledger compiles no energy test and runs on until the overlap stops it.
    A normal run of the ledger scene (at its own time step) is not stopped."""
    mat = Material(friction=0.0, contact_modulus=1e3)
    v = 0.01
    records = ("step", "kinetic_energy", "wall_work", "driver_work")

    def spring(records):
        pos = np.array([[0.0, 0.0], [2 * R, 0.0]])
        p = make_particles(pos, [R, R], velocity=np.array([[0.0, 0.0], [v, 0.0]]))
        p = prescribe(p, np.array([False, True]), (np.nan, 0.0), hold_rotation=True)
        p = prescribe(p, np.array([True, False]), (0.0, 0.0), hold_rotation=True)
        return build_scene(p, np.array([[0, 1]]), material=mat, normal_strength=NEVER,
                           shear_strength=NEVER, damping=0.0, free_contacts=False,
                           records=records, record_every=1, safety=1.0)

    scene = spring(records)
    m = float(scene.state.particles.mass[1])
    limit = 2.0 / math.sqrt((K_BOND + 1e3) / m)
    allowance = float(scene.params.energy_allowance)
    assert allowance == pytest.approx(0.5 * m * v**2 + 0.5 * 2 * m * 1e-3**2, rel=1e-6)
    ok = run(scene, 2000, chunk_records=CHUNK)
    assert int(ok.state.bad_step) == -1
    err = _stops_unstable(with_dt(scene, 1.00001 * limit), 5000, (CAUSE_ENERGY,), 100,
                          chunk_records=CHUNK, check_dt=False)
    assert err.cause == CAUSES[CAUSE_ENERGY]
    rec = err.records
    assert len(rec["step"]) == err.step > 0 and _finite(rec)
    assert rec["kinetic_energy"].max() <= ENERGY_FACTOR * allowance
    bare = spring(("step", "kinetic_energy"))
    assert bare.params.energy_allowance is None and bare.state.ledger is None
    late = _stops_unstable(with_dt(bare, 1.00001 * limit), 5000, (CAUSE_PAIR_OVERLAP,), 5000,
                           chunk_records=CHUNK, check_dt=False)
    assert late.step > 100 * err.step


# ---------------------------------------------------------------------------------------
# 2. β down to 1e-3


@pytest.fixture(scope="module")
def beta_1e3():
    beta = 1e-3
    sigma = scaled_strength(SIGMA_INF, beta)  # Eq. 10: 1.580 MPa
    d1 = sigma / KN_BAR
    d2 = d1 * (1 + beta) / beta  # Eq. 8 (A01): 1001 δ̄_1
    e_oab = float(triangle_energy(np.array(SIGMA_INF), bond_area(2), KN_BAR, math.inf))
    return beta, sigma, d1, d2, e_oab


def test_beta_1e3_bond_pulled_to_breakage(beta_1e3):
    """β = 10⁻³ (σ̄_c = 1.58 MPa by Eq. 10; the softening branch δ̄_2 − δ̄_1 = 1000 δ̄_1 =
    7.8e-5 m long, its slope −β k̄_n A = −5e7 N/m): one disk pulled away from a fixed one at
    0.05 m/s. Half way along the branch the dissipated energy is Eq. 40's (to 1e-3); the
    bond breaks when its stretch reaches δ̄_2 (Eq. 8, at most one step's stretch later) having
    dissipated E_oAB = σ̄_c,∞² A/(2k̄_n) = 0.151 J exactly — the same fracture energy as the
    brittle bond, which is what Eq. 10 is for — and the work of the pull equals it (to 1e-3,
    measured 8e-6; the energy balance closes to 1e-4 of it, measured 8e-6)."""
    beta, sigma, d1, d2, e_oab = beta_1e3
    v = 0.05
    scene = pair(v1=v, beta=beta, strength=Strength.gaussian(sigma, 0.0))
    p = prescribe(scene.state.particles, np.array([False, True]), (v, 0.0))
    scene = dataclasses.replace(scene, state=scene.state.set(particles=p))
    dt = float(scene.params.dt)
    n = int(math.ceil(d2 / (v * dt) / (CHUNK * EVERY)) + 1) * CHUNK * EVERY
    res = run(scene, n, chunk_records=CHUNK)
    rec = res.records
    assert _finite(rec)
    b = res.state.bonds
    assert int(b.break_step[0]) > 0 and rec["bond_counts"][-1].tolist() == [0, 1, 1]
    assert d2 <= float(b.stretch[0]) <= d2 + v * dt
    # Eq. 40 (α = 1) half way along the branch: the stretch after step N is (N − 1) v Δt
    k = KN_BAR * bond_area(2)
    dm = (rec["step"] - 1) * v * dt
    mid = int(np.argmin(np.abs(dm - 0.5 * (d1 + d2))))
    t_m = k * (d1 - beta * (dm[mid] - d1))
    eq40 = (0.5 * k * d1**2 + 0.5 * (2 * k * d1 - beta * k * (dm[mid] - d1)) * (dm[mid] - d1)
            - t_m**2 / (2 * k))
    assert rec["bond_dissipation"][mid] == pytest.approx(eq40, rel=1e-3)
    assert rec["bond_dissipation"][-1] == pytest.approx(e_oab, rel=1e-9)
    assert rec["driver_work"][-1] == pytest.approx(e_oab, rel=1e-3)
    bal = energy_balance(rec, initial=initial_energy(scene))
    assert np.max(np.abs(bal["residual"])) < 1e-4 * e_oab


def test_beta_1e3_launched_disk_stops_on_the_softening_branch(beta_1e3):
    """β = 10⁻³: a disk launched away from a fixed one on the bond at 4 m/s (½mv² = 0.100 J,
    less than the bond's fracture energy 0.151 J), undamped, Δt = Δt_crit/50 (so that the
    first step's stretch, 0.36 δ̄_1, resolves the elastic branch). The disk stops on the
    softening branch where the envelope's work equals the launch energy (δ_m to 1e-3,
    measured 5e-5), unloads on the α k̄_n A line and stays bonded, oscillating below δ_m; the
    energy balance (kinetic + strain + Eq. 40) closes to 1e-3 of the launch energy (measured
    4e-5). At the default Δt the first step alone would stretch the bond 22 δ̄_1, skipping the
    elastic branch, which costs ½T₁v₀Δt (1.4 % of the energy here)."""
    beta, sigma, d1, d2, e_oab = beta_1e3
    v1 = 4.0
    scene = pair(v1=v1, beta=beta, strength=Strength.gaussian(sigma, 0.0))
    scene = pair(v1=v1, beta=beta, strength=Strength.gaussian(sigma, 0.0),
                 dt=scene.dt_crit / 50)
    m = float(scene.state.particles.mass[1])
    e0 = 0.5 * m * v1**2
    assert e0 < e_oab
    res = run(scene, 3000, chunk_records=CHUNK)
    rec = res.records
    assert _finite(rec)
    b = res.state.bonds
    assert int(b.break_step[0]) == -1 and rec["bond_counts"][-1].tolist() == [1, 1, 0]
    # envelope work to δ_m: ½T₁δ̄₁ + ½(T₁ + T_m)(δ_m − δ̄₁) = ½mv², T_m = T₁ − βk(δ_m − δ̄₁)
    t1 = sigma * bond_area(2)
    a_ = 0.5 * beta * KN_BAR * bond_area(2)
    s = (t1 - math.sqrt(t1**2 - 4 * a_ * (e0 - 0.5 * t1 * d1))) / (2 * a_)
    assert float(b.max_stretch[0]) == pytest.approx(d1 + s, rel=1e-3)
    assert d1 < float(b.max_stretch[0]) < d2
    assert float(b.stretch[0]) < float(b.max_stretch[0])  # unloaded, elastic again
    bal = energy_balance(rec, initial=e0)
    assert np.max(np.abs(bal["residual"])) < 1e-3 * e0


# ---------------------------------------------------------------------------------------
# 3. impacts near the wave speed; 4. large initial overlaps

C_WAVE = 2 * R * math.sqrt((KN_C + K_BOND) / (2630 * math.pi * R**2))  # [m/s] 6,958: the
# compressional wave speed of a bonded chain (tests/test_dynamics.py), the fastest wave here


@pytest.mark.parametrize("fraction", [0.05, 0.2, 0.5, 1.0])
def test_head_on_impact_near_the_wave_speed(fraction):
    """Two free, unbonded disks (a broken bond slot), one launched at the other at a fraction
    of the chain wave speed c = 2R√((K_n + k̄_n A)/m) = 6,958 m/s, undamped, frictionless.
    The deepest overlap of the linear contact is v√(m/(2K_n)), half the radius at v = 0.25 c.
    At 0.05 c and 0.2 c the run is stable: the velocities are exchanged (to 3 %; measured
    0.25 % and 1.5 %) and the energy is kept to 5 % (measured +0.5 % and −3.0 %: at ωΔt =
    0.8 the contact's closing and opening between steps is an O(ωΔt) error whose sign
    depends on where in a step they fall). At 0.5 c and c the disks would interpenetrate (a
    centre passing through the other disk at c): the run stops with SimulationUnstable at the
    first step whose overlap exceeds half the radius (step 1 here: the disk moves 0.8 and
    1.6 radii a step), naming it and the cause."""
    v = fraction * C_WAVE
    gap = 0.05 * R
    scene = pair(gap=gap, v0=v, fix0=False)
    st = broken(scene)
    dt = float(scene.params.dt)
    m = float(st.particles.mass[0])
    e0 = 0.5 * m * v**2
    deepest = v * math.sqrt(m / (2 * KN_C))
    if deepest < MAX_OVERLAP * R:
        res = run(scene, 1000, chunk_records=CHUNK, state=st)
        rec = res.records
        assert _finite(rec)
        vel = np.asarray(res.state.particles.vel[:, 0])
        np.testing.assert_allclose(vel, [0.0, v], atol=0.03 * v)
        assert rec["kinetic_energy_step"][-1] == pytest.approx(e0, rel=0.05)
        x = np.asarray(res.state.particles.ref + res.state.particles.disp)
        assert x[1, 0] - x[0, 0] > 2 * R  # apart again
    else:
        # at constant speed the overlap passes R/2 after (gap + R/2)/(v Δt) steps
        last = math.ceil((gap + MAX_OVERLAP * R) / (v * dt)) + 1
        err = _stops_unstable(scene, 1000, (CAUSE_PAIR_OVERLAP,), last + 1, chunk_records=CHUNK,
                              state=st)
        assert "overlap" in str(err)


@pytest.mark.parametrize("overlap", [0.1, 0.4])
def test_large_initial_overlap_is_released(overlap):
    """Two unbonded disks (a broken bond slot) at rest, overlapping by 10 % and 40 % of the
    radius (forces of 6e6 and 2.5e7 N), undamped: they fly apart, momentum stays zero, the
    overlap is resolved, and the strain energy ½K_n δ² becomes kinetic energy — to 25 % at
    the default Δt (measured +18 % for both overlaps: released from rest the contact lasts
    two steps at ωΔt = 0.8, and its opening between steps is an O(ωΔt) error), to 2e-3 at
    Δt_crit/20 (measured +2.0e-4)."""
    delta = overlap * R
    scene = pair(gap=-delta, fix0=False)
    st = broken(scene)
    e0 = initial_energy(scene, st)
    assert e0 == pytest.approx(0.5 * KN_C * delta**2, rel=1e-9)
    for dt, tol in ((float(scene.params.dt), 0.25), (scene.dt_crit / 20, 2e-3)):
        res = run(with_dt(scene, dt), 1000, chunk_records=CHUNK, state=st, check_dt=False)
        rec = res.records
        assert _finite(rec)
        vel = np.asarray(res.state.particles.vel[:, 0])
        x = np.asarray(res.state.particles.ref + res.state.particles.disp)
        assert x[1, 0] - x[0, 0] > 2 * R
        assert rec["strain_energy"][-1] == 0.0
        assert rec["kinetic_energy_step"][-1] == pytest.approx(e0, rel=tol)
        assert abs(vel.sum()) < 1e-9 * abs(vel[1])


def test_too_large_overlaps_are_refused():
    """Overlaps past half the smaller radius (and coincident centres) are refused before any
    compute, naming the particles and the overlap; so is a particle overlapping a wall past
    half its radius."""
    for pos in ([[0.0, 0.0], [1.0 * R, 0.0]], [[0.0, 0.0], [0.0, 0.0]]):
        p = make_particles(np.array(pos), [R, R])
        with pytest.raises(ValueError, match="particles 0 and 1 overlap by .* of the smaller "
                                             "radius; at most 0.5"):
            build_scene(p, np.zeros((0, 2)), free_contacts=False)
    p = make_particles(np.array([[0.0, 0.4 * R]]), [R])
    with pytest.raises(ValueError, match="particle 0 overlaps wall 0"):
        build_scene(p, np.zeros((0, 2)), free_contacts=False, dt=1e-8,
                    walls=[Wall.plane((0.0, 0.0), (0.0, 1.0))])


# ---------------------------------------------------------------------------------------
# the 212-disk specimen between two platens (one configuration for all that follows)

SPEC_RECORDS = RECORDS + ("wall_load", "wall_position")
SPEC_EVERY = 100
SPEC_CHUNK = 10  # records per compiled chunk: runs are multiples of 1,000 steps
THERMAL = 1.0  # [m/s] standard deviation of the random initial velocities


@pytest.fixture(scope="module")
def specimen_assembly():
    return load(SPECIMEN)


def specimen(a, v: float = 0.0, damping: float = 0.0, beta: float = 0.1,
             strength: Strength | None = None, friction: float = 0.5,
             thermal: float = 0.0, **kw) -> Scene:
    """The specimen between frictionless platens approaching at ``v`` each [m/s] (0: fixed),
    local damping ``damping``, bond strengths Table 2.2's for β = 0.1 (Eq. 10: 15.08 ± 1.51
    MPa) unless ``strength``, seed 0; ``thermal`` [m/s] random initial velocities (seed 0)."""
    g = specimen_geometry(a)
    vel = np.random.default_rng(0).normal(0.0, thermal, a.position.shape)
    p = make_particles(a.position, a.radius, velocity=vel)
    sig = scaled_strength(SIGMA_INF, beta)
    normal = Strength.gaussian(sig, 0.1 * sig) if strength is None else strength
    shear = Strength.gaussian(320e6, 32e6) if strength is None else strength
    walls = [Wall.plane(tuple(g.lo), (0.0, 1.0), velocity=(0.0, v)),
             Wall.plane(tuple(g.hi), (0.0, -1.0), velocity=(0.0, -v))]
    return build_scene(p, a.bonds, material=Material(friction=friction), beta=beta,
                       normal_strength=normal, shear_strength=shear, seed=0, walls=walls,
                       damping=damping, free_contacts=False, records=SPEC_RECORDS,
                       record_every=SPEC_EVERY, softening=True, **kw)


def test_stiffness_contrast_100x(specimen_assembly):
    """Moduli 100× higher in the left half of the specimen than in the right
    (``stiffness_factor``; the pairs across the interface take the mean, 50.5×). The critical
    time step is set by the stiff half: it lies between that of the all-stiff specimen (the
    uniform one's /10, exactly) and 1.2× it, far below the soft half's. At the default
    0.8 Δt_crit an undamped, frictional scene with random velocities (1 m/s) and unbreakable
    bonds runs stably for 4,000 steps, its energy balance closing to 3e-3 of the initial energy
    (measured 9.9e-4, with 85 % of it dissipated by friction); at the soft half's time step
    (8× too long for the stiff half) it stops with SimulationUnstable naming the step
    (measured 4) and the cause, keeping only finite records."""
    a = specimen_assembly
    stiff = a.position[:, 0] < np.median(a.position[:, 0])
    factor = np.where(stiff, 100.0, 1.0)
    soft = specimen(a, strength=NEVER, thermal=THERMAL)
    hard = specimen(a, strength=NEVER, thermal=THERMAL, stiffness_factor=np.full(len(stiff),
                                                                                  100.0))
    scene = specimen(a, strength=NEVER, thermal=THERMAL, stiffness_factor=factor)
    assert hard.dt_crit == pytest.approx(soft.dt_crit / 10, rel=1e-12)
    assert hard.dt_crit <= scene.dt_crit <= 1.2 * hard.dt_crit < 0.2 * soft.dt_crit
    e0 = initial_energy(scene)
    res = run(scene, 4000, chunk_records=SPEC_CHUNK)
    rec = res.records
    assert _finite(rec)
    bal = energy_balance(rec, initial=e0)
    assert np.max(np.abs(bal["residual"])) < 3e-3 * e0
    _stops_unstable(with_dt(scene, float(soft.params.dt)), 4000, CAUSES, 4000,
                    chunk_records=SPEC_CHUNK, check_dt=False)


def test_wall_at_the_wave_speed_is_refused_or_stopped(specimen_assembly):
    """Platens driven into the specimen at the chain wave speed c = 6,958 m/s (no material
    can follow: the particles at a platen would need c to keep up). At the default time step
    a platen would move half a mean radius a step (more than half the smallest): the scene is
    refused before any compute, naming the wall, its speed and the cause. At Δt = 0.1 Δt_crit
    (0.05 mean radii a step) the run starts and stops with SimulationUnstable at the first
    step where a particle overlaps a platen by half its radius (measured: step 6), naming the
    step and the cause; the records kept are finite."""
    a = specimen_assembly
    with pytest.raises(ValueError, match=r"wall 0 would move .* cannot follow"):
        specimen(a, v=C_WAVE)
    probe = specimen(a)
    scene = specimen(a, v=C_WAVE, dt=0.1 * probe.dt_crit)
    _stops_unstable(scene, 2000, (CAUSE_WALL_OVERLAP,), 100, chunk_records=SPEC_CHUNK)


@pytest.mark.parametrize("fraction", [0.02, 0.1])
def test_fast_wall_energy_bounded_by_its_work_or_stopped(specimen_assembly, fraction):
    """Platens driven into the specimen at 2 % and 10 % of the wave speed (139 and 696 m/s,
    some 3,000 and 14,000 × a quasi-static platen, no ramp), undamped, frictional, breakable
    bonds (β = 0.1). At 2 % the run is stable for 1,000 steps although the specimen is
    shattered (every bond breaks, the platens close by half its height): what it holds and
    has dissipated is the platens' work, to 1 % of it (measured 0.22 %), mostly kinetic. At
    10 % the particles ahead of a platen are driven into each other: the run stops with
    SimulationUnstable at step 45, where two of them first overlap by half a radius, naming
    the step and the cause; nothing non-finite is kept."""
    a = specimen_assembly
    scene = specimen(a, v=fraction * C_WAVE)
    if fraction < 0.05:
        e0 = initial_energy(scene)
        res = run(scene, 1000, chunk_records=SPEC_CHUNK)
        rec = res.records
        assert _finite(rec)
        bal = energy_balance(rec, initial=e0)
        w = rec["wall_work"][-1]
        assert w > 1e4 and rec["bond_counts"][-1, 2] == a.n_bonds
        assert np.max(np.abs(bal["residual"])) < 1e-2 * w
        assert rec["kinetic_energy_step"][-1] > 0.5 * w
    else:
        _stops_unstable(scene, 1000, (CAUSE_PAIR_OVERLAP,), 200, chunk_records=SPEC_CHUNK)


def test_energy_balance_damped_compression(specimen_assembly):
    """The energy balance of an unconfined compression into the post-peak: platens at
    0.1 m/s each (ramped over 1,000 steps), local damping α = 0.7, β = 0.1 with Table 2.2's
    bond strengths (Eq. 10, 15.08 ± 1.51 MPa), friction 0.5, run until the load has fallen to
    70 % of its peak (10,000 steps). At every record (every 100 steps) the platens' work
    equals kinetic + strain energy + damping + friction + bond dissipation (Eq. 40) + the
    shear/bending energy released at breakage, to 5e-4 of the final work (measured max
    1.1e-4 of W = 198 J; at the end W splits 44 % damping, 30 % strain, 12 % break release,
    8 % friction, 5 % Eq. 40, 1 % kinetic). The ledger's wall work agrees with ∫P d(approach)
    from the recorded loads and platen positions (trapezoids) to 1e-3 (measured 1.3e-4)."""
    a = specimen_assembly
    scene = specimen(a, v=0.1, damping=0.7, ramp_steps=1000)
    e0 = initial_energy(scene)
    res = run(scene, 40_000, chunk_records=SPEC_CHUNK, stop=load_below(0.7))
    rec = res.records
    assert res.stopped_by == "stop condition"
    assert _finite(rec)
    load_ = rec["wall_load"].mean(1)
    k = int(np.argmax(load_))
    assert 0 < k < len(load_) - 1 and load_[-1] < 0.7 * load_[k]
    assert rec["bond_counts"][-1, 2] > 0 and rec["bond_counts"][-1, 1] > 0
    bal = energy_balance(rec, initial=e0)
    w = rec["wall_work"][-1]
    assert np.max(np.abs(bal["residual"])) < 5e-4 * w
    for name in ("damping_work", "friction_work", "bond_dissipation", "bond_break_energy"):
        assert np.all(np.diff(rec[name]) >= -1e-12 * w), name  # dissipation only grows
        assert rec[name][-1] > 0.01 * w, name
    pos = rec["wall_position"][:, :, 1]
    approach = (pos[:, 0] - pos[0, 0]) - (pos[:, 1] - pos[0, 1])
    w_rec = np.sum(0.5 * (load_[1:] + load_[:-1]) * np.diff(approach))
    assert w_rec == pytest.approx(w - rec["wall_work"][0], rel=1e-3)


@pytest.mark.parametrize("safety", [0.2, 0.8])
def test_undamped_elastic_specimen_conserves_energy(specimen_assembly, safety):
    """The specimen undamped, frictionless, with unbreakable bonds, between fixed platens,
    with random velocities (1 m/s, seed 0): kinetic (records.kinetic_energy_step) + strain
    energy over 20,000 steps, from the first record on. At Δt = 0.2 Δt_crit it is conserved
    to 2e-3 (measured 3.7e-4). At the default 0.8 Δt_crit it is not conserved tightly: the
    bonded pairs' point contacts (bilinear springs) open and close between steps and the
    energy grows, by 10 % at most (measured 5.8 %; about Δt³: over 40,000 steps 9.1 %, 1.2 %
    and 0.13 % at 0.8, 0.4 and 0.2 Δt_crit), stably."""
    a = specimen_assembly
    scene = specimen(a, strength=NEVER, friction=0.0, thermal=THERMAL, safety=safety)
    res = run(scene, 20_000, chunk_records=SPEC_CHUNK)
    rec = res.records
    assert _finite(rec)
    assert rec["friction_work"][-1] == 0.0 and rec["bond_counts"][-1, 2] == 0
    e = energy(rec)
    drift = np.abs(e - e[0]).max() / e[0]
    assert drift < (2e-3 if safety < 0.5 else 0.1)
    assert rec["kinetic_energy"][-1] > 0.1 * e[0]  # still moving: nothing is lost
