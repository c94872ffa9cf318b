"""Dynamics against closed forms: elastic collisions (energy, momentum, velocity exchange,
90° scattering), an elastic wave in a bonded chain (speed a√(k/m), impedance √(km)), and the
half cycle of an oscillator with PFC local damping."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import KN_BAR, UNBREAKABLE, R, bond_area, bonded_pair, scan

from jaxdem.engine.loop import run
from jaxdem.engine.scene import build_scene
from jaxdem.engine.step import make_step
from jaxdem.physics.materials import Material
from jaxdem.physics.particles import make_particles, prescribe

KN_C = {2: 5.0e10, 3: 1.23e8}  # [N/m] point-contact K_n, 'series' (2D: E_c t; 3D: 2E_c R)


@pytest.mark.parametrize("dim", [2, 3])
def test_elastic_collisions_conserve_energy(dim):
    """Undamped, frictionless, unbonded collisions (free contacts through the neighbor list)
    over 1e4 steps. Head-on, equal masses: the velocities are exchanged. Oblique with impact
    parameter b = R: the target leaves along the line of centres at 30° with speed v cos 30°
    and the projectile at 90° to it. Kinetic energy is conserved within 1e-3 (central
    differences through a contact that switches on and off: an O((ω Δt)²) error, here
    ~1e-4), momentum to round-off."""
    gap = 0.02 * R
    b = R
    d = 2 * R + gap
    v0 = 1.0
    pos = np.zeros((4, dim))
    vel = np.zeros((4, dim))
    pos[0, 0] = -d  # pair 1: head-on, 1 at rest
    vel[0, 0] = v0
    pos[2, :2] = [-np.sqrt(d**2 - b**2), 10 * R]  # pair 2: oblique, 3 at rest
    pos[3, :2] = [0.0, 10 * R + b]
    vel[2, 0] = v0
    p = make_particles(pos, [R] * 4, velocity=vel)
    m = float(p.mass[0])
    dt = 0.025 * np.sqrt(m / KN_C[dim])
    scene = build_scene(p, np.zeros((0, 2)), material=Material(friction=0.0), damping=0.0,
                        dt=dt, free_contacts=True, records=("step", "kinetic_energy"),
                        record_every=100)
    # contact after ~gap/v0, well inside the run
    assert gap / v0 < 0.5 * 10_000 * dt
    res = run(scene, 10_000, chunk_records=100)
    ke = res.records["kinetic_energy"]
    ke0 = 0.5 * m * 2 * v0**2
    assert ke[0] == pytest.approx(ke0, rel=1e-12)
    assert ke.min() < 0.99 * ke0  # the contacts did store energy on the way
    assert abs(ke[-1] - ke0) / ke0 < 1e-3
    v = np.asarray(res.state.particles.vel)
    w = np.asarray(res.state.particles.angvel)
    np.testing.assert_allclose(v.sum(0), [2 * v0] + [0.0] * (dim - 1), rtol=0, atol=1e-12)
    assert np.max(np.abs(w)) * R < 1e-9 * v0  # frictionless, central forces: no spin
    tol = 1e-3 * v0
    np.testing.assert_allclose(v[0], 0.0, atol=tol)
    np.testing.assert_allclose(v[1], np.eye(dim)[0] * v0, atol=tol)
    c30, s30 = np.cos(np.pi / 6), np.sin(np.pi / 6)
    np.testing.assert_allclose(v[3, :2], v0 * c30 * np.array([c30, s30]), atol=tol)
    np.testing.assert_allclose(v[2, :2], v0 * np.array([1 - c30**2, -c30 * s30]), atol=tol)
    assert abs(np.dot(v[2], v[3])) < tol * v0


N_CHAIN = 100
PROBES = (40, 80)


@functools.cache
def _chain_fn(cfg, n_steps):
    step = make_step(cfg)
    probes = jnp.array(PROBES)

    def body(carry, _):
        prm, st = carry
        st = step(prm, st)
        return (prm, st), (st.particles.vel[probes, 0], st.particles.force[0, 0])

    return jax.jit(lambda prm, st: jax.lax.scan(body, (prm, st), None, length=n_steps)[1])


def test_bonded_chain_wave_speed_and_impedance():
    """A line of 100 bonded disks (2D, undamped, unbreakable, β = ∞); particle 0 is given a
    step velocity v₀. The front travels at c = a√(k/m) (a = 2R) with k = K_n + k̄_n A when
    the pulse is compressive (bond and point contact in parallel) and k = k̄_n A when it is
    tensile (contacts carry no tension); the driver feels the chain's impedance,
    F = √(k m) v₀. The arrival is taken where the velocity reaches v₀/3, the centre of the
    Airy-shaped front of a monatomic chain (∫₀^∞ Ai = 1/3)."""
    pos = np.zeros((N_CHAIN, 2))
    pos[:, 0] = np.arange(N_CHAIN) * 2 * R
    bonds = np.stack([np.arange(N_CHAIN - 1), np.arange(1, N_CHAIN)], 1)
    v0 = 0.01
    p = make_particles(pos, [R] * N_CHAIN)
    p = prescribe(p, np.arange(N_CHAIN) == 0, np.array([v0, 0.0]))
    scene = build_scene(p, bonds, normal_strength=UNBREAKABLE, shear_strength=UNBREAKABLE,
                        damping=0.0, free_contacts=False, records=("step",))
    m = float(p.mass[0])
    dt = float(scene.params.dt)
    a = 2 * R
    k_bond = KN_BAR * bond_area(2)
    n_steps = 300
    t = (np.arange(n_steps) + 1) * dt
    fn = _chain_fn(scene.config, n_steps)
    for sign, k in ((1.0, KN_C[2] + k_bond), (-1.0, k_bond)):
        pv = np.zeros((N_CHAIN, 2))
        pv[0, 0] = sign * v0
        st = scene.state.set(particles=scene.state.particles.set(
            prescribed_vel=jnp.asarray(pv)))
        vel, f0 = (np.asarray(x) for x in fn(scene.params, st))
        c = a * np.sqrt(k / m)
        t_far = PROBES[1] * a / c
        # the probes see the front before the run ends, the driver no echo of the far end
        assert t_far < 0.9 * t[-1] and 2 * (N_CHAIN - 1) * a / c > t[-1]
        arrive = [t[np.argmax(sign * vel[:, i] >= v0 / 3)] for i in range(len(PROBES))]
        assert np.all((sign * vel).max(axis=0) >= v0 / 3)
        for n_i, t_i in zip(PROBES, arrive, strict=True):
            assert t_i == pytest.approx(n_i * a / c, rel=0.03)
        speed = (PROBES[1] - PROBES[0]) * a / (arrive[1] - arrive[0])
        assert speed == pytest.approx(c, rel=0.03)
        # the driver pushes (pulls) against the impedance √(k m): average over the late half
        late = t > 0.5 * t[-1]
        assert -np.mean(f0[late]) == pytest.approx(sign * np.sqrt(k * m) * v0, rel=0.03)
    # the two speeds differ by √((K_n + k̄_n A)/(k̄_n A)) = √2: the contact matters
    assert np.sqrt((KN_C[2] + k_bond) / k_bond) == pytest.approx(np.sqrt(2.0), rel=1e-3)


@pytest.mark.parametrize("alpha", [0.0, 0.7])
def test_local_damping_half_cycle(alpha):
    """A disk on one bond (the other end fixed), launched outward at v₀, oscillates on the
    bond spring k = k̄_n A. PFC local damping F_d = −α|F| sign(v) stiffens the outward
    quarter cycle to (1+α)k and softens the return to (1−α)k, so the amplitude is
    v₀/(ω√(1+α)), the return speed v₀√((1−α)/(1+α)) and the quarter periods
    π/(2ω√(1±α)), ω = √(k/m)."""
    v0 = 0.01
    probe = bonded_pair(2, driven=False, normal_strength=UNBREAKABLE,
                        shear_strength=UNBREAKABLE)
    dt = probe.dt_crit / 100  # resolve the oscillation (~300 steps per quarter)
    scene = bonded_pair(2, v1=[v0, 0.0], driven=False, damping=alpha, dt=dt,
                        normal_strength=UNBREAKABLE, shear_strength=UNBREAKABLE)
    m = float(scene.state.particles.mass[1])
    k = KN_BAR * bond_area(2)
    omega = np.sqrt(k / m)
    _, tr = scan(scene, 20000)
    x = tr["stretch"]  # the spring's own extension (see test_validation for its offset)
    v = tr["vel1"][:, 0]
    t = np.arange(len(x)) * dt  # time of the configuration the step's forces used
    i_max = int(np.argmax(x > 0) + np.argmax(np.diff(x[np.argmax(x > 0):]) <= 0))
    back = np.argmax((np.arange(len(x)) > i_max) & (x <= 0))
    assert 0 < i_max < back
    assert x[i_max] == pytest.approx(v0 / (omega * np.sqrt(1 + alpha)), rel=1e-4)
    assert t[i_max] == pytest.approx(np.pi / (2 * omega * np.sqrt(1 + alpha)), rel=1e-2)
    t_back = np.pi / (2 * omega) * (1 / np.sqrt(1 + alpha) + 1 / np.sqrt(1 - alpha))
    assert t[back] == pytest.approx(t_back, rel=1e-2)
    v_back = np.max(-v[i_max:back + 1])
    assert v_back == pytest.approx(v0 * np.sqrt((1 - alpha) / (1 + alpha)), rel=1e-3)
    assert not tr["broken"].any()
