"""The wedge mechanism of Section 3.5 (Eqs. 15–25): closed forms of A and B, the size-series
fit on synthetic data and the wedge size on a hand-made crack map."""

import math

import numpy as np
import pytest

from jaxdem.analysis.limit_analysis import (
    bts,
    coefficients,
    eq25_range,
    fit_size_series,
    passive_theta,
    wedge_size,
)

MPA = 1e6


def test_B_over_sigma_t_phi_0_is_2_over_pi():
    _, b = coefficients(60 * MPA, 15 * MPA, 0.0)
    assert b / (15 * MPA) == pytest.approx(2 / math.pi, rel=1e-12)
    assert 2 / math.pi == pytest.approx(0.6366, abs=1e-4)


def test_B_over_sigma_t_phi_40_is_1_3652():
    phi = math.radians(40)
    _, b = coefficients(60 * MPA, 15 * MPA, phi)
    assert b / (15 * MPA) == pytest.approx(2 / math.pi / math.tan(math.radians(25)), rel=1e-12)
    assert b / (15 * MPA) == pytest.approx(1.3652, abs=1e-4)
    assert eq25_range(phi) == pytest.approx((0.6366, 1.3652), abs=1e-4)


def test_A_hand_computed_phi_0():
    # φ = 0, θ = π/4: A = 2 [σc − 2σt (1/√2)(1/√2)] / (π/√2) = 2√2 (σc − σt)/π
    a, _ = coefficients(60 * MPA, 15 * MPA, 0.0)
    assert a == pytest.approx(2 * math.sqrt(2) * 45 * MPA / math.pi, rel=1e-12)
    assert a == pytest.approx(40.514 * MPA, rel=1e-4)


def test_A_hand_computed_phi_30_theta_60():
    # φ = 30°, θ = 60° (the passive mode): sin φ = 1/2, sin θ = √3/2, θ − φ = 30°:
    # A = 2 [100 (1/2) − 2 (10)(√3/2)(√3/2)] / (π/2) = 4 (50 − 15)/π = 140/π MPa
    # B = (2 · 10/π) cot 30° = 20√3/π MPa
    a, b = coefficients(100 * MPA, 10 * MPA, math.radians(30))
    assert passive_theta(math.radians(30)) == pytest.approx(math.radians(60))
    assert a == pytest.approx(140 / math.pi * MPA, rel=1e-12)
    assert b == pytest.approx(20 * math.sqrt(3) / math.pi * MPA, rel=1e-12)
    a2, b2 = coefficients(100 * MPA, 10 * MPA, math.radians(30), theta=math.radians(60))
    assert (a2, b2) == pytest.approx((a, b))


def test_A_sign_follows_the_strength_ratio():
    # passive mode: A ∝ σc (1 − sin φ) − σt (1 + sin φ), zero at σc/σt = tan²(π/4 + φ/2)
    phi = math.radians(38)
    n_phi = math.tan(passive_theta(phi)) ** 2
    a, _ = coefficients(n_phi * 10 * MPA, 10 * MPA, phi)
    assert abs(a) < 1e-6 * MPA
    assert coefficients(3.7 * 10 * MPA, 10 * MPA, phi)[0] < 0


def test_coefficients_reject_a_degenerate_wedge():
    with pytest.raises(ValueError):
        coefficients(60 * MPA, 15 * MPA, math.radians(30), theta=math.radians(30))


def test_bts_eq24():
    assert bts(0.1, 40 * MPA, 6 * MPA) == pytest.approx(10 * MPA)
    np.testing.assert_allclose(bts(np.array([0.0, 0.5]), 2.0, 1.0), [1.0, 2.0])


D = np.array([0.04, 0.08, 0.16, 0.28])


