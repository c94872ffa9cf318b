"""Fracture-process-zone (FPZ) length and width from a cloud of damaged-bond positions (the
thesis' Section A.4.2, Figs. A.14 and A.16; MODEL.md §14.8).

Section A.4.2's rule: one micro-event is one mean grain size d̄ wide; the cloud's length is
divided into buckets, the width of the cloud in each bucket is measured, and the bucket widths
are averaged. Here, in the cloud's frame (s along its length, u across it):

* length: from the lowest to the highest event along s, plus one d̄ (each event is a grain
  long too), so a single event is d̄ long and d̄ wide;
* a bucket's width: the spread of its events across, max u − min u, plus d̄ (``measure=
  'extent'``; ``'cover'``: the length of the union of the events' d̄-wide intervals, which
  leaves out the gaps of a sparse bucket); empty buckets are left out of the mean (the thesis
  is silent; an empty bucket is a gap in the cloud, not a zone of no width);
* buckets: ``n_buckets`` of equal length over the cloud's length; default: as many as fit at
  two d̄ each (at least one; the thesis says "several").

The length axis is given (a notched beam's crack runs along y) or, by default, the cloud's
principal axis (its covariance's leading eigenvector). With the crack's tip (the furthest
broken bond along the axis) the process-zone length ahead of the crack (Table A.3's "FPZ
length" beside its "crack tip") is the cloud's tip minus the crack's tip.

Pure numpy; positions in metres (any consistent unit works).
"""

from __future__ import annotations

import math

import numpy as np

BUCKET_GRAINS = 2.0  # default bucket length, in mean grain sizes


def principal_axis(points: np.ndarray) -> np.ndarray:
    """The unit direction of a cloud's largest spread (2D or 3D).

    Args:
        points: [e, d] positions.

    Returns:
        [d] unit vector, signed so that its largest component is positive.
    """
    p = np.atleast_2d(np.asarray(points, float))
    if len(p) < 2:
        out = np.zeros(p.shape[1])
        out[-1] = 1.0
        return out
    c = np.cov((p - p.mean(0)).T)
    w, v = np.linalg.eigh(np.atleast_2d(c))
    a = v[:, int(np.argmax(w))]
    return a if a[int(np.argmax(np.abs(a)))] > 0 else -a


