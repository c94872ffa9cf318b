"""Unbreakable bonds (a rebar layer, an elastic zone): their strengths are 1e12 Pa and the other
bonds draw the strengths they draw without the mask."""

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import triangular_lattice  # noqa: E402

from jaxdem.engine.scene import build_scene  # noqa: E402
from jaxdem.physics.particles import make_particles  # noqa: E402


def test_unbreakable_bonds_keep_the_others_draws():
    a = triangular_lattice(5, 4)
    mask = np.zeros(a.n_bonds, bool)
    mask[::3] = True
    kw = dict(free_contacts=False, records=(), seed=7)
    plain = build_scene(make_particles(a.position, a.radius), a.bonds, **kw)
    held = build_scene(make_particles(a.position, a.radius), a.bonds, unbreakable=mask, **kw)
    s0, s1 = np.asarray(plain.params.bonds.tau_c), np.asarray(held.params.bonds.tau_c)
    np.testing.assert_array_equal(s1[~mask], s0[~mask])
    assert np.all(s1[mask] == 1e12)
    d0, d1 = np.asarray(plain.params.bonds.d1), np.asarray(held.params.bonds.d1)
    np.testing.assert_array_equal(d1[~mask], d0[~mask])
    assert np.all(d1[mask] > 1e3 * d0[mask])
    with pytest.raises(ValueError, match="unbreakable must be a bool mask"):
        build_scene(make_particles(a.position, a.radius), a.bonds, unbreakable=mask[:-1], **kw)
