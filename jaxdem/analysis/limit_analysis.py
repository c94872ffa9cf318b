"""The wedge mechanism of Section 3.5: the upper-bound limit analysis of indentation-type
(Scenario II) Brazilian failure, Eqs. 15–25, and what a size series and a crack map say of it.

The mechanism (Fig. 3.29): beneath each wall a wedge (block 1) of side l at angle θ to the
horizontal is pushed in at v₀₁; it drives the two halves (blocks 2, 3) apart across a smooth
tensile crack along the loaded diameter, of length 2R_c − 2l sin θ. The material is
Mohr–Coulomb with a tension cut-off, σ̄_c = 2c cos φ / (1 − sin φ) (Eq. 15), dilatancy ψ = φ.
Equating the dissipation (Eq. 19 in the form consistent with Eq. 21: 4 l c v₁₂ cos φ +
(2R_c − 2l sin θ) σ̄_t v₂₃) to the walls' power 2Pv₀₁ (Eq. 20) gives P (Eq. 21); with
σ^B = 2P/(πD) (Eq. 13) the BTS is σ^B = (l/D) A + B (Eq. 24), with

    A = 2 [σ̄_c (1 − sin φ) − 2 σ̄_t sin θ cos(θ − φ)] / (π sin(θ − φ)),
    B = (2 σ̄_t / π) cot(θ − φ),

and θ = π/4 + φ/2 in the passive mode, so that B/σ̄_t = (2/π) cot(π/4 − φ/2) (Eq. 25).
Eq. 21 is authoritative (the reference's ``ch3_sec_3_5_limit_analysis``: the cos φ of the
slip dissipation is missing from Eq. 19 as printed).

* :func:`coefficients` — A and B of Eq. 24 for a material.
* :func:`bts` — σ^B of Eq. 24.
* :func:`fit_size_series` — σ^B = a/D + B fitted to BTS against D; the constant-l reading
  l = a/A and the per-size l(D) = D (σ^B − B)/A; B/σ̄_t against Eq. 25's range.
* :func:`wedge_size` — the crushed-wedge size measured from a run's crack map.

Plain numpy, SI units (lengths in m, strengths in Pa; 2D, per unit thickness).
"""

from __future__ import annotations

import math

import numpy as np


def passive_theta(phi: float) -> float:
    """The passive-mode wedge angle θ = π/4 + φ/2 [rad] (Section 3.5, before Eq. 25).

    Args:
        phi: friction angle φ [rad].

    Returns:
        θ [rad].
    """
    return 0.25 * math.pi + 0.5 * float(phi)


def coefficients(sigma_c: float, sigma_t: float, phi: float,
                 theta: float | None = None) -> tuple[float, float]:
    """A and B of Eq. 24 (Eqs. 21–23 with Eq. 15), the passive mode θ = π/4 + φ/2 by default.

    With the passive θ, sin θ = cos(θ − φ) and A reduces to
    2 [σ̄_c (1 − sin φ) − σ̄_t (1 + sin φ)] / (π sin(π/4 − φ/2)): A > 0 only when
    σ̄_c/σ̄_t > tan²(π/4 + φ/2), i.e. when the tension cut-off lies inside the Mohr–Coulomb
    envelope.

    Args:
        sigma_c: the material's compressive strength σ̄_c [Pa].
        sigma_t: the material's tensile strength σ̄_t [Pa] (positive).
        phi: friction angle φ [rad] (= dilatancy ψ).
        theta: the wedge's angle to the horizontal θ [rad]; None: π/4 + φ/2. Must satisfy
            0 < θ − φ < π/2.

    Returns:
        (A, B) [Pa].
    """
    th = passive_theta(phi) if theta is None else float(theta)
    d = th - float(phi)
    if not 0.0 < d < 0.5 * math.pi:
        raise ValueError(f"theta - phi = {d:.4g} rad: the mechanism needs 0 < theta - phi < pi/2")
    a = (2.0 * (sigma_c * (1.0 - math.sin(phi)) - 2.0 * sigma_t * math.sin(th) * math.cos(d))
         / (math.pi * math.sin(d)))
    b = 2.0 * sigma_t / (math.pi * math.tan(d))
    return float(a), float(b)


