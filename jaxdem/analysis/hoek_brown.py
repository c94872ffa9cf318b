"""The Hoek–Brown envelope (Eq. 12), its fit to confined test results and the equivalent
Mohr–Coulomb parameters (MODEL.md §14.4).

Plain numpy, SI units (Pa), compression positive; :func:`fit_hoek_brown` uses
``scipy.optimize.least_squares``.
"""

from __future__ import annotations

import numpy as np

_MPA = 1e6  # [Pa] internal scale of the Hoek–Brown fit
_BRACKET_SMOOTH = 1e-3  # [-] width of the smooth clip of the Hoek–Brown bracket in the fit


def hoek_brown(sigma3: np.ndarray | float, sigma_c: float, m: float,
               s: float) -> np.ndarray | float:
    """Hoek–Brown criterion, Eq. 12: σ1 = σ3 + σc (m σ3/σc + s)^0.5 (MODEL.md §14.4).

    Compression positive, σ3 the minor principal stress (negative in tension) [Pa]; NaN where
    the bracket m σ3/σc + s is negative (σ3 < −s σc/m, beyond the equal-biaxial tension point
    σ1 = σ3; uniaxial tension σ1 = 0 is reached earlier, at σ3 = −σt).
    """
    s3 = np.asarray(sigma3, dtype=float)
    b = m * s3 / sigma_c + s
    with np.errstate(invalid="ignore"):
        s1 = np.where(b >= 0.0, s3 + sigma_c * np.sqrt(np.maximum(b, 0.0)), np.nan)
    return float(s1) if s1.ndim == 0 else s1


def hb_tensile_strength(sigma_c: float, m: float, s: float) -> float:
    """Hoek–Brown-implied tensile strength (magnitude), σt = σc(√(m²+4s) − m)/2: the root of
    Eq. 12 with σ1 = 0 (MODEL.md §14.4; reproduces the σt of Tables 2.8/2.10)."""
    return float(sigma_c * (np.sqrt(m * m + 4.0 * s) - m) / 2.0)


def hb_strength_ratio(m: float, s: float = 1.0) -> float:
    """Hoek–Brown-implied σc/σt = (√(m²+4s) + m)/(2s), the reciprocal of
    :func:`hb_tensile_strength`/σc; equals (√(m²+4s) + m)/2 for s = 1 (Tables 2.8/2.10,
    MODEL.md §14.4)."""
    return float((np.sqrt(m * m + 4.0 * s) + m) / (2.0 * s))


