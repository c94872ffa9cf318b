"""The scratch-test read-outs (Chapter V, MODEL.md §14.7) on synthetic signals with known
answers: the averaging windows on a ramp, E and S (Eqs. 34, 35), the E–S cutting point of
lines built to meet at a known point, the spectral exponent of white, pink and brown noise,
the histogram and the valley of a built dip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jaxdem.analysis import cutting, force_signal

L = 0.1  # [m] specimen length (§5.2)


def test_windows_of_the_thesis():
    """§5.5: λ = 2/(1 − l0/L), the window [L/λ, (1 − 1/λ)L]; λ = 4 ⇔ l0 = 50 mm ⇒ [25, 75] mm."""
    assert cutting.lambda_of(0.05, L) == pytest.approx(4.0)
    assert cutting.lambda_window(L, 4.0) == pytest.approx((0.025, 0.075))
    for lam in (3.0, 5.0, 6.0):  # the window's length is l0 with λ = 2/(1 − l0/L)
        lo, hi = cutting.lambda_window(L, lam)
        assert cutting.lambda_of(hi - lo, L) == pytest.approx(lam)
    assert cutting.WINDOW_5_3 == (0.010, 0.070)
    assert cutting.WINDOW_5_6 == (0.010, 0.080)
    with pytest.raises(ValueError, match="lambda"):
        cutting.lambda_window(L, 2.0)


def test_window_mean_on_a_ramp():
    """F = a s sampled uniformly: the mean over [lo, hi] is a (lo + hi)/2."""
    s = np.linspace(0.0, L, 1001)  # 0.1 mm steps: the window edges fall on samples
    a = 2.0e5  # [N/m]
    for lo, hi in (cutting.WINDOW_5_3, cutting.WINDOW_5_6, cutting.lambda_window(L)):
        assert cutting.window_mean(s, a * s, (lo, hi)) == pytest.approx(a * (lo + hi) / 2,
                                                                        rel=1e-9)
    assert math.isnan(cutting.window_mean(s, a * s, (0.2, 0.3)))


def test_specific_energy_and_drilling_strength():
    """Eqs. 34, 35: 21.12 kN over w d = 25 × 10 mm² is 84.48 MPa (the §5.3 arithmetic)."""
    assert cutting.specific_energy(21.12e3, 0.025, 0.010) == pytest.approx(84.48e6)
    assert cutting.drilling_strength(5.0e3, 0.025, 0.010) == pytest.approx(20.0e6)
    with pytest.raises(ValueError, match="depth"):
        cutting.specific_energy(1.0, 0.025, 0.0)


def test_cutting_point_of_lines_built_to_meet():
    """Three friction lines E = E* + μ′_k (S − S*) through (S*, E*) = (30, 20) MPa, sampled at
    four widths each with a little noise: the fit returns the point and the slopes."""
    s_star, e_star = 30e6, 20e6
    rng = np.random.default_rng(21)
    depth, ss, ee = [], [], []
    for d, mu in ((0.005, 0.3), (0.010, 0.6), (0.015, 1.1)):
        s = s_star + np.array([10e6, 25e6, 40e6, 60e6]) * (1 + d * 20)
        e = e_star + mu * (s - s_star) + rng.normal(0.0, 0.05e6, s.size)
        depth += [d] * s.size
        ss += list(s)
        ee += list(e)
    out = cutting.es_diagram(np.array(depth), np.array(ss), np.array(ee))
    assert out["depths"] == [0.005, 0.010, 0.015]
    assert [ln[1] for ln in out["lines"]] == pytest.approx([0.3, 0.6, 1.1], abs=0.01)
    assert out["S_star"] == pytest.approx(s_star, rel=0.02)
    assert out["epsilon"] == pytest.approx(e_star, rel=0.01)
    # noise-free: exact
    exact = cutting.cutting_point([(e_star - mu * s_star, mu) for mu in (0.2, 0.5, 0.9)])
    assert exact == pytest.approx((s_star, e_star), rel=1e-9)
    with pytest.raises(ValueError, match="parallel"):
        cutting.cutting_point([(1.0, 0.5), (2.0, 0.5)])


def test_critical_depth_scaling():
    """Eq. 33: d* ~ R̄ (σ_t/σ_c)² ~ (K_IC/σ_c)²; equal when K_IC = σ_t √R̄."""
    r, st, sc = 0.53e-3, 11.92e6, 62.55e6
    assert cutting.critical_depth(st, sc, r) == pytest.approx(r * (st / sc) ** 2)
    assert cutting.critical_depth_toughness(st * math.sqrt(r), sc) == pytest.approx(
        cutting.critical_depth(st, sc, r))
    assert cutting.critical_depth(st, sc, r, prefactor=3.0) == pytest.approx(
        3 * r * (st / sc) ** 2)


N, DS = 8192, 1.0e-5  # samples, step [m]: 81.92 mm at 10 µm


def _noise(beta: float, seed: int = 5) -> np.ndarray:
    """Noise with P ∝ k^−β: white noise shaped in the frequency domain by k^(−β/2)."""
    rng = np.random.default_rng(seed)
    spec = np.fft.rfft(rng.normal(size=N))
    k = np.fft.rfftfreq(N, DS)
    k[0] = k[1]
    return np.fft.irfft(spec * k ** (-beta / 2), N)


@pytest.mark.parametrize("name, signal, beta", [
    ("white", lambda: np.random.default_rng(5).normal(size=N), 0.0),
    ("pink", lambda: _noise(1.0), 1.0),
    ("brown", lambda: np.cumsum(np.random.default_rng(5).normal(size=N)), 2.0),
])
def test_spectral_exponent_of_known_noises(name, signal, beta):
    """White β_s ≈ 0, pink (spectral shaping) ≈ 1, brown (cumulative sum) ≈ 2, within 0.1 at
    seed 5, fitted up to a quarter of the Nyquist wavenumber (~1,000 bins): there the discrete
    random walk's spectrum 1/(4 sin²(π k Δs)) is within 6 % of k^−2 (above it flattens, which
    the k_max cut of a real signal removes too); H and D_f follow (§5.7.1)."""
    s = np.arange(N) * DS
    k_max = 1.0 / (8 * DS)
    out = force_signal.spectral_exponent(s, signal() + 1e3, k_max=k_max)  # mean removed
    assert out["beta_s"] == pytest.approx(beta, abs=0.1), name
    assert out["hurst"] == pytest.approx((out["beta_s"] - 1) / 2)
    assert out["fractal_dimension"] == pytest.approx((5 - out["beta_s"]) / 2)
    # the cut at k_max drops the bins above it
    cut = force_signal.spectral_exponent(s, signal(), k_max=1.0 / 1.0e-3)
    assert cut["n_bins"] == int(np.floor(N * DS / 1.0e-3))
    assert cut["beta_s"] == pytest.approx(beta, abs=0.3), name


def test_hurst_and_fractal_dimension_of_brown_noise():
    """β_s = 2: H = 1/2, D_f = 3/2."""
    assert force_signal.hurst(2.0) == 0.5
    assert force_signal.fractal_dimension(2.0) == 1.5


def test_histogram_normalised_by_sample_count():
    """50 bins of F/F̄; fractions sum to 1; a two-valued signal fills the end bins."""
    f = np.array([1.0] * 30 + [3.0] * 10)  # F̄ = 1.5: F/F̄ = 2/3 and 2
    centres, frac = force_signal.histogram(f)
    assert centres.size == frac.size == 50
    assert frac.sum() == pytest.approx(1.0)
    assert (frac[0], frac[-1]) == pytest.approx((0.75, 0.25))
    assert centres[0] == pytest.approx(2 / 3 + (2 - 2 / 3) / 100)


def test_valley_of_a_built_dip():
    """A plateau with two bumps (at 20 and 60 mm, 12 kN) around a dip to 6 kN at 40 mm, plus
    short-wave noise: the low-passed valley finds the bumps and the bottom."""
    s = np.arange(0, 0.08, 1e-4)
    g = lambda c, w: np.exp(-(((s - c) / w) ** 2))  # noqa: E731
    f = 10e3 + 2e3 * (g(0.02, 0.005) + g(0.06, 0.005)) - 4e3 * g(0.04, 0.006)
    noisy = f + 300.0 * np.sin(2 * np.pi * s / 1e-3)  # 1 mm wavelength, filtered out
    out = force_signal.valley(s, noisy, (0.01, 0.07), cutoff_length=5e-3)
    (x1, y1), (x2, y2), (x3, y3) = out["points"]
    assert (x1, x2, x3) == pytest.approx((0.02, 0.04, 0.06), abs=3e-4)
    assert out["length"] == pytest.approx(0.04, abs=5e-4)
    assert out["dip"] == pytest.approx(0.5 * ((y1 - y2) + (y3 - y2)))
    assert out["dip"] == pytest.approx(6e3, rel=0.03)
    # the filter keeps long waves: the low-passed signal is the clean one to within 1 %
    lp = force_signal.low_pass(s, noisy, 5e-3)
    inner = (s > 0.01) & (s < 0.07)
    assert np.max(np.abs(lp - f)[inner]) < 0.01 * 4e3
