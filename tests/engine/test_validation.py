"""Input checks (before any compute, errors naming the parameter), the critical time step,
and the detection of a run driven unstable."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import KN_BAR, R, bond_area, bond_inertia, bonded_pair, scan

from jaxdem.engine.loop import SimulationUnstable, run
from jaxdem.engine.scene import build_scene
from jaxdem.physics.materials import Material, Strength, scaled_strength
from jaxdem.physics.particles import make_particles
from jaxdem.physics.walls import Wall

NEVER_BREAKS = Strength.gaussian(1e300, 0.0)  # [Pa] survives any stretch a blow-up reaches
KN_C = {2: 5.0e10, 3: 1.23e8}  # [N/m] point-contact K_n, 'series' (2D: E_c t; 3D: 2E_c R)


def two(dim=2):
    pos = np.zeros((2, dim))
    pos[1, 0] = 2 * R
    return pos


@pytest.mark.parametrize("radius", [0.0, -1e-3, math.nan])
def test_bad_radius(radius):
    with pytest.raises(ValueError, match="radius"):
        make_particles(two(), [R, radius])


@pytest.mark.parametrize("dim", [2, 3])
def test_nan_position(dim):
    pos = two(dim)
    pos[1, 1] = np.nan
    with pytest.raises(ValueError, match="position"):
        make_particles(pos, [R, R])
    # also caught by build_scene for particles assembled by hand
    p = make_particles(two(dim), [R, R])
    p = p.set(ref=p.ref.at[0, 0].set(np.inf))
    with pytest.raises(ValueError, match="position"):
        build_scene(p, np.array([[0, 1]]))


def test_nan_velocity():
    v = np.zeros((2, 2))
    v[0, 0] = np.nan
    with pytest.raises(ValueError, match="velocity"):
        make_particles(two(), [R, R], velocity=v)


@pytest.mark.parametrize("beta", [0.0, -0.1, math.nan])
def test_bad_beta(beta):
    with pytest.raises(ValueError, match="beta"):
        scaled_strength(50e6, beta)
    p = make_particles(two(), [R, R])
    with pytest.raises(ValueError, match="beta"):
        build_scene(p, np.array([[0, 1]]), beta=beta, free_contacts=False)


def test_bad_friction():
    with pytest.raises(ValueError, match="friction"):
        Material(friction=-1.0)
    p = make_particles(two(), [R, R])
    wall = Wall.plane((0.0, -R), (0.0, 1.0), friction=-0.5)
    with pytest.raises(ValueError, match="friction"):
        build_scene(p, np.array([[0, 1]]), walls=[wall], free_contacts=False)


@pytest.mark.parametrize("kw,name", [
    (dict(damping=1.0), "damping"),
    (dict(damping=-0.1), "damping"),
    (dict(normal_strength=Strength.gaussian(-1e6, 0.0)), "strength mean"),
    (dict(shear_strength=Strength.gaussian(1e6, -1.0)), "strength std"),
    (dict(safety=0.0), "safety"),
])
def test_other_scene_parameters(kw, name):
    p = make_particles(two(), [R, R])
    with pytest.raises(ValueError, match=name):
        build_scene(p, np.array([[0, 1]]), free_contacts=False, **kw)


@pytest.mark.parametrize("dim", [2, 3])
def test_critical_time_step_and_refused_dt(dim):
    """Δt_crit = min(√(m/Σk), √(I/Σk_r)) (PFC estimate) with Σk = K_n + k̄_n A and Σk_r =
    k̄_n I + k̄_s J + (K_s + k̄_s A) R² for a bonded pair (MODEL.md §14.1; translation governs
    in 2D, rotation in 3D); the default step is 0.8 Δt_crit; a Δt above Δt_crit is refused,
    naming ``dt``."""
    scene = bonded_pair(dim)
    m = float(scene.state.particles.mass[1])
    inertia = float(scene.state.particles.inertia[1])
    k = KN_C[dim] + KN_BAR * bond_area(dim)
    ks_bar = KN_BAR / 4.0
    polar = 0.0 if dim == 2 else 2.0 * bond_inertia(dim)
    k_rot = KN_BAR * bond_inertia(dim) + ks_bar * polar \
        + (KN_C[dim] / 4.0 + ks_bar * bond_area(dim)) * R**2
    expected = min(math.sqrt(m / k), math.sqrt(inertia / k_rot))
    assert math.sqrt(m / k) < math.sqrt(inertia / k_rot) if dim == 2 else \
        math.sqrt(m / k) > math.sqrt(inertia / k_rot)
    assert scene.dt_crit == pytest.approx(expected, rel=1e-12)
    assert float(scene.params.dt) == pytest.approx(0.8 * scene.dt_crit, rel=1e-12)
    p = scene.state.particles
    with pytest.raises(ValueError, match="dt"):
        build_scene(p, np.array([[0, 1]]), free_contacts=False, dt=10 * scene.dt_crit)
    with pytest.raises(ValueError, match="dt"):
        build_scene(p, np.array([[0, 1]]), free_contacts=False, dt=-1e-9)


RECORDS = ("step", "kinetic_energy", "max_speed")


def _oscillating_pair(dim, every=10):
    """A free disk on an unbreakable bond, launched outward, undamped."""
    v = np.zeros(dim)
    v[0] = 0.01
    return bonded_pair(dim, v1=v, driven=False, normal_strength=NEVER_BREAKS,
                       shear_strength=NEVER_BREAKS, records=RECORDS, record_every=every)


@pytest.mark.parametrize("dim", [2, 3])
def test_stable_at_default_dt(dim):
    """At the default 0.8 Δt_crit the undamped bond oscillator stays bounded over 2e4 steps:
    kinetic energy below 2 × the launch energy ½mv₀², amplitude below 2 × v₀/ω_t, no decay.
    (Not a conservation test: with ω_c Δt = 0.8 the switching of the bilinear bond + contact
    spring makes the central-difference energy wander by up to ~70 % for other stiffness
    ratios, bounded; an unstable step grows it ~100× per step, see below.)"""
    v = np.zeros(dim)
    v[0] = 0.01
    scene = bonded_pair(dim, v1=v, driven=False, normal_strength=NEVER_BREAKS,
                        shear_strength=NEVER_BREAKS)
    m = float(scene.state.particles.mass[1])
    ke0 = 0.5 * m * 0.01**2
    _, tr = scan(scene, 20_000)
    ke = 0.5 * m * np.sum(tr["vel1"] ** 2, axis=1)
    assert np.all(np.isfinite(ke))
    assert ke.max() < 2.0 * ke0
    assert ke[-1000:].max() > 0.5 * ke0
    assert np.max(np.abs(tr["stretch"])) < 2 * 0.01 * np.sqrt(m / (KN_BAR * bond_area(dim)))


@pytest.mark.parametrize("dim", [2, 3])
def test_unstable_run_raises(dim):
    """Δt forced to 10 Δt_crit (params replaced after the checks): the oscillation grows by
    ~(ωΔt)² per step until the velocities overflow; the run stops with SimulationUnstable
    naming the first bad step (an int) and keeping only records from before it."""
    scene = _oscillating_pair(dim)
    bad = dataclasses.replace(scene, params=scene.params.set(dt=scene.params.dt * 10))
    with pytest.raises(SimulationUnstable) as info:
        run(bad, 5000, chunk_records=100, check_dt=False)  # past the dt check on purpose
    err = info.value
    assert isinstance(err.step, int) and not isinstance(err.step, bool)
    assert 0 <= err.step < 5000
    steps = err.records["step"]
    assert set(err.records) == set(RECORDS)
    assert len(steps) == err.step // 10
    assert np.all(steps <= err.step) and np.all(np.diff(steps) == 10)
    assert str(err.step) in str(err)


@pytest.mark.parametrize("dim", [2])
def test_unstable_run_keeps_only_finite_records(dim):
    """Recording every step keeps the records up to the last finite-velocity state; those
    with |v| between ~1e154 and 1e308 have an infinite kinetic energy and speed norm."""
    scene = _oscillating_pair(dim, every=1)
    bad = dataclasses.replace(scene, params=scene.params.set(dt=scene.params.dt * 10))
    with pytest.raises(SimulationUnstable) as info:
        run(bad, 5000, chunk_records=100, check_dt=False)  # past the dt check on purpose
    for name, values in info.value.records.items():
        assert np.all(np.isfinite(values)), name


def test_a_time_step_raised_after_the_build_is_refused_before_any_compute():
    """A scene whose dt was raised past its critical step after the build (a hand-edited
    scene) is refused by the loops, naming dt and the critical step, before a step runs."""
    from jaxdem.engine.loop import run_batch

    scene = _oscillating_pair(2)
    bad = dataclasses.replace(scene, params=scene.params.set(dt=scene.params.dt * 3))
    with pytest.raises(ValueError, match="above the scene's critical time step"):
        run(bad, 100)
    with pytest.raises(ValueError, match="set after the build"):
        run_batch([scene, bad], 100)