def _smooth_bracket(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smooth clip max(b, 0): ½(b + √(b² + δ²)), δ = 1e-3 (equals b to ~δ²/4b for b ≫ δ),
    and its derivative ½(1 + b/√(b² + δ²))."""
    root = np.sqrt(b * b + _BRACKET_SMOOTH**2)
    return 0.5 * (b + root), 0.5 * (1.0 + b / root)


def _hb_residuals(p: np.ndarray, s3: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """σ1 residuals [MPa] of Eq. 12 with the smoothly clipped bracket, p = (m, s, σc/MPa)."""
    m, s, sc = p
    bb, _ = _smooth_bracket(m * s3 / sc + s)
    return s3 + sc * np.sqrt(bb) - s1


def _hb_jacobian(p: np.ndarray, s3: np.ndarray) -> np.ndarray:
    """d(residual)/d(m, s, σc/MPa) [n, 3] of :func:`_hb_residuals`."""
    m, s, sc = p
    bb, db = _smooth_bracket(m * s3 / sc + s)
    root = np.sqrt(bb)
    half = sc * db / (2.0 * root)  # d(σc √B)/db
    return np.stack([half * s3 / sc, half, root - half * m * s3 / sc**2], axis=1)


def fit_hoek_brown(
    sigma3: np.ndarray,
    sigma1: np.ndarray,
    sigma_c: float | None = None,
    s: float | None = None,
    max_nfev: int | None = None,
) -> dict[str, float]:
    """Least-squares fit of Eq. 12 to failure points (σ3, σ1) [Pa], on σ1 (MODEL.md §14.4).

    ``sigma_c`` given (Table 2.4 style: σc = simulated UCS): fit m and s. ``s`` given
    (Tables 2.8/2.10 style, s = 1): fit m and σc. Both given: fit m only. Neither given: s = 1
    is fixed (the intact-rock convention of Tables 2.8/2.10), since Eq. 12 depends on (m, s, σc)
    only through m·σc and s·σc².

    Initial guess from the linearised form (σ1 − σ3)² = m σc σ3 + s σc² (a polyfit in σ3),
    then ``scipy.optimize.least_squares`` (trust-region reflective, analytic Jacobian) on the
    log of the free parameters (positivity: m, s, σc > 0, no upper bound) in MPa units, at
    most ``max_nfev`` residual evaluations (scipy's default when None). Points below the
    tensile cut-off (negative bracket) enter with a smoothly clipped bracket (prediction → σ3)
    instead of NaN.

    Returns:
        ``m``, ``s``, ``sigma_c`` [Pa]; ``rms`` [Pa], the root-mean-square σ1 residual of the
        fitted Eq. 12 (bracket clipped at 0); the standard errors ``m_se``, ``s_se`` [-] and
        ``sigma_c_se`` [Pa] from the Jacobian at the solution, cov = (JᵀJ)⁻¹ Σr²/(n − p)
        over the p free parameters (0 for a fixed parameter, NaN where JᵀJ is singular);
        ``nfev``, the residual evaluations made.

    Raises:
        ValueError: lengths differ, non-finite values, too few points for the free
            parameters, or a non-positive ``sigma_c``, ``s`` or ``max_nfev``.
    """
    from scipy.optimize import least_squares

    s3 = np.asarray(sigma3, dtype=float).ravel() / _MPA
    s1 = np.asarray(sigma1, dtype=float).ravel() / _MPA
    if s3.size != s1.size:
        raise ValueError(f"sigma3, sigma1: lengths differ ({s3.size}, {s1.size})")
    if sigma_c is None and s is None:
        s = 1.0
    if sigma_c is not None and not sigma_c > 0.0:
        raise ValueError(f"sigma_c: must be positive, got {sigma_c}")
    if s is not None and not s > 0.0:
        raise ValueError(f"s: must be positive, got {s}")
    if max_nfev is not None and not max_nfev >= 1:
        raise ValueError(f"max_nfev: must be >= 1, got {max_nfev}")
    n_free = 1 + (sigma_c is None) + (s is None)
    if s3.size < n_free + 1:
        raise ValueError(f"sigma3, sigma1: {s3.size} point(s) for {n_free} free parameter(s); "
                         f"need at least {n_free + 1}")
    if not (np.all(np.isfinite(s3)) and np.all(np.isfinite(s1))):
        raise ValueError("sigma3, sigma1: non-finite values")

    # linearised guess: y = (σ1 − σ3)² = A σ3 + B with A = m σc, B = s σc²
    a_lin, b_lin = np.polyfit(s3, (s1 - s3) ** 2, 1)
    if sigma_c is not None:
        sc0 = sigma_c / _MPA
        s0 = s if s is not None else b_lin / sc0**2
    else:
        s0 = s
        sc0 = np.sqrt(b_lin / s0) if b_lin > 0.0 else float(np.max(s1 - s3))
    m0 = a_lin / sc0
    p0 = np.maximum([m0, s0, sc0], [1e-3, 1e-6, 1e-6])
    free = np.array([True, s is None, sigma_c is None])

    def params(theta: np.ndarray) -> np.ndarray:
        p = p0.copy()
        p[free] = np.exp(theta)
        return p

    def res(theta: np.ndarray) -> np.ndarray:
        return _hb_residuals(params(theta), s3, s1)

    def jac(theta: np.ndarray) -> np.ndarray:
        p = params(theta)
        return _hb_jacobian(p, s3)[:, free] * p[free]  # chain rule: dp/dθ = p

    sol = least_squares(res, np.log(p0[free]), jac=jac, method="trf", ftol=1e-12, xtol=1e-12,
                        gtol=1e-12, max_nfev=max_nfev)
    p = params(sol.x)
    m_f, s_f, sc_f = p
    r = _hb_residuals(p, s3, s1)
    j = _hb_jacobian(p, s3)[:, free]
    se = np.zeros(3)
    dof = s3.size - int(free.sum())
    try:
        cov = np.linalg.inv(j.T @ j) * float(r @ r) / dof
        se[free] = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        se[free] = np.nan
    pred = s3 + sc_f * np.sqrt(np.maximum(m_f * s3 / sc_f + s_f, 0.0))
    rms = float(np.sqrt(np.mean((pred - s1) ** 2))) * _MPA
    return dict(m=float(m_f), s=float(s_f), sigma_c=float(sc_f) * _MPA, rms=rms,
                m_se=float(se[0]), s_se=float(se[1]), sigma_c_se=float(se[2]) * _MPA,
                nfev=int(sol.nfev))


def mohr_coulomb_equivalent(sigma_c: float, m: float, s: float, sigma3_max: float,
                            a: float = 0.5) -> dict[str, float]:
    """Equivalent Mohr–Coulomb friction angle [deg] and cohesion [Pa] of a Hoek–Brown envelope
    over σt < σ3 < σ3max: Hoek, Carranza-Torres & Corkum (2002) closed form, x = σ3max/σc
    (MODEL.md §14.4; reproduces the printed φ of Tables 2.4/2.8/2.10):

    φ = asin{6a m (s + m x)^(a−1) / [2(1+a)(2+a) + 6a m (s + m x)^(a−1)]},
    c = σc[(1+2a)s + (1−a)m x](s + m x)^(a−1) /
        {(1+a)(2+a)√(1 + 6a m (s + m x)^(a−1)/((1+a)(2+a)))}.
    """
    if not sigma_c > 0.0:
        raise ValueError(f"sigma_c: must be positive, got {sigma_c}")
    x = sigma3_max / sigma_c
    base = s + m * x
    if not base > 0.0:
        raise ValueError(f"sigma3_max: s + m*sigma3_max/sigma_c must be positive, got {base}")
    k = (1.0 + a) * (2.0 + a)
    t = 6.0 * a * m * base ** (a - 1.0)
    phi = np.degrees(np.arcsin(t / (2.0 * k + t)))
    c = sigma_c * ((1.0 + 2.0 * a) * s + (1.0 - a) * m * x) * base ** (a - 1.0) / (
        k * np.sqrt(1.0 + t / k))
    return dict(friction_angle_deg=float(phi), cohesion=float(c))