def _frame(points: np.ndarray, axis: np.ndarray, origin: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """(s [e], u [e, d−1]): along ``axis`` from ``origin`` and across it."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    rel = points - origin
    s = rel @ a
    across = rel - s[:, None] * a
    if points.shape[1] == 2:
        u = (across @ np.array([-a[1], a[0]]))[:, None]
    else:  # two directions across the axis
        helper = np.eye(3)[int(np.argmin(np.abs(a)))]
        e1 = np.cross(a, helper)
        e1 /= np.linalg.norm(e1)
        u = np.stack([across @ e1, across @ np.cross(a, e1)], 1)
    return s, u


def _width(u: np.ndarray, grain: float, measure: str) -> float:
    """The width across of one bucket's events ``u`` [k] (one direction across)."""
    if measure == "extent":
        return float(u.max() - u.min()) + grain
    lo = np.sort(u) - 0.5 * grain
    hi = lo + grain
    top = np.maximum.accumulate(hi)
    gaps = np.maximum(lo[1:] - top[:-1], 0.0)
    return float(top[-1] - lo[0] - gaps.sum())


def fpz_size(points: np.ndarray, grain: float, axis: np.ndarray | None = None,
             origin: np.ndarray | None = None, n_buckets: int | None = None,
             measure: str = "extent", crack_tip: float | None = None,
             across: np.ndarray | None = None) -> dict:
    """The FPZ length and width of a cloud of micro-events (Section A.4.2's bucket rule).

    Args:
        points: [e, d] event positions [m] (d = 2 or 3).
        grain: d̄, one event's width and length [m] (the mean grain diameter).
        axis: [d] the cloud's length direction (None: :func:`principal_axis`).
        origin: [d] where s = 0 along the axis (e.g. the notch tip; None: the origin).
        n_buckets: buckets along the length (None: the length / (2 d̄), at least 1).
        measure: 'extent' (max − min across, plus d̄) or 'cover' (the union of the d̄-wide
            intervals).
        crack_tip: s of the traction-free crack's tip [m] (the furthest broken bond along
            the axis, :func:`crack_tip_along`); None: no crack.
        across: [d] 3D: the direction the width is measured in (a beam's length, normal to
            its crack plane; made normal to ``axis``); None: the cloud's largest spread
            across the axis (which in a thin slab may be its thickness). Ignored in 2D.

    Returns:
        ``length`` [m] (d̄ plus the spread along s), ``width`` [m] (mean over the non-empty
        buckets), ``bucket_widths`` [k] (NaN empty), ``bucket_edges`` [k+1] along s,
        ``start`` and ``tip`` (s of the cloud's ends, ± d̄/2), ``fpz_length`` (``tip`` −
        ``crack_tip``, or ``length`` without a crack), ``axis`` [d], ``n_events``; with no
        events, lengths and widths 0.
    """
    if measure not in ("extent", "cover"):
        raise ValueError(f"measure must be 'extent' or 'cover', got {measure!r}")
    if not grain > 0:
        raise ValueError(f"grain must be in (0, inf) m, got {grain!r}")
    p = np.asarray(points, float)
    dim = p.shape[1] if p.ndim == 2 else 2
    p = p.reshape(-1, dim)
    a = principal_axis(p) if axis is None else np.asarray(axis, float) / np.linalg.norm(axis)
    o = np.zeros(dim) if origin is None else np.asarray(origin, float)
    if len(p) == 0:
        return dict(length=0.0, width=0.0, bucket_widths=np.zeros(0),
                    bucket_edges=np.zeros(1), start=math.nan, tip=math.nan, fpz_length=0.0,
                    axis=a, n_events=0)
    s, u = _frame(p, a, o)
    if u.shape[1] == 2 and across is not None:  # 3D: across in the given direction
        c = np.asarray(across, float) - (np.asarray(across, float) @ a) * a
        u = (p - o) @ (c / np.linalg.norm(c))
    elif u.shape[1] == 2:  # 3D: across in the direction of the largest spread
        d2 = principal_axis(u) if len(u) > 1 else np.array([1.0, 0.0])
        u = u @ d2
    else:
        u = u[:, 0]
    start, tip = float(s.min()) - 0.5 * grain, float(s.max()) + 0.5 * grain
    length = tip - start
    k = max(1, int(length / (BUCKET_GRAINS * grain))) if n_buckets is None else int(n_buckets)
    if k < 1:
        raise ValueError(f"n_buckets must be at least 1, got {n_buckets!r}")
    edges = np.linspace(start, tip, k + 1)
    which = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, k - 1)
    widths = np.array([_width(u[which == b], grain, measure) if np.any(which == b)
                       else math.nan for b in range(k)])
    fpz_length = length if crack_tip is None else tip - float(crack_tip)
    return dict(length=length, width=float(np.nanmean(widths)), bucket_widths=widths,
                bucket_edges=edges, start=start, tip=tip, fpz_length=fpz_length, axis=a,
                n_events=int(len(p)))


def attached(points: np.ndarray, anchors: np.ndarray, link: float) -> np.ndarray:
    """The events of a cloud joined to its anchors through chains of events each closer than
    ``link`` to the next: the process zone grown from a notch tip, without the isolated
    events elsewhere (under a loading cylinder, at a support) that would stretch its length
    and narrow its mean bucket width.

    Args:
        points: [e, d] event positions [m].
        anchors: [e] bool, the events the zone starts from (e.g. those near the notch tip).
        link: the largest gap [m] within a chain (e.g. two grain diameters).

    Returns:
        [e] bool: the anchors and every event chained to one.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    if not link > 0:
        raise ValueError(f"link must be in (0, inf) m, got {link!r}")
    p = np.asarray(points, float)
    p = p.reshape(len(p), -1) if p.size else p.reshape(0, 2)
    seed = np.asarray(anchors, bool).reshape(-1)
    if len(seed) != len(p):
        raise ValueError(f"anchors: one flag per event ({len(p)}), got {len(seed)}")
    if not seed.any():
        return np.zeros(len(p), bool)
    pairs = cKDTree(p).query_pairs(link, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                       shape=(len(p), len(p)))
    _, label = connected_components(graph, directed=False)
    return np.isin(label, np.unique(label[seed]))


def crack_tip_along(points: np.ndarray, axis: np.ndarray, origin: np.ndarray | None = None
                    ) -> float | None:
    """The tip of a crack along ``axis``: the largest s of its broken bonds ``points`` [m]
    (None with none).

    Args:
        points: [c, d] broken-bond positions [m].
        axis: [d] the crack's direction.
        origin: [d] where s = 0 (None: the origin).
    """
    p = np.asarray(points, float)
    if p.size == 0:
        return None
    p = np.atleast_2d(p)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    o = np.zeros(p.shape[1]) if origin is None else np.asarray(origin, float)
    return float(((p - o) @ a).max())
