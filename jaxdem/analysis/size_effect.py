"""Bažant's size-effect law σ_n = B f_t / √(1 + D/D0) and its bounded least-squares fit to a
size series (Chapter IV's bending tests, issue 20).

The thesis cites the law in Chapter I (Bažant [10, 11, 12]) without writing it: σ_n is
constant for sizes small against the process zone and falls as D^-1/2 (the LEFM limit) for
large ones; the form here is Bažant's. Chapter IV states its size effects in words and fits no
law. :func:`fit_bazant` bounds D0 to [1 µm, 1 km] and says when it ends at a bound: at the
upper one the points show no size effect, at the lower one they fall at least as fast as the
LEFM limit (the law's steepest).

:func:`jaxdem.plots.figures.fit_bazant` is the Brazilian maps' fit (Figures 3.14–3.16): D0
unbounded, a tuple, an error past the LEFM limit. This one returns the fit's residual and
where it stopped, which a bending series' few and scattered points need.

Pure numpy and scipy; SI units.
"""

from __future__ import annotations

import math

import numpy as np

D0_BOUNDS = (1e-6, 1e3)  # [m]: D0 at 1 µm is the LEFM limit, at 1 km no size effect


def bazant(d: np.ndarray | float, bft: float, d0: float) -> np.ndarray:
    """Bažant's size-effect law σ_n = B f_t / √(1 + D/D0).

    Args:
        d: D [m], any shape.
        bft: B f_t [Pa], the strength of a vanishing size.
        d0: D0 [m], the transitional size.

    Returns:
        σ_n [Pa], the shape of ``d``.
    """
    return bft / np.sqrt(1.0 + np.asarray(d, dtype=float) / d0)


def fit_bazant(d: np.ndarray, s: np.ndarray) -> dict:
    """Least-squares fit of :func:`bazant` to (D, σ_n) points, D0 within :data:`D0_BOUNDS`.

    Args:
        d: D [m], one per point, [n] (e.g. every seed's member repeated per depth).
        s: σ_n [Pa], [n]; NaN entries (members not run) are left out.

    Returns:
        ``bft_pa`` B f_t [Pa] and ``d0_m`` D0 [m] (NaN when fewer than three finite points or
        no fit), ``rms_pa`` the residuals' root mean square [Pa], ``bounded`` 1 when D0 ended
        at its upper bound (no size effect resolved), −1 at its lower bound (the points fall
        at least as fast as the LEFM limit D^-1/2), else 0.
    """
    from scipy.optimize import curve_fit

    d = np.asarray(d, float).ravel()
    s = np.asarray(s, float).ravel()
    ok = np.isfinite(s)
    d, s = d[ok], s[ok]
    none = dict(bft_pa=math.nan, d0_m=math.nan, rms_pa=math.nan, bounded=0)
    if len(d) < 3:
        return none
    lo, hi = D0_BOUNDS
    try:
        (bft, d0), _ = curve_fit(bazant, d, s, p0=(s.max() * 1.2, d.mean()),
                                 bounds=((0.0, lo), (np.inf, hi)), maxfev=20000)
    except (RuntimeError, ValueError):
        return none
    res = s - bazant(d, bft, d0)
    return dict(bft_pa=float(bft), d0_m=float(d0), rms_pa=float(np.sqrt(np.mean(res ** 2))),
                bounded=1 if d0 > 0.99 * hi else -1 if d0 < 1.01 * lo else 0)