def bts(l_over_d: np.ndarray | float, A: float, B: float) -> np.ndarray | float:
    """The Brazilian tensile strength of the wedge mechanism, σ^B = (l/D) A + B (Eq. 24).

    Args:
        l_over_d: wedge size over disk diameter l/D [-], scalar or array.
        A: Eq. 24's A [Pa] (:func:`coefficients`).
        B: Eq. 24's B [Pa].

    Returns:
        σ^B [Pa], shaped as ``l_over_d``.
    """
    s = np.asarray(l_over_d, float) * A + B
    return float(s) if s.ndim == 0 else s


def eq25_range(phi: float) -> tuple[float, float]:
    """Eq. 25's range of B/σ̄_t: [2/π (φ = 0), (2/π) cot(π/4 − φ/2)] for the passive mode.

    Args:
        phi: friction angle φ [rad] of the upper end.

    Returns:
        (low, high) [-]; (0.6366, 1.3652) at φ = 40°.
    """
    return 2.0 / math.pi, 2.0 / (math.pi * math.tan(0.25 * math.pi - 0.5 * float(phi)))


def fit_size_series(diameter, bts_values, sigma_c: float | None = None,
                    sigma_t: float | None = None, phi: float | None = None,
                    theta: float | None = None) -> dict:
    """Least-squares fit of σ^B = a/D + B to a size series (Eq. 24 with a = l A).

    Every member is one point (several seeds per D are pooled); NaN points are dropped. The
    standard errors are the ordinary least-squares ones, s² (XᵀX)⁻¹ with s² the residual
    variance on n − 2 degrees of freedom (NaN when n ≤ 2). Given the material (σ̄_c, σ̄_t,
    φ), A and B follow from :func:`coefficients` and the fit is read two ways: a constant
    wedge (l = a/A, its error SE(a)/|A|) and a wedge that grows with D,
    l(D) = D (σ̄^B(D) − B)/A from each size's mean BTS and the fitted B (Eq. 24 solved for
    l). B/σ̄_t is set against Eq. 25's range [2/π, (2/π) cot(π/4 − φ/2)].

    Args:
        diameter: D [m] of each member, shape (n,).
        bts_values: BTS σ^B [Pa] of each member, shape (n,).
        sigma_c: the material's σ̄_c [Pa] (optional, with ``sigma_t`` and ``phi``).
        sigma_t: the material's σ̄_t [Pa].
        phi: friction angle φ [rad].
        theta: wedge angle θ [rad]; None: π/4 + φ/2.

    Returns:
        dict with ``a`` [Pa m], ``B`` [Pa], ``a_se``, ``B_se``, ``cov`` (2 × 2, [a, B]),
        ``residual_sd`` [Pa], ``n``, ``dof``, ``diameters`` [m] (the distinct sizes),
        ``bts_mean`` [Pa] (per size), ``bts_sd`` [Pa] (per size, NaN with one point); with the
        material also ``A``, ``B_theory`` [Pa], ``l`` [m], ``l_se`` [m], ``l_per_size`` [m],
        ``theta`` [rad], ``B_over_sigma_t``, ``B_over_sigma_t_se``,
        ``B_theory_over_sigma_t`` and ``eq25_range`` (low, high).
    """
    d = np.asarray(diameter, float).ravel()
    s = np.asarray(bts_values, float).ravel()
    if d.shape != s.shape:
        raise ValueError(f"diameter {d.shape} and bts {s.shape} differ in shape")
    ok = np.isfinite(d) & np.isfinite(s)
    d, s = d[ok], s[ok]
    if len(np.unique(d)) < 2:
        raise ValueError("the fit needs at least two distinct diameters with a finite BTS")
    if np.any(d <= 0):
        raise ValueError("diameters must be positive")
    x = np.column_stack([1.0 / d, np.ones_like(d)])
    coef, *_ = np.linalg.lstsq(x, s, rcond=None)
    n = len(s)
    dof = n - 2
    res = s - x @ coef
    s2 = float(res @ res) / dof if dof > 0 else math.nan
    cov = s2 * np.linalg.inv(x.T @ x)
    sizes = np.unique(d)
    mean = np.array([s[d == v].mean() for v in sizes])
    sd = np.array([s[d == v].std(ddof=1) if np.sum(d == v) > 1 else math.nan for v in sizes])
    out = dict(a=float(coef[0]), B=float(coef[1]), a_se=float(math.sqrt(cov[0, 0])),
               B_se=float(math.sqrt(cov[1, 1])), cov=cov, residual_sd=math.sqrt(s2),
               n=n, dof=dof, diameters=sizes, bts_mean=mean, bts_sd=sd)
    if sigma_c is not None and sigma_t is not None and phi is not None:
        th = passive_theta(phi) if theta is None else float(theta)
        A, b_th = coefficients(sigma_c, sigma_t, phi, th)
        out.update(A=A, B_theory=b_th, theta=th, l=out["a"] / A, l_se=out["a_se"] / abs(A),
                   l_per_size=sizes * (mean - out["B"]) / A,
                   B_over_sigma_t=out["B"] / sigma_t, B_over_sigma_t_se=out["B_se"] / sigma_t,
                   B_theory_over_sigma_t=b_th / sigma_t, eq25_range=eq25_range(phi))
    return out


