"""Bonds with their own strength laws (a layer of another material, Section 5.6) and the
per-particle stiffness factor: the zone's bonds draw from the zone's laws, every other bond
keeps the strengths and stiffnesses of the homogeneous scene."""

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import triangular_lattice  # noqa: E402

from jaxdem.engine.scene import build_scene  # noqa: E402
from jaxdem.physics.materials import Strength  # noqa: E402
from jaxdem.physics.particles import make_particles  # noqa: E402
from jaxdem.specimens.assembly import load  # noqa: E402
from jaxdem.specimens.shipped import shipped_path  # noqa: E402

KW = dict(free_contacts=False, records=(), seed=7)


def test_a_zone_draws_its_own_strengths_and_leaves_the_others():
    a = triangular_lattice(5, 4)
    zone = np.zeros(a.n_bonds, bool)
    zone[1::2] = True
    laws = (Strength.gaussian(10e6, 1e5), Strength.gaussian(20e6, 2e5))
    plain = build_scene(make_particles(a.position, a.radius), a.bonds, **KW)
    zoned = build_scene(make_particles(a.position, a.radius), a.bonds,
                        strength_zones=((zone, *laws),), **KW)
    b0, b1 = plain.params.bonds, zoned.params.bonds
    t0, t1 = np.asarray(b0.tau_c), np.asarray(b1.tau_c)
    np.testing.assert_array_equal(t1[~zone], t0[~zone])
    np.testing.assert_array_equal(np.asarray(b1.d1)[~zone], np.asarray(b0.d1)[~zone])
    assert np.all(np.abs(t1[zone] - 20e6) < 5 * 2e5)  # 320 ± 32 MPa without the zone
    sigma = np.asarray(b1.d1)[zone] / np.asarray(b0.d1)[zone] * 50e6  # d1 = σ̄_c/k̄_n
    assert sigma.mean() == pytest.approx(10e6, rel=0.3)
    np.testing.assert_array_equal(np.asarray(b1.kn_a), np.asarray(b0.kn_a))
    held = zone.copy()
    held[1] = False
    held[0] = True  # an unbreakable bond outside the zone, and one (3) inside it
    held[3] = True
    both = build_scene(make_particles(a.position, a.radius), a.bonds, unbreakable=held,
                       strength_zones=((zone, *laws),), **KW)
    assert np.all(np.asarray(both.params.bonds.tau_c)[held] == 1e12)
    with pytest.raises(ValueError, match=r"strength_zones\[0\]: the mask"):
        build_scene(make_particles(a.position, a.radius), a.bonds,
                    strength_zones=((zone[:-1], *laws),), **KW)


def test_a_stiffness_factor_of_one_leaves_a_3d_scene_as_it_is():
    """In 3D the series point contact of two unequal spheres is not the mean of their twins'
    contacts: a factor of 1 everywhere must give the homogeneous bonds (point contact and
    k̄_n), and a factor f on both ends of a bond scales them by f."""
    a = load(shipped_path("prism3d_24x12x12mm_seed0.nc"))
    plain = build_scene(make_particles(a.position, a.radius), a.bonds, **KW)
    ones = build_scene(make_particles(a.position, a.radius), a.bonds,
                       stiffness_factor=np.ones(a.n_particles), **KW)
    for name in ("kn_c", "ks_c", "kn_a", "ks_a", "kn_i"):
        np.testing.assert_allclose(np.asarray(getattr(ones.params.bonds, name)),
                                   np.asarray(getattr(plain.params.bonds, name)), rtol=1e-14)
    fac = np.where(a.position[:, 0] < np.median(a.position[:, 0]), 1.44, 1.0)
    layered = build_scene(make_particles(a.position, a.radius), a.bonds,
                          stiffness_factor=fac, **KW)
    i, j = a.bonds[:, 0], a.bonds[:, 1]
    pair = 0.5 * (fac[i] + fac[j])
    np.testing.assert_allclose(np.asarray(layered.params.bonds.kn_c),
                               pair * np.asarray(plain.params.bonds.kn_c), rtol=1e-14)
    np.testing.assert_allclose(np.asarray(layered.params.kn_self),
                               fac * np.asarray(plain.params.kn_self), rtol=1e-14)
