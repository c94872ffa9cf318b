"""Peak strength and elastic constants (E, ν) from the pre-peak curve of a laboratory test
(MODEL.md §14.2). Plain numpy, SI units."""

from __future__ import annotations

from typing import Any

import numpy as np


def peak(stress: np.ndarray) -> tuple[int, float]:
    """Index and value of the largest stress (the first one if it repeats); UCS/UTS = peak σ
    (MODEL.md §14.2, §14.3)."""
    s = np.asarray(stress, dtype=float).ravel()
    if s.size == 0:
        raise ValueError("stress: empty array")
    i = int(np.nanargmax(s))
    return i, float(s[i])


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y against x, with intercept."""
    return float(np.polyfit(x, y, 1)[0])


def elastic_constants(
    axial_strain: np.ndarray,
    lateral_strain: np.ndarray,
    stress: np.ndarray,
    lo: float = 0.1,
    hi: float = 0.5,
    mode: str = "compression",
) -> dict[str, Any]:
    """Young's modulus E and Poisson's ratio ν of a uniaxial test (MODEL.md §14.2).

    Method "tangent-secant: linear fit over 10–50 % of the peak stress, pre-peak branch only"
    (defaults ``lo = 0.1``, ``hi = 0.5``): of the records up to and including the peak, those
    with ``lo·peak ≤ σ ≤ hi·peak`` are used; E = least-squares slope (with intercept) of σ
    against the axial strain, which discards the initial seating/loading-ramp offset.

    Conventions: ``stress`` and ``axial_strain`` are positive in the loading sense
    (compressive stress and shortening in compression; tensile stress and elongation in
    tension); ``lateral_strain`` is positive for lateral expansion. Then
    ν = +d ε_lat/d ε_ax in ``mode="compression"`` (the specimen bulges) and
    ν = −d ε_lat/d ε_ax in ``mode="tension"`` (it contracts), fitted over the same points.
    """
    ea = np.asarray(axial_strain, dtype=float).ravel()
    el = np.asarray(lateral_strain, dtype=float).ravel()
    s = np.asarray(stress, dtype=float).ravel()
    if not (ea.size == el.size == s.size):
        raise ValueError(f"axial_strain, lateral_strain, stress: lengths differ "
                         f"({ea.size}, {el.size}, {s.size})")
    if not 0.0 <= lo < hi <= 1.0:
        raise ValueError(f"lo, hi: need 0 <= lo < hi <= 1, got lo={lo}, hi={hi}")
    if mode not in ("compression", "tension"):
        raise ValueError(f"mode: must be 'compression' or 'tension', got {mode!r}")
    ip, sp = peak(s)
    if not sp > 0.0:
        raise ValueError(f"stress: peak must be positive in the loading sense, got {sp}")
    pre = np.arange(s.size) <= ip
    win = pre & (s >= lo * sp) & (s <= hi * sp)
    n = int(np.count_nonzero(win))
    if n < 3:
        raise ValueError(f"lo, hi: only {n} pre-peak point(s) with {lo}*peak <= stress <= "
                         f"{hi}*peak; need at least 3")
    young = _slope(ea[win], s[win])
    sign = 1.0 if mode == "compression" else -1.0
    poisson = sign * _slope(ea[win], el[win])
    return dict(young_modulus=young, poisson_ratio=poisson, peak_stress=sp, peak_index=ip,
                strain_at_peak=float(ea[ip]),
                method=f"tangent-secant: linear fit over {100 * lo:g}-{100 * hi:g} % of the "
                       f"peak stress, pre-peak branch only ({mode}, {n} points)")
