"""The spectral critical time step 2/ω_max (engine.stability): the closed form of a bonded
pair, the limit the central differences really have on a lattice, and its refusals."""

import jax

jax.config.update("jax_enable_x64", True)

import math  # noqa: E402

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import UNBREAKABLE, R  # noqa: E402

from jaxdem.engine.scene import build_scene, contact_pairs  # noqa: E402
from jaxdem.engine.step import make_step  # noqa: E402
from jaxdem.labtests.loading import Loading  # noqa: E402
from jaxdem.physics.particles import make_particles, prescribe  # noqa: E402

SQUEEZE = 1.0 - 1e-7  # centres brought 1e-7 closer than touching: every point contact closed


def _scene(pos, rad, time_step="spectral", **kw):
    pairs = contact_pairs(pos, rad, 1e-6)
    p = kw.pop("particles", None) or make_particles(pos, rad)
    base = dict(free_contacts=False, damping=0.0, records=("step",), record_every=10,
                normal_strength=UNBREAKABLE, shear_strength=UNBREAKABLE)
    base.update(kw)
    return build_scene(p, pairs, time_step=time_step, **base)


@pytest.mark.parametrize("dim", [2, 3])
def test_a_bonded_pair_with_spins_held_has_the_closed_form_limit(dim):
    # two equal free particles, rotations held: the stretch mode has ω² = 2 K_N/m (K_N the
    # bond's and the point contact's normal springs together, stiffer than the shear ones),
    # so 2/ω_max = √(2 m/K_N), √2 times PFC's √(m/Σk) = √(m/K_N)
    pos = np.zeros((2, dim))
    pos[1, 0] = 2 * R * SQUEEZE
    rad = np.full(2, R)
    p = prescribe(make_particles(pos, rad), np.ones(2, bool), np.full(dim, np.nan))
    sc = _scene(pos, rad, particles=p)
    bp = sc.params.bonds
    k_n = float(bp.kn_c[0]) + float(bp.kn_a[0])
    m = float(sc.state.particles.mass[0])
    np.testing.assert_allclose(sc.dt_crit, math.sqrt(2 * m / k_n), rtol=1e-6)
    pfc = _scene(pos, rad, time_step="pfc", particles=p)
    # PFC's estimate also takes the (held) spins' √(I/Σk_r), which is the smaller in 3D
    assert pfc.dt_crit <= math.sqrt(m / k_n) * (1 + 1e-9)
    if dim == 2:
        np.testing.assert_allclose(sc.dt_crit / pfc.dt_crit, math.sqrt(2.0), rtol=1e-6)
    np.testing.assert_allclose(float(sc.params.dt), 0.8 * sc.dt_crit, rtol=1e-12)


def _lattice(nx=6, ny=5, r=1.2e-3):
    """A bonded triangular lattice whose point contacts are just open (centres 1e-7 apart
    beyond touching): the motions below stay far smaller than the gaps, so the springs are
    the bonds' alone and the system is linear."""
    pts = [((2 * i + (j % 2)) * r + r, j * math.sqrt(3) * r + r)
           for j in range(ny) for i in range(nx)]
    return np.array(pts) * (2.0 - SQUEEZE), np.full(nx * ny, r)


def _growth(sc, dt, steps=2000):
    """Largest kinetic energy over the last quarter of ``steps`` undamped steps from small
    random velocities, over the largest of the first quarter (a bounded motion keeps the
    ratio near 1, an unstable one grows it every step)."""
    rng = np.random.default_rng(3)
    p = sc.state.particles
    v0 = jnp.asarray(1e-9 * rng.standard_normal(p.vel.shape))
    w0 = jnp.asarray(1e-6 * rng.standard_normal(p.angvel.shape))
    st = sc.state.set(particles=p.set(vel=v0, angvel=w0))
    prm = sc.params.set(dt=jnp.asarray(dt))
    step = make_step(sc.config)

    def body(s, _):
        s = step(prm, s)
        q = s.particles
        ke = jnp.sum(q.mass[:, None] * q.vel**2) + jnp.sum(q.inertia * q.angvel**2)
        return s, ke

    _, ke = jax.lax.scan(body, st, None, length=steps)
    ke = np.asarray(ke)
    if not np.all(np.isfinite(ke)):
        return np.inf
    return float(ke[-steps // 4:].max() / ke[:steps // 4].max())


def test_the_lattice_is_stable_just_below_the_spectral_limit_and_blows_up_just_above():
    pos, rad = _lattice()
    sc = _scene(pos, rad)
    pfc = _scene(pos, rad, time_step="pfc")
    assert sc.dt_crit > 1.3 * pfc.dt_crit  # PFC's estimate is a lower bound, well below
    below = _growth(sc, 0.97 * sc.dt_crit)
    above = _growth(sc, 1.03 * sc.dt_crit)
    assert below < 10.0
    assert above > 1e12


def test_refusals():
    pos, rad = _lattice(3, 2)
    with pytest.raises(ValueError, match="time_step must be one of"):
        _scene(pos, rad, time_step="yade")
    with pytest.raises(ValueError, match="mass_scaling .* needs time_step='pfc'"):
        _scene(pos, rad, mass_scaling=True, dt=1e-8)
    sc = _scene(pos, rad)
    with pytest.raises(ValueError, match="above the spectral critical time step"):
        _scene(pos, rad, dt=1.01 * sc.dt_crit)
    with pytest.raises(ValueError, match=r"safety \(with time_step 'spectral'\)"):
        Loading(time_step="spectral", safety=0.8)
    with pytest.raises(ValueError, match="time_step must be one of"):
        Loading(time_step="exact")
