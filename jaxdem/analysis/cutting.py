"""Read-outs of the scratch (rock-cutting) test, Chapter V (MODEL.md §14.7): the averaging
windows of the cutting force, the specific energy E and drilling strength S (Eqs. 34, 35),
the E–S diagram's friction lines and cutting point, and the critical depth of cut (Eq. 33).
Plain numpy, SI units (m, N, Pa)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from jaxdem.common.validation import check_range

#: §5.3.2 (and §5.7.2): the mean force over 10 ≤ s ≤ 70 mm [m].
WINDOW_5_3 = (0.010, 0.070)
#: §5.6.2: the mean force over 10 ≤ s ≤ 80 mm [m].
WINDOW_5_6 = (0.010, 0.080)


def lambda_of(l0: float, length: float) -> float:
    """The window coefficient λ = 2/(1 − l0/L) of §5.5 (λ > 2 for 0 < l0 < L).

    Args:
        l0: the window's length [m], 0 < l0 < L.
        length: the specimen length L [m].

    Returns:
        λ [-].
    """
    check_range("length", length, 0.0, math.inf, low_open=True)
    check_range("l0", l0, 0.0, length, low_open=True, high_open=True)
    return 2.0 / (1.0 - l0 / length)


def lambda_window(length: float, lam: float = 4.0) -> tuple[float, float]:
    """The averaging window s ∈ [L/λ, (1 − 1/λ) L] of §5.5 (λ = 4: [25, 75] mm at L = 100 mm).

    Args:
        length: the specimen length L [m].
        lam: λ > 2 [-] (the thesis uses 4).

    Returns:
        (s_lo, s_hi) [m]; its length is l0 = L (1 − 2/λ).
    """
    check_range("length", length, 0.0, math.inf, low_open=True)
    check_range("lambda", lam, 2.0, math.inf, low_open=True)
    return length / lam, (1.0 - 1.0 / lam) * length


def window_mean(s: np.ndarray, force: np.ndarray, window: tuple[float, float]) -> float:
    """The mean of a force signal over the records with s_lo ≤ s ≤ s_hi (§5.3, §5.5, §5.6).

    Args:
        s: [r] cutting distance [m].
        force: [r] force [N] (or any signal).
        window: (s_lo, s_hi) [m].

    Returns:
        The arithmetic mean over the window's records (NaN when none fall in it).
    """
    s = np.asarray(s, float).ravel()
    f = np.asarray(force, float).ravel()
    if s.shape != f.shape:
        raise ValueError(f"s and force must have the same length, got {s.size} and {f.size}")
    lo, hi = window
    if not hi > lo:
        raise ValueError(f"window = {window!r}: s_hi must be > s_lo")
    m = (s >= lo) & (s <= hi)
    return float(np.mean(f[m])) if m.any() else math.nan


def specific_energy(f_h: Any, width: float, depth: float) -> Any:
    """Specific energy E = F_h^c/A, A = w d (Eq. 34; ε of §5.3).

    Args:
        f_h: mean horizontal cutter force [N] (scalar or array).
        width: cutter width w [m].
        depth: depth of cut d [m].

    Returns:
        E [Pa], the shape of ``f_h``.
    """
    check_range("width", width, 0.0, math.inf, low_open=True)
    check_range("depth", depth, 0.0, math.inf, low_open=True)
    return np.asarray(f_h, float) / (width * depth)


def drilling_strength(f_v: Any, width: float, depth: float) -> Any:
    """Drilling strength S = F_v^c/A, A = w d (Eq. 35).

    Args:
        f_v: mean vertical cutter force [N] (scalar or array), positive when the rock pushes
            the cutter up.
        width: cutter width w [m].
        depth: depth of cut d [m].

    Returns:
        S [Pa], the shape of ``f_v``.
    """
    check_range("width", width, 0.0, math.inf, low_open=True)
    check_range("depth", depth, 0.0, math.inf, low_open=True)
    return np.asarray(f_v, float) / (width * depth)


def friction_line(s_values: np.ndarray, e_values: np.ndarray) -> tuple[float, float]:
    """The friction line E = E_0 + μ′ S of one depth of cut, least squares over its widths
    (Detournay–Defourny, §5.5.2, MODEL.md §14.7).

    Args:
        s_values: [k ≥ 2] drilling strengths S [Pa].
        e_values: [k] specific energies E [Pa].

    Returns:
        (E_0 [Pa], μ′ [-]).
    """
    s = np.asarray(s_values, float).ravel()
    e = np.asarray(e_values, float).ravel()
    if s.size != e.size or s.size < 2:
        raise ValueError("a friction line needs >= 2 (S, E) points of equal count")
    if np.ptp(s) == 0:
        raise ValueError("a friction line needs >= 2 distinct S values")
    slope, e0 = np.polyfit(s, e, 1)
    return float(e0), float(slope)


def cutting_point(lines: list[tuple[float, float]]) -> tuple[float, float]:
    """The least-squares common intersection of friction lines (MODEL.md §14.7): the point
    (S*, E*) minimising Σ_k dist², dist the perpendicular distance to E = E_0k + μ′_k S.

    Args:
        lines: [m ≥ 2] (E_0 [Pa], μ′ [-]) pairs, not all parallel.

    Returns:
        (S* [Pa], E* [Pa]); E* is the cutting point's specific energy ε and S*/E* its ζ.
    """
    if len(lines) < 2:
        raise ValueError("a cutting point needs >= 2 friction lines")
    e0 = np.array([ln[0] for ln in lines], float)
    mu = np.array([ln[1] for ln in lines], float)
    if np.ptp(mu) == 0:
        raise ValueError("friction lines are parallel: no cutting point")
    w = 1.0 / np.sqrt(1.0 + mu**2)  # μ′ S − E = −E_0, scaled to the perpendicular distance
    a = np.stack([mu * w, -w], axis=1)
    (s_star, e_star), *_ = np.linalg.lstsq(a, -e0 * w, rcond=None)
    return float(s_star), float(e_star)


def es_diagram(depth: np.ndarray, s_values: np.ndarray, e_values: np.ndarray
               ) -> dict[str, Any]:
    """The E–S diagram: one friction line per depth of cut over its widths, and their
    cutting point (§5.5.2, MODEL.md §14.7).

    Args:
        depth: [k] depth of cut of each test [m].
        s_values: [k] drilling strength S [Pa].
        e_values: [k] specific energy E [Pa].

    Returns:
        ``depths`` [m] (the depths with >= 2 distinct S), ``lines`` [(E_0 [Pa], μ′)] per depth,
        ``S_star``/``E_star`` [Pa] (the cutting point; ``epsilon`` = E_star) and ``zeta`` = S*/E*.
    """
    d = np.asarray(depth, float).ravel()
    s = np.asarray(s_values, float).ravel()
    e = np.asarray(e_values, float).ravel()
    if not (d.size == s.size == e.size):
        raise ValueError("depth, S and E must have the same length")
    depths, lines = [], []
    for dk in np.unique(d):
        m = d == dk
        if m.sum() >= 2 and np.ptp(s[m]) > 0:
            depths.append(float(dk))
            lines.append(friction_line(s[m], e[m]))
    s_star, e_star = cutting_point(lines)
    return {"depths": depths, "lines": lines, "S_star": s_star, "E_star": e_star,
            "epsilon": e_star, "zeta": s_star / e_star}


def critical_depth(sigma_t: float, sigma_c: float, mean_radius: float,
                   prefactor: float = 1.0) -> float:
    """The critical depth of cut of the ductile–brittle transition, the scaling of Eq. 33:
    d* ~ (K_IC/σ_c)² ~ R̄ (σ_t/σ_c)² (ductile for d < d*, brittle for d > d*).

    The thesis gives a scaling, not a prefactor: ``prefactor`` (1 by default) is the caller's.

    Args:
        sigma_t: tensile strength σ_t [Pa].
        sigma_c: compressive strength σ_c [Pa].
        mean_radius: mean particle radius R̄ [m].
        prefactor: the O(1) factor of the scaling [-].

    Returns:
        d* [m].
    """
    for name, v in (("sigma_t", sigma_t), ("sigma_c", sigma_c), ("mean_radius", mean_radius),
                    ("prefactor", prefactor)):
        check_range(name, v, 0.0, math.inf, low_open=True)
    return prefactor * mean_radius * (sigma_t / sigma_c) ** 2


def critical_depth_toughness(k_ic: float, sigma_c: float, prefactor: float = 1.0) -> float:
    """The critical depth of cut from the toughness, d* ~ (K_IC/σ_c)² (Eq. 33).

    Args:
        k_ic: mode-I fracture toughness K_IC [Pa·m^½].
        sigma_c: compressive strength σ_c [Pa].
        prefactor: the O(1) factor of the scaling [-].

    Returns:
        d* [m].
    """
    for name, v in (("k_ic", k_ic), ("sigma_c", sigma_c), ("prefactor", prefactor)):
        check_range(name, v, 0.0, math.inf, low_open=True)
    return prefactor * (k_ic / sigma_c) ** 2
