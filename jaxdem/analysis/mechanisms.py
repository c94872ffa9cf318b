"""Failure mechanisms of the Brazilian test, read from a run's micro-events (Chapter III).

* :func:`classify_scenario` — Scenario I (tensile crack from the centre), II (damage beneath
  the walls first, indentation type) or the transition (Section 3.3.1; the thesis decides
  visually, the rule here is MODEL.md §14.5's automation).
* :func:`brazilian_stages` — the three stresses of Section 3.6.1: crack initiation (D_3,
  B_2, C_1), nominal peak (A_3) and apparent peak, from the changes of slope of N_b/N_d (N_b
  alone at β = ∞) against the loading step, found by a continuous piecewise-linear
  least-squares fit with an exhaustive breakpoint search; :func:`crack_initiation` and
  :func:`nominal_peak` read one each.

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


def _stage_fit(step, n_broken, n_damaged, stress, max_segments: int = 3) -> dict | None:
    """The continuous piecewise-linear fit of Section 3.6.1's micro-event history.

    On the records from the first broken bond to the peak of ``stress``, h = N_b/N_d (β
    finite; N_b alone when no bond softened, β = ∞) against the step is fitted by continuous
    piecewise-linear models of 1 … ``max_segments`` pieces (exhaustive breakpoint search); the
    number of pieces is chosen by the Bayesian information criterion (BIC = n ln(SSE/n) +
    p ln n, p = 2 + 2 per breakpoint). Returns None when there are fewer than 8 records between
    the first crack and the peak, else dict(edges: record indices of the pieces' ends, first
    crack … peak; slopes: the fitted dh/dstep of each piece; breakpoints: the fitted
    breakpoints' steps; quantity; k0; k_peak).
    """
    step = np.asarray(step, float)
    stress = np.asarray(stress, float)
    nb = np.asarray(n_broken, float)
    nd = None if n_damaged is None else np.asarray(n_damaged, float)
    k_peak = int(np.argmax(stress))
    cracked = np.nonzero(nb[: k_peak + 1] > 0)[0]
    soft = nd is not None and nd[k_peak] > 0
    quantity = "N_b/N_d" if soft else "N_b"
    if len(cracked) == 0 or k_peak - cracked[0] + 1 < 8:
        return dict(quantity=quantity, k_peak=k_peak, edges=None)
    k0 = int(cracked[0])
    x = step[k0: k_peak + 1]
    h = nb[k0: k_peak + 1] / np.maximum(nd[k0: k_peak + 1], 1.0) if soft \
        else nb[k0: k_peak + 1]
    scale = float(np.ptp(h)) or 1.0
    span = max(float(np.ptp(x)), 1.0)
    xs = (x - x[0]) / span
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
        return dict(quantity=quantity, k_peak=k_peak, edges=None)
    _, m, knots = best
    inner = [k0 + int(np.argmin(np.abs(xs - kn))) for kn in knots]
    edges = [k0, *inner, k_peak]
    basis = np.column_stack([np.ones_like(xs), xs] + [np.maximum(xs - kn, 0.0) for kn in knots])
    coef, *_ = np.linalg.lstsq(basis, h / scale, rcond=None)
    slopes = [float(np.sum(coef[1: 2 + i]) * scale / span) for i in range(m)]
    return dict(quantity=quantity, k_peak=k_peak, k0=k0, edges=edges, slopes=slopes,
                breakpoints=tuple(float(x[0] + kn * span) for kn in knots))


def brazilian_stages(step: np.ndarray, n_broken: np.ndarray, n_damaged: np.ndarray | None,
                     stress: np.ndarray, max_segments: int = 3) -> dict:
    """The three stresses Section 3.6.1 reads off a Brazilian test: crack initiation, nominal
    peak and apparent peak (Figs. 3.33–3.36, 3.38–3.39).

    The thesis' picture (β = 0.015, D = 280 mm, Fig. 3.33): the history of N_b/N_d shows "two
    linear segments divided by the point A_3"; "the linear part from D_3 to A_3 corresponds to
    the growth of the main center crack. At A_3 ... the sample is separated into two halves",
    A_3 "represents the nominal peak of BTS", and "the second linear segment from A_3 to the
    end" is the two halves carrying the load as columns until they are crushed, the apparent
    peak. Where the crack-growth segment is the last before the peak the nominal peak is the
    peak itself: β = 0.1, B_2–A_2 is linear up to the peak A_2 and "in the post-peak stage,
    the ratio N_b/N_d shows a shallower slope that is related to the crushing mechanism";
    β = ∞, N_b grows linearly from C_1 (Fig. 3.35) up to the peak.

    Rule (deterministic, no parameter tuned to the thesis' numbers): fit the history from the
    first crack to the peak (:func:`_stage_fit`: 1–3 continuous linear pieces, BIC). The
    crushing/column mechanism shows as a *shallower* slope after a knee. So if the fit has
    at least two pieces and the last piece is shallower than the one before it (a concave
    knee: the slope of h against the step drops there), that knee is A_3: the nominal peak
    ends the piece before the last, and crack initiation (D_3) is that piece's start (the
    first crack when it is the first piece). Otherwise (one piece, or the last knee steepens
    the history) the last piece is the crack growth: initiation is its start (B_2, C_1; the
    first crack with one piece) and the nominal peak is the peak.

    Stresses: the initiation stress is ``stress`` at its record; the nominal peak stress is
    the largest ``stress`` up to and including its record (the load the disk carried until it
    split: a single record's load oscillates with the few particle–wall contacts, Section
    3.6.1); the peak is the largest ``stress`` of all. So initiation ≤ nominal ≤ peak.

    Args:
        step: the records' steps (any affine measure of time works).
        n_broken: N_b over the records.
        n_damaged: N_d over the records (None or zeros: β = ∞).
        stress: the nominal stress 2P/(πDt) over the records (Eq. 13).
        max_segments: most linear pieces fitted.

    Returns:
        dict(initiation_index, initiation_step, initiation_pa, nominal_index, nominal_step,
        nominal_pa, nominal_knee (True when the nominal peak is a knee before the peak),
        peak_index, peak_pa, segments, breakpoints, slopes, quantity). Indices −1 and NaN
        stresses (the peak's excepted) when there are fewer than 8 records between the first
        crack and the peak.
    """
    step = np.asarray(step, float)
    stress = np.asarray(stress, float)
    fit = _stage_fit(step, n_broken, n_damaged, stress, max_segments)
    k_peak = fit["k_peak"]
    out = dict(initiation_index=-1, initiation_step=-1, initiation_pa=math.nan,
               nominal_index=-1, nominal_step=-1, nominal_pa=math.nan, nominal_knee=False,
               peak_index=k_peak, peak_pa=float(stress[k_peak]), segments=0, breakpoints=(),
               slopes=(), quantity=fit["quantity"])
    edges = fit["edges"]
    if edges is None:
        return out
    slopes = fit["slopes"]
    m = len(slopes)
    if m >= 2 and slopes[-1] < slopes[-2]:  # a concave last knee: A_3
        k_ini, k_nom, knee = edges[-3], edges[-2], True
    else:
        k_ini, k_nom, knee = edges[-2], k_peak, False
    out.update(initiation_index=k_ini, initiation_step=int(step[k_ini]),
               initiation_pa=float(stress[k_ini]), nominal_index=k_nom,
               nominal_step=int(step[k_nom]),
               nominal_pa=float(np.max(stress[: k_nom + 1])), nominal_knee=knee, segments=m,
               breakpoints=fit["breakpoints"], slopes=tuple(slopes))
    return out


def crack_initiation(step: np.ndarray, n_broken: np.ndarray, n_damaged: np.ndarray | None,
                     stress: np.ndarray, max_segments: int = 3) -> dict:
    """The crack-initiation stage of Section 3.6.1 (MODEL.md §14.5's algorithm): the start of
    the crack-growth segment of :func:`brazilian_stages` — the start of the last linear piece
    of N_b/N_d (N_b at β = ∞) against the step from the first crack to the peak, or, when
    that last piece is shallower than the one before it (the two halves working as columns
    after the nominal peak A_3, β = 0.015), the start of the piece before it ("the segment
    ending at A_3", MODEL.md §14.5). With one piece, the first crack. Returns dict(index,
    step, stress, segments, breakpoints, quantity); index −1 and NaN stress when there are
    fewer than 8 records between the first crack and the peak.
    """
    st = brazilian_stages(step, n_broken, n_damaged, stress, max_segments)
    return dict(index=st["initiation_index"], step=st["initiation_step"],
                stress=st["initiation_pa"], segments=st["segments"],
                breakpoints=st["breakpoints"], quantity=st["quantity"])


def nominal_peak(step: np.ndarray, n_broken: np.ndarray, n_damaged: np.ndarray | None,
                 stress: np.ndarray, max_segments: int = 3) -> dict:
    """The nominal peak of Section 3.6.1 (A_3, Fig. 3.33): the end of the crack-growth segment
    of :func:`brazilian_stages` (the peak unless a shallower column segment follows it).
    Returns dict(index, step, stress, knee); index −1 and NaN stress when undefined."""
    st = brazilian_stages(step, n_broken, n_damaged, stress, max_segments)
    return dict(index=st["nominal_index"], step=st["nominal_step"], stress=st["nominal_pa"],
                knee=st["nominal_knee"])
