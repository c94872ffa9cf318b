"""Failure mechanisms of the Brazilian test, read from a run's micro-events (Chapter III).

* :func:`classify_scenario` — Scenario I (tensile crack from the centre), II (damage beneath
  the walls first, indentation type) or the transition (Section 3.3.1; the thesis decides
  visually, the rule here is MODEL.md §14.5's automation).
* :func:`crack_initiation` — the crack-initiation stage of Section 3.6.1: the change of
  slope of N_b/N_d (N_b alone at β = ∞) against the loading step, found by a continuous
  piecewise-linear least-squares fit with an exhaustive breakpoint search.

Pure numpy: these run on recorded histories and crack catalogs, and are tested on hand-made
ones.
"""

from __future__ import annotations

import math

import numpy as np

SCENARIOS = ("I", "II", "transition", "undetermined")


def classify_scenario(position: np.ndarray, step: np.ndarray, centre: np.ndarray,
                      diameter: float, axis: int = 1, first_fraction: float = 0.1,
                      min_cracks: int = 20) -> dict:
    """The failure scenario from where the first micro-cracks appear (MODEL.md §14.5).

    The first ``first_fraction`` of the cracks by break step (at least ``min_cracks``) are
    taken; ``f_centre`` is the fraction of them closer than D/4 to the disk's centre and
    ``f_wall`` the fraction closer than D/8 to either wall contact (the points centre ±
    D/2 along the loading ``axis``); distances are measured in the disk's plane (x, y).
    Scenario I if f_centre ≥ 0.5 and f_wall < 0.2; II if f_wall ≥ 0.5 and f_centre < 0.2;
    otherwise 'transition'; 'undetermined' when fewer than ``min_cracks`` cracks formed.
    Returns dict(scenario, f_centre, f_wall, n_used, n_cracks).
    """
    n = len(step)
    if n < min_cracks:
        return dict(scenario="undetermined", f_centre=math.nan, f_wall=math.nan, n_used=0,
                    n_cracks=n)
    position = np.asarray(position, float)[:, :2]
    used = max(min_cracks, math.ceil(first_fraction * n))
    first = position[np.argsort(np.asarray(step), kind="stable")[:used]]
    c = np.asarray(centre, float)[:2]
    f_centre = float(np.mean(np.linalg.norm(first - c, axis=1) < 0.25 * diameter))
    e = np.zeros(2)
    e[axis] = 0.5 * diameter
    d_wall = np.minimum(np.linalg.norm(first - (c - e), axis=1),
                        np.linalg.norm(first - (c + e), axis=1))
    f_wall = float(np.mean(d_wall < 0.125 * diameter))
    if f_centre >= 0.5 and f_wall < 0.2:
        scenario = "I"
    elif f_wall >= 0.5 and f_centre < 0.2:
        scenario = "II"
    else:
        scenario = "transition"
    return dict(scenario=scenario, f_centre=f_centre, f_wall=f_wall, n_used=used, n_cracks=n)


def _hinge_fit(x: np.ndarray, y: np.ndarray, knots: tuple[float, ...]) -> float:
    """Residual sum of squares of the continuous piecewise-linear least-squares fit with
    breakpoints ``knots``."""
    basis = np.column_stack([np.ones_like(x), x] + [np.maximum(x - k, 0.0) for k in knots])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    r = y - basis @ coef
    return float(r @ r)


def piecewise_linear(x: np.ndarray, y: np.ndarray, segments: int, grid: int = 80,
                     min_points: int = 3) -> tuple[tuple[float, ...], float]:
    """Best continuous piecewise-linear fit of ``segments`` (1–3) pieces by exhaustive search
    over breakpoints at the data's x (thinned to ``grid`` candidates), each piece spanning at
    least ``min_points`` points. Returns (breakpoints, residual sum of squares)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if segments == 1:
        return (), _hinge_fit(x, y, ())
    inner = np.arange(min_points, len(x) - min_points)
    if len(inner) == 0:
        return (), math.inf
    cand = inner[np.unique(np.linspace(0, len(inner) - 1, min(grid, len(inner))).astype(int))]
    best = ((), math.inf)
    if segments == 2:
        for k in cand:
            sse = _hinge_fit(x, y, (x[k],))
            if sse < best[1]:
                best = ((float(x[k]),), sse)
        return best
    if segments != 3:
        raise ValueError(f"segments must be 1, 2 or 3, got {segments}")
    for a in cand:
        for b in cand[cand >= a + min_points]:
            sse = _hinge_fit(x, y, (x[a], x[b]))
            if sse < best[1]:
                best = ((float(x[a]), float(x[b])), sse)
    return best


def crack_initiation(step: np.ndarray, n_broken: np.ndarray, n_damaged: np.ndarray | None,
                     stress: np.ndarray, max_segments: int = 3) -> dict:
    """The crack-initiation stage of Section 3.6.1 (MODEL.md §14.5's algorithm).

    On the records from the first broken bond to the peak of ``stress``, the micro-event
    history h = N_b/N_d (β finite; N_b alone when no bond softened, β = ∞) against the step
    is fitted by continuous piecewise-linear models of 1 … ``max_segments`` pieces; the number
    of pieces is chosen by the Bayesian information criterion (BIC = n ln(SSE/n) + p ln n,
    p = 2 + 2 per breakpoint). The crack initiation is the start of the last piece (the one
    that ends at the peak); with one piece, the first crack. Returns dict(index, step,
    stress, segments, breakpoints, quantity); index −1 and NaN stress when there are fewer
    than 8 records between the first crack and the peak.
    """
    step = np.asarray(step, float)
    stress = np.asarray(stress, float)
    nb = np.asarray(n_broken, float)
    nd = None if n_damaged is None else np.asarray(n_damaged, float)
    k_peak = int(np.argmax(stress))
    cracked = np.nonzero(nb[: k_peak + 1] > 0)[0]
    soft = nd is not None and nd[k_peak] > 0
    quantity = "N_b/N_d" if soft else "N_b"
    out = dict(index=-1, step=-1, stress=math.nan, segments=0, breakpoints=(),
               quantity=quantity)
    if len(cracked) == 0 or k_peak - cracked[0] + 1 < 8:
        return out
    k0 = int(cracked[0])
    x = step[k0: k_peak + 1]
    h = nb[k0: k_peak + 1] / np.maximum(nd[k0: k_peak + 1], 1.0) if soft \
        else nb[k0: k_peak + 1]
    scale = float(np.ptp(h)) or 1.0
    xs = (x - x[0]) / max(float(np.ptp(x)), 1.0)
    n = len(x)
    best = None
    for m in range(1, max_segments + 1):
        knots, sse = piecewise_linear(xs, h / scale, m)
        if not np.isfinite(sse):
            continue
        bic = n * math.log(max(sse, 1e-300) / n) + (2 + 2 * (m - 1)) * math.log(n)
        if best is None or bic < best[0]:
            best = (bic, m, knots)
    if best is None:
        return out
    _, m, knots = best
    start = x[0] + (knots[-1] if knots else 0.0) * max(float(np.ptp(x)), 1.0)
    k = k0 + int(np.argmin(np.abs(x - start)))
    return dict(index=k, step=int(step[k]), stress=float(stress[k]), segments=m,
                breakpoints=tuple(float(x[0] + kn * max(float(np.ptp(x)), 1.0))
                                  for kn in knots), quantity=quantity)
