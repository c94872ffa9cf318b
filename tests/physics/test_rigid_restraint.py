"""The rigid-motion filter (a disk between frictionless walls: its sideways drift and rolling
meet no resistance): the projection's properties, and a bonded lattice stepped with it."""

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import UNBREAKABLE, triangular_lattice  # noqa: E402

from jaxdem.engine.scene import build_scene  # noqa: E402
from jaxdem.engine.step import make_step  # noqa: E402
from jaxdem.physics.integrator import remove_rigid_motion  # noqa: E402
from jaxdem.physics.particles import make_particles  # noqa: E402


def _moving(seed: int = 0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 0.02, (30, 2))
    p = make_particles(x, rng.uniform(5e-4, 1e-3, 30))
    return p.set(vel=jnp.asarray(rng.normal(0, 1, (30, 2))),
                 angvel=jnp.asarray(rng.normal(0, 100, 30)))


def _momenta(p):
    m = np.asarray(p.mass)
    x = np.asarray(p.ref + p.disp)
    v = np.asarray(p.vel)
    c = (m[:, None] * x).sum(0) / m.sum()
    r = x - c
    lz = np.sum(m * (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0]) + np.asarray(p.inertia)
                * np.asarray(p.angvel))
    ke = 0.5 * np.sum(m[:, None] * v**2) + 0.5 * np.sum(np.asarray(p.inertia)
                                                          * np.asarray(p.angvel) ** 2)
    return (m * v[:, 0]).sum(), (m * v[:, 1]).sum(), lz, ke


def test_the_filter_removes_sideways_momentum_and_spin_and_nothing_else():
    p = _moving()
    px0, py0, _, ke0 = _momenta(p)
    q = remove_rigid_motion(p, (0,), True)
    px, py, lz, ke = _momenta(q)
    scale = np.sum(np.asarray(p.mass))
    assert abs(px) < 1e-12 * scale and abs(lz) < 1e-12 * scale
    assert py == pytest.approx(py0, rel=1e-12)  # the loading axis is left alone
    assert ke < ke0
    # a projection: filtering again changes nothing
    r = remove_rigid_motion(q, (0,), True)
    np.testing.assert_allclose(np.asarray(r.vel), np.asarray(q.vel), atol=1e-12)
    np.testing.assert_allclose(np.asarray(r.angvel), np.asarray(q.angvel), atol=1e-9)


def test_a_pure_rigid_motion_is_removed_entirely():
    p = _moving()
    x = np.asarray(p.ref)
    m = np.asarray(p.mass)
    c = (m[:, None] * x).sum(0) / m.sum()
    om, vx = 40.0, 0.3
    v = np.stack([vx - om * (x[:, 1] - c[1]), om * (x[:, 0] - c[0])], 1)
    p = p.set(vel=jnp.asarray(v), angvel=jnp.full(30, om))
    q = remove_rigid_motion(p, (0,), True)
    np.testing.assert_allclose(np.asarray(q.vel), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.asarray(q.angvel), 0.0, atol=1e-9)


def test_a_restrained_scene_does_not_drift_or_roll():
    """A free bonded lattice set drifting and spinning as a rigid body keeps that motion
    without the restraint (nothing resists it) and loses it in the first step with it."""
    a = triangular_lattice(5, 4)
    out = {}
    for restrain in (((), False), ((0,), True)):
        p = make_particles(a.position, a.radius)
        c = a.position.mean(0)
        om = 20.0
        v = np.stack([0.2 - om * (a.position[:, 1] - c[1]), om * (a.position[:, 0] - c[0])], 1)
        p = p.set(vel=jnp.asarray(v), angvel=jnp.full(a.n_particles, om))
        sc = build_scene(p, a.bonds, normal_strength=UNBREAKABLE, shear_strength=UNBREAKABLE,
                         free_contacts=False, records=(), restrain=restrain)
        assert sc.config.restrain_axes == restrain[0]
        step = jax.jit(make_step(sc.config))
        st = sc.state
        for _ in range(20):
            st = step(sc.params, st)
        out[restrain[1]] = _momenta(st.particles)
    assert abs(out[False][0]) > 1e-3 * abs(out[False][3]) ** 0.5  # still drifting
    px, _, lz, ke = out[True]
    assert ke < 1e-9 * out[False][3]
    assert abs(px) < 1e-9 * abs(out[False][0]) and abs(lz) < 1e-9 * abs(out[False][2])
