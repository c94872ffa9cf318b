"""float32 scenes: positions kept as reference + displacement keep quasi-static increments,
and the bond law holds to float32 accuracy."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from jaxdem.engine.loop import run
from jaxdem.engine.scene import build_scene
from jaxdem.physics.bonds import dissipated_energy, triangle_energy
from jaxdem.physics.materials import Strength, scaled_strength
from jaxdem.physics.particles import make_particles, prescribe

R = 1.23e-3


def _pair(dim: int, beta: float, offset: float, speed: float):
    pos = np.zeros((2, dim))
    pos[:, 0] = offset
    pos[1, 0] += 2 * R
    p = make_particles(pos, [R, R], dtype=jnp.float32)
    p = prescribe(p, np.array([True, False]), np.zeros(dim))
    v = np.zeros(dim)
    v[0] = speed
    p = prescribe(p, np.array([False, True]), v)
    sigma = scaled_strength(50e6, beta)
    return build_scene(p, np.array([[0, 1]]), beta=beta, free_contacts=False, damping=0.0,
                       normal_strength=Strength.gaussian(sigma, 0.0), records=("step",),
                       record_every=100)


@pytest.mark.parametrize("dim", [2, 3])
def test_float32_small_increments_survive_far_from_origin(dim):
    """At x = 0.1 m a step of 2.3 nm is below float32's resolution of the position itself
    (7.5e-9 m); as a displacement from the reference it accumulates exactly."""
    dt_probe = _pair(dim, np.inf, 0.1, 0.0).dt_crit * 0.8
    speed = 2.3e-9 / dt_probe
    sc = _pair(dim, np.inf, 0.1, speed)
    steps = 400
    res = run(sc, steps, chunk_records=4)
    moved = float(res.state.particles.disp[1, 0])
    assert moved == pytest.approx(speed * float(sc.params.dt) * steps, rel=1e-5)
    assert float(np.float32(0.1) + np.float32(2.3e-9)) == float(np.float32(0.1))  # the trap


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("beta", [0.1, np.inf])
def test_float32_bond_breaks_with_triangle_energy(dim, beta):
    sc = _pair(dim, beta, 0.1, 0.01)
    res = run(sc, 6000, chunk_records=20)
    bs = res.state.bonds
    assert int(bs.break_step[0]) >= 0
    prm = sc.params
    e = float(dissipated_energy(prm.bonds, bs, prm.inv_beta, prm.unload_alpha)[0])
    kn_bar = 50e9 / (2 * R)
    area = 2 * R if dim == 2 else np.pi * R**2
    ref = float(triangle_energy(np.array(scaled_strength(50e6, beta)), np.array(area),
                                np.array(kn_bar), beta))
    assert e == pytest.approx(ref, rel=5e-3)
