"""Bažant's size-effect law and its bounded fit (jaxdem.analysis.size_effect) on synthetic
points of known law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jaxdem.analysis.size_effect import D0_BOUNDS, bazant, fit_bazant

D = np.array([0.025, 0.05, 0.1, 0.2])  # [m]


def test_law_limits():
    """σ_n = B f_t at D = 0, B f_t/√2 at D = D0, and B f_t √(D0/D) (LEFM) for D ≫ D0."""
    assert bazant(0.0, 10e6, 0.08) == pytest.approx(10e6)
    assert bazant(0.08, 10e6, 0.08) == pytest.approx(10e6 / math.sqrt(2.0))
    big = np.array([1e3, 1e4])
    np.testing.assert_allclose(bazant(big, 10e6, 0.08), 10e6 * np.sqrt(0.08 / big), rtol=1e-4)


def test_fit_recovers_a_known_law():
    """Exact points of B f_t = 10 MPa, D0 = 80 mm, two seeds per size, one member not run."""
    d = np.repeat(D, 2)
    s = bazant(d, 10e6, 0.08)
    s[3] = np.nan
    f = fit_bazant(d, s)
    assert f["bft_pa"] == pytest.approx(10e6, rel=1e-4)
    assert f["d0_m"] == pytest.approx(0.08, rel=1e-4)
    assert f["bounded"] == 0 and f["rms_pa"] < 1.0


def test_fit_bounds():
    """D^-1/2 points (the LEFM limit) end D0 at its lower bound and are fitted there; flat
    points at its upper bound; fewer than three points are no fit."""
    s = 5e6 * np.sqrt(D[0] / D)
    f = fit_bazant(D, s)
    assert f["bounded"] == -1 and f["d0_m"] == pytest.approx(D0_BOUNDS[0], rel=0.02)
    assert f["rms_pa"] < 1e-3 * s.min()
    assert fit_bazant(D, np.full(4, 5e6))["bounded"] == 1
    f = fit_bazant(D[:2], np.ones(2))
    assert math.isnan(f["bft_pa"]) and math.isnan(f["d0_m"]) and f["bounded"] == 0
