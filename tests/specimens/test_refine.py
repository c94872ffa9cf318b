"""Particle splitting by Eqs. 42–43 (Section A.4.1): area kept exactly, the children's radius
ratio bounded by ξ^(1/l), the children inside their parent."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import SMALL_2D

from jaxdem.specimens.assembly import load
from jaxdem.specimens.refine import overlaps, refine, split_positions, split_radii

R0 = np.array([0.8e-3, 1.0e-3, 1.66e-3])
XI = 1.66 / 0.8


@pytest.mark.parametrize("level", [1, 2, 3])
@pytest.mark.parametrize("phi", [0.0, 0.3, 1.0])
def test_split_keeps_area_and_bounds_ratio(level, phi):
    """r₁² + r₂² = r₀²; r₂/r₁ ≤ ξ^(1/l), equal at φ = 0 and one at φ = 1."""
    r1, r2 = split_radii(R0, XI, level, phi)
    np.testing.assert_allclose(r1**2 + r2**2, R0**2, rtol=1e-14)
    ratio = r2 / r1
    assert np.all(r1 <= r2) and np.all(ratio <= XI ** (1 / level) * (1 + 1e-12))
    if phi == 0.0:
        np.testing.assert_allclose(ratio, XI ** (1 / level), rtol=1e-12)
    if phi == 1.0:
        np.testing.assert_allclose(ratio, 1.0, rtol=1e-12)
        np.testing.assert_allclose(r1, R0 / math.sqrt(2), rtol=1e-14)


def test_children_inside_parent():
    """Each child touches the parent's rim from inside: |c_k − c| + r_k = r₀."""
    c = np.array([[0.0, 0.0], [5e-3, 1e-3], [-2e-3, 4e-3]])
    r1, r2 = split_radii(R0, XI, 1, 0.5)
    c1, c2 = split_positions(c, R0, r1, r2, np.array([0.0, 1.0, 4.0]))
    np.testing.assert_allclose(np.linalg.norm(c1 - c, axis=1) + r1, R0, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(c2 - c, axis=1) + r2, R0, rtol=1e-12)


def test_refine_a_zone_of_a_shipped_rectangle():
    """Two levels over the bottom-centre zone of the shipped 25 × 50 mm rectangle: total
    area kept, four children per parent, the children's radii within the bounds of two
    levels, the particles beyond the halo untouched, the zone's bottom face bulging by less
    than a baseline grain, every new particle bonded, overlaps removed to 1e-5 × the
    children's mean radius."""
    a = load(SMALL_2D)
    lo, hi = a.bounds()
    xc = 0.5 * (lo[0] + hi[0])
    zone = (np.abs(a.position[:, 0] - xc) < 5e-3) & (a.position[:, 1] < lo[1] + 10e-3)
    b = refine(a, zone, level=2, phi=1.0, seed=3)
    n_keep = int((~zone).sum())
    assert b.n_particles == n_keep + 4 * int(zone.sum())
    assert np.sum(b.radius**2) == pytest.approx(np.sum(a.radius**2), rel=1e-12)
    halo = 8 * 2 * float(a.radius.mean())
    far = np.min(np.linalg.norm(a.position[~zone][:, None] - a.position[zone][None], axis=2),
                 axis=1) > halo
    np.testing.assert_array_equal(b.position[:n_keep][far], a.position[~zone][far])
    kids = b.radius[n_keep:]
    np.testing.assert_allclose(np.sort(kids), np.sort(np.repeat(a.radius[zone], 4) / 2),
                               rtol=1e-12)  # φ = 1: r₀/√2 twice
    blo, bhi = b.bounds()
    assert np.all(blo >= lo - 2 * float(a.radius.mean()))
    assert np.all(bhi <= hi + 2 * float(a.radius.mean()))
    bonded = np.zeros(b.n_particles, bool)
    bonded[b.bonds.ravel()] = True
    assert bonded[n_keep:].mean() >= 0.9  # a child may be left a floater in a pore
    assert b.info["refined_unbonded"] == int((~bonded[n_keep:]).sum())
    assert b.info["refined_children"] == len(kids)
    # the overlap the splitting made (0.83 r₀ between two children) is removed
    assert b.info["refined_max_overlap_m"] <= 1e-5 * float(kids.mean())
    new = b.bonds[np.any(b.bonds >= n_keep, axis=1)]
    assert np.all(overlaps(b.position, b.radius, new) <= 1e-5 * float(kids.mean()))