def wedge_size(crack_positions, crack_steps, centre, diameter: float, upto_step: float,
               band: float = 0.25, quantile: float = 0.9, theta: float | None = None,
               min_cracks: int = 3) -> dict:
    """The crushed-wedge size of a run measured from its crack map (the l of Eqs. 21–24).

    Definition: the cracks formed up to ``upto_step`` (``crack_steps`` ≤ it; padding, a
    negative step or a NaN position, dropped) that lie in the band |x − x_c| < ``band`` · D
    about the loading axis are split between the two walls (the bottom wall contact at
    y_c − D/2, the top one at y_c + D/2; each wall takes the cracks of its half, depth
    below it in [0, D/2)). A wall's wedge depth h is the ``quantile`` (0.9) of its cracks'
    depths below the wall, along the loading axis y; NaN when fewer than ``min_cracks``.
    h is the mean over the walls with a depth. The wedge of Fig. 3.29 of side l at angle θ
    reaches l sin θ below the wall (the tensile crack is 2R_c − 2l sin θ long), so
    l = h / sin θ when ``theta`` is given, else l = h (the vertical extent itself).
    Crack positions are bond contact points: the shallowest lie about one particle radius
    below the wall.

    Args:
        crack_positions: crack positions [m], shape (n, 2) or (n, 3) (x, y[, z]).
        crack_steps: break step of each crack, shape (n,).
        centre: the disk's centre [m], (x_c, y_c[, z_c]).
        diameter: D [m].
        upto_step: last step counted (the peak's step, say).
        band: half-width of the band about the loading axis, in D (default 1/4).
        quantile: the depth quantile taken as a wall's wedge depth (default 0.9).
        theta: the wedge angle θ [rad] for l = h / sin θ; None: l = h.
        min_cracks: fewest cracks for a wall's depth.

    Returns:
        dict with ``l`` [m], ``depth`` h [m], ``depth_bottom``, ``depth_top`` [m],
        ``n_bottom``, ``n_top`` (cracks used per wall) and ``l_over_d`` [-].
    """
    p = np.asarray(crack_positions, float)
    p = p.reshape(0, 2) if p.size == 0 else p
    st = np.asarray(crack_steps, float).ravel()
    if len(p) != len(st):
        raise ValueError(f"{len(p)} positions and {len(st)} steps")
    c = np.asarray(centre, float)
    r = 0.5 * float(diameter)
    ok = (st >= 0) & (st <= upto_step) & np.all(np.isfinite(p[:, :2]), axis=1)
    p = p[ok]
    p = p[np.abs(p[:, 0] - c[0]) < band * diameter]
    depth_b = p[:, 1] - (c[1] - r)
    depth_t = (c[1] + r) - p[:, 1]
    out = {}
    for name, dep in (("bottom", depth_b), ("top", depth_t)):
        dep = dep[(dep >= 0.0) & (dep < r)]
        out[f"n_{name}"] = int(len(dep))
        out[f"depth_{name}"] = (float(np.quantile(dep, quantile)) if len(dep) >= min_cracks
                                else math.nan)
    walls = [v for v in (out["depth_bottom"], out["depth_top"]) if np.isfinite(v)]
    h = float(np.mean(walls)) if walls else math.nan
    ell = h / math.sin(theta) if theta is not None else h
    out.update(depth=h, l=ell, l_over_d=ell / float(diameter))
    return out