def test_fit_recovers_a_and_B_exactly():
    a, b = 0.3 * MPA, 6.0 * MPA  # a [Pa m]
    d = np.repeat(D, 3)
    s = a / d + b
    s_nan = np.append(s, np.nan)
    d_nan = np.append(d, 0.12)
    f = fit_size_series(d_nan, s_nan)
    assert f["n"] == 12 and f["dof"] == 10
    assert f["a"] == pytest.approx(a, rel=1e-10)
    assert f["B"] == pytest.approx(b, rel=1e-10)
    assert f["a_se"] < 1e-6 * a and f["B_se"] < 1e-6 * b
    np.testing.assert_allclose(f["diameters"], D)
    np.testing.assert_allclose(f["bts_mean"], a / D + b)


def test_fit_with_noise_within_its_standard_error():
    rng = np.random.default_rng(1)
    a, b = 0.3 * MPA, 6.0 * MPA
    d = np.repeat(D, 3)
    s = a / d + b + rng.normal(0.0, 0.5 * MPA, d.shape)
    f = fit_size_series(d, s)
    assert abs(f["a"] - a) < 2 * f["a_se"]
    assert abs(f["B"] - b) < 2 * f["B_se"]
    assert f["residual_sd"] == pytest.approx(0.5 * MPA, rel=0.5)


def test_fit_material_reading_constant_l():
    sc, st, phi = 100 * MPA, 10 * MPA, math.radians(30)
    A, B = coefficients(sc, st, phi)
    ell = 0.006  # a constant wedge of 6 mm
    s = bts(ell / D, A, B)
    f = fit_size_series(D, s, sigma_c=sc, sigma_t=st, phi=phi)
    assert f["A"] == pytest.approx(A) and f["B_theory"] == pytest.approx(B)
    assert f["l"] == pytest.approx(ell, rel=1e-9)
    np.testing.assert_allclose(f["l_per_size"], ell, rtol=1e-8)
    assert f["B_over_sigma_t"] == pytest.approx(2 / math.pi / math.tan(math.radians(30)))
    assert f["B_theory_over_sigma_t"] == pytest.approx(f["B_over_sigma_t"])
    assert f["eq25_range"] == pytest.approx(eq25_range(phi))


def test_fit_needs_two_sizes():
    with pytest.raises(ValueError):
        fit_size_series([0.04, 0.04], [1e7, 1.1e7])


def test_wedge_size_on_a_hand_made_crack_map():
    d, c = 0.2, np.array([0.1, 0.1])
    # bottom wall at y = 0, top wall at y = 0.2; ten cracks each in the band, depths 1..10 mm
    depth = np.arange(1, 11) * 1e-3
    bottom = np.column_stack([np.full(10, 0.1), depth])
    top = np.column_stack([np.full(10, 0.11), 0.2 - 2 * depth])
    outside = np.array([[0.01, 0.005], [0.19, 0.195]])  # |x − x_c| > D/4: not counted
    late = np.array([[0.1, 0.09]])  # formed after the peak: not counted
    pad = np.array([[np.nan, np.nan]])
    pos = np.vstack([bottom, top, outside, late, pad])
    step = np.concatenate([np.arange(20), [5, 5], [500], [-1]])
    w = wedge_size(pos, step, c, d, upto_step=100)
    q_b = np.quantile(depth, 0.9)
    assert w["n_bottom"] == 10 and w["n_top"] == 10
    assert w["depth_bottom"] == pytest.approx(q_b)
    assert w["depth_top"] == pytest.approx(2 * q_b)
    assert w["depth"] == pytest.approx(1.5 * q_b)
    assert w["l"] == pytest.approx(1.5 * q_b)
    assert w["l_over_d"] == pytest.approx(1.5 * q_b / d)
    th = math.radians(60)
    w_th = wedge_size(pos, step, c, d, 100, theta=th)
    assert w_th["l"] == pytest.approx(1.5 * q_b / math.sin(th))
    # up to step 9 only the bottom wall has cracks: the top one is NaN and left out of h
    w9 = wedge_size(pos, step, c, d, upto_step=9)
    assert w9["n_top"] == 0 and math.isnan(w9["depth_top"])
    assert w9["depth"] == pytest.approx(q_b)
    # no cracks at all
    w0 = wedge_size(np.zeros((0, 2)), np.zeros(0), c, d, 100)
    assert math.isnan(w0["l"]) and w0["n_bottom"] == 0
