"""The cutting force as a signal (Chapter V, §5.3 and §5.7; MODEL.md §14.7): its histogram
of F/F̄, its power spectrum's exponent β_s (P ∝ f^−β_s, Eq. 39) with the Hurst exponent and
fractal dimension, and the valley (dip and length) of its low-passed form. numpy/scipy,
SI units; the signal is sampled uniformly in the cutting distance s [m]."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.signal import butter, filtfilt, periodogram

from jaxdem.common.validation import check_range


def _uniform(s: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    s = np.asarray(s, float).ravel()
    f = np.asarray(force, float).ravel()
    if s.shape != f.shape or s.size < 8:
        raise ValueError("s and force must have the same length, >= 8 samples")
    ds = np.diff(s)
    if not np.all(ds > 0) or np.ptp(ds) > 1e-6 * ds.mean():
        raise ValueError("s must increase in uniform steps (resample the signal first)")
    return s, f, float(ds.mean())


def histogram(force: np.ndarray, bins: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """The histogram of the normalised force F/F̄ (§5.3.2, Fig. 5.4): the range of F/F̄ in
    ``bins`` equal bins, counts divided by the number of samples.

    Args:
        force: [r] force samples [N] (mean > 0).
        bins: number of bins (the thesis: 50).

    Returns:
        (centres [bins] of F/F̄ [-], fraction [bins] of the samples in each bin, summing to 1).
    """
    f = np.asarray(force, float).ravel()
    mean = f.mean() if f.size else math.nan
    if not mean > 0:
        raise ValueError("histogram: the force's mean must be > 0")
    counts, edges = np.histogram(f / mean, bins=bins)
    return 0.5 * (edges[1:] + edges[:-1]), counts / f.size


def power_spectrum(s: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The periodogram of the force over the cutting distance: mean removed, Hann window
    (``scipy.signal.periodogram``), wavenumber k = f/V_x [1/m].

    Args:
        s: [r] cutting distance [m], uniform steps.
        force: [r] force [N].

    Returns:
        (k [m⁻¹] without k = 0, P(k) [N²·m]).
    """
    _, f, ds = _uniform(s, force)
    k, p = periodogram(f, fs=1.0 / ds, window="hann", detrend="constant")
    return k[1:], p[1:]


def spectral_exponent(s: np.ndarray, force: np.ndarray, k_max: float | None = None,
                      k_min: float | None = None) -> dict[str, float]:
    """The exponent β_s of P(k) ∝ k^−β_s (Eq. 39), a least-squares line in log–log over the
    periodogram's bins with k_min ≤ k ≤ k_max (k = 0 excluded), and H = (β_s − 1)/2,
    D_f = (5 − β_s)/2 (§5.7.1). In the time domain f = V_x k, so the cut at k_max =
    1/(mean particle diameter) is the MODEL.md cut f ≤ V_x/d̄.

    Args:
        s: [r] cutting distance [m], uniform steps.
        force: [r] force [N].
        k_max: highest wavenumber fitted [1/m] (None: Nyquist).
        k_min: lowest wavenumber fitted [1/m] (None: the first non-zero bin).

    Returns:
        ``beta_s``, ``hurst``, ``fractal_dimension``, ``log10_amplitude`` (the line's
        intercept, log10 of P [N²·m] at k = 1/m) and ``n_bins`` (bins fitted).
    """
    k, p = power_spectrum(s, force)
    m = p > 0
    if k_max is not None:
        check_range("k_max", k_max, 0.0, math.inf, low_open=True)
        m &= k <= k_max
    if k_min is not None:
        check_range("k_min", k_min, 0.0, math.inf)
        m &= k >= k_min
    if m.sum() < 3:
        raise ValueError("spectral_exponent: fewer than 3 spectral bins in [k_min, k_max]")
    slope, icpt = np.polyfit(np.log10(k[m]), np.log10(p[m]), 1)
    beta = -float(slope)
    return {"beta_s": beta, "hurst": hurst(beta), "fractal_dimension": fractal_dimension(beta),
            "log10_amplitude": float(icpt), "n_bins": int(m.sum())}


def hurst(beta_s: float) -> float:
    """Hurst exponent H = (β_s − 1)/2 (§5.7.1)."""
    return (beta_s - 1.0) / 2.0


def fractal_dimension(beta_s: float) -> float:
    """Fractal dimension D_f = (5 − β_s)/2 (§5.7.1)."""
    return (5.0 - beta_s) / 2.0


def low_pass(s: np.ndarray, force: np.ndarray, cutoff_length: float, order: int = 4
             ) -> np.ndarray:
    """The force low-passed in s: a Butterworth filter run forward and back (zero phase,
    ``scipy.signal.butter``/``filtfilt``), passing wavelengths longer than ``cutoff_length``
    (§5.7.2; the thesis does not state its cut-off).

    Args:
        s: [r] cutting distance [m], uniform steps.
        force: [r] force [N].
        cutoff_length: the cut-off wavelength [m] (> 2 sample steps).
        order: the filter's order.

    Returns:
        [r] the filtered force [N].
    """
    _, f, ds = _uniform(s, force)
    check_range("cutoff_length", cutoff_length, 2.0 * ds, math.inf, low_open=True)
    b, a = butter(order, (1.0 / cutoff_length) / (0.5 / ds))
    return filtfilt(b, a, f)


def valley(s: np.ndarray, force: np.ndarray, window: tuple[float, float],
           cutoff_length: float | None = None) -> dict[str, Any]:
    """The valley of the (low-passed) force signal in a window (§5.7.2, Fig. 5.34): its
    bottom (x_2, y_2) is the lowest point in the window, (x_1, y_1) and (x_3, y_3) the highest
    points before and after it in the window; dip = ½[(y_1 − y_2) + (y_3 − y_2)],
    length l = x_3 − x_1.

    Args:
        s: [r] cutting distance [m], uniform steps.
        force: [r] force [N].
        window: (s_lo, s_hi) [m] searched (the thesis: 10–70 mm).
        cutoff_length: low-pass cut-off wavelength [m] (:func:`low_pass`); None: no filter.

    Returns:
        ``dip`` [N], ``length`` [m], ``points`` ((x_1, y_1), (x_2, y_2), (x_3, y_3)) [m, N].
    """
    s, f, _ = _uniform(s, force)
    if cutoff_length is not None:
        f = low_pass(s, f, cutoff_length)
    idx = np.flatnonzero((s >= window[0]) & (s <= window[1]))
    if idx.size < 3:
        raise ValueError("valley: fewer than 3 samples in the window")
    i2 = idx[np.argmin(f[idx])]
    left, right = idx[idx < i2], idx[idx > i2]
    if left.size == 0 or right.size == 0:
        raise ValueError("valley: the window's lowest point lies on its edge (no valley)")
    i1 = left[np.argmax(f[left])]
    i3 = right[np.argmax(f[right])]
    y1, y2, y3 = f[i1], f[i2], f[i3]
    return {"dip": float(0.5 * ((y1 - y2) + (y3 - y2))), "length": float(s[i3] - s[i1]),
            "points": tuple((float(s[i]), float(f[i])) for i in (i1, i2, i3))}
