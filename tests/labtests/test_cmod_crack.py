"""The initial crack of Appendix A (the bonds crossing a segment removed, exactly those) and
the CMOD read-out on hand-made assemblies and displacement fields."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import SMALL_2D

from jaxdem.labtests.bending import cut_notches, notch_crossings
from jaxdem.labtests.cmod import cmod, cmod_probe, mouth_groups
from jaxdem.specimens.assembly import Assembly, load

MM = 1e-3


def grid() -> Assembly:
    """3 × 2 disks of radius 1 mm at x = 1, 3, 5 mm and y = 1, 3 mm (box 6 × 4 mm): the
    rows' bonds 0-1, 1-2, 3-4, 4-5, the columns' 0-3, 1-4, 2-5 and a diagonal 0-4."""
    x = np.array([(1, 1), (3, 1), (5, 1), (1, 3), (3, 3), (5, 3)], float) * MM
    bonds = np.array([[0, 1], [1, 2], [3, 4], [4, 5], [0, 3], [1, 4], [2, 5], [0, 4]])
    return Assembly(x, np.full(6, MM), bonds)


def pairs(a: Assembly) -> set:
    return {tuple(b) for b in a.bonds.tolist()}


def test_initial_crack_removes_exactly_the_crossing_bonds():
    """A bottom cut at x = 2 mm: 2 mm deep it crosses 0-1 (at y = 1 mm) and the diagonal 0-4
    (at y = 2 mm); 1.5 mm deep only 0-1; both faces 1.5 mm deep also 3-4 (at y = 3 mm)."""
    a = grid()
    assert set(np.flatnonzero(notch_crossings(a, 2 * MM, 2 * MM, ("bottom",)))) == {0, 7}
    c = cut_notches(a, 2 * MM, x=2 * MM, faces=("bottom",))
    assert pairs(a) - pairs(c) == {(0, 1), (0, 4)}
    assert c.n_particles == 6 and c.info["notch_bonds_removed"] == 2
    assert c.info["notch_faces"] == "bottom"
    c = cut_notches(a, 1.5 * MM, x=2 * MM, faces=("bottom",))
    assert pairs(a) - pairs(c) == {(0, 1)}
    c = cut_notches(a, 1.5 * MM, x=2 * MM)
    assert pairs(a) - pairs(c) == {(0, 1), (3, 4)}
    # one notch may reach past mid-depth, two may not
    assert cut_notches(a, 3.5 * MM, x=2 * MM, faces=("bottom",)).n_bonds == 5
    with pytest.raises(ValueError, match="notch depth"):
        cut_notches(a, 2.5 * MM, x=2 * MM)
    with pytest.raises(ValueError, match="faces"):
        notch_crossings(a, 2 * MM, MM, ("side",))


def test_cmod_of_closed_form_fields():
    """On the shipped 25 × 50 mm rectangle: a rigid translation opens nothing; the halves
    moved apart by ±δ/2 open δ; a uniform stretch u_x = ε(x − x_n) opens ε times the
    groups' mean distance."""
    a = load(SMALL_2D)
    lo, hi = a.bounds()
    xn = 0.5 * float(lo[0] + hi[0])
    w = cmod_probe(a, xn)
    left, right = mouth_groups(a, xn)
    assert left.any() and right.any() and not np.any(left & right)
    dbar = 2 * a.radius.mean()
    assert np.all(a.position[left | right, 1] <= lo[1] + 2 * dbar)
    u = np.zeros_like(a.position)
    u[:, 0] = 3e-6
    u[:, 1] = -1e-6
    assert cmod(w, u) == pytest.approx(0.0, abs=1e-18)
    u = np.zeros_like(a.position)
    u[:, 0] = np.where(a.position[:, 0] >= xn, 5e-6, -5e-6)
    assert cmod(w, u) == pytest.approx(1e-5, rel=1e-12)
    eps = 1e-4
    u = np.zeros_like(a.position)
    u[:, 0] = eps * (a.position[:, 0] - xn)
    gap = a.position[right, 0].mean() - a.position[left, 0].mean()
    assert cmod(w, u) == pytest.approx(eps * gap, rel=1e-12)
    with pytest.raises(ValueError, match="CMOD"):
        mouth_groups(a, float(hi[0]) + 0.01)
