"""Micro-crack orientation histograms (the thesis' Section 4.6): the directions of the
micro-cracks in 2D, over 0–180° in 20 buckets, tensile and shear cracks counted apart. A
shear crack's micro-cracks are strongly oriented, a shear zone's spread out evenly.

A micro-crack is a broken bond; its direction is that of the crack line, perpendicular to
the bond's normal (the line joining the two particle centres at breakage), as PFC draws a
micro-crack (``of='normal'`` counts the bond normals themselves). Angles are measured from
+x counter-clockwise and taken modulo 180°.

Pure numpy: it runs on a result's crack catalog (``crack_normal``, ``crack_mode``,
:func:`jaxdem.engine.records.crack_variables`) and is tested on hand-made crack sets.
"""

from __future__ import annotations

import numpy as np

BINS = 20  # Section 4.6: "we divide this angle range into 20 buckets"
TENSION, SHEAR = 1, 2  # crack_mode


def crack_angles(normal: np.ndarray, of: str = "crack") -> np.ndarray:
    """The micro-cracks' directions [deg] in [0, 180).

    Args:
        normal: [c, ≥2] the bond normals at breakage (their x and y components are used).
        of: 'crack' the crack line (the normal turned by 90°) or 'normal' the bond normal.

    Returns:
        [c] angles from +x, counter-clockwise, modulo 180°.
    """
    if of not in ("crack", "normal"):
        raise ValueError(f"of must be 'crack' or 'normal', got {of!r}")
    n = np.asarray(normal, float)
    if n.size == 0:
        return np.zeros(0)
    n = np.atleast_2d(n)
    theta = np.degrees(np.arctan2(n[:, 1], n[:, 0])) + (90.0 if of == "crack" else 0.0)
    theta = np.mod(theta, 180.0)
    return np.where(theta >= 180.0, 0.0, theta)  # a -0.0 rounding up to 180


def orientation_histogram(normal: np.ndarray, mode: np.ndarray, bins: int = BINS,
                          of: str = "crack", select: np.ndarray | None = None) -> dict:
    """The orientation histogram of a crack set, tensile and shear cracks apart (Section 4.6).

    Args:
        normal: [c, ≥2] the bond normals at breakage.
        mode: [c] 1 tension, 2 shear.
        bins: the number of buckets over 0–180° (20 in the thesis).
        of: 'crack' (default) the crack lines' directions, or 'normal' the bond normals'.
        select: [c] bool, the cracks counted (e.g. those in a shear zone, or before the
            peak); default all.

    Returns:
        ``edges_deg`` [bins + 1], ``centres_deg`` [bins], ``tensile`` [bins] and ``shear``
        [bins] counts, ``total`` [bins] (their sum), and ``n_tensile``, ``n_shear``.
    """
    if int(bins) != bins or bins < 1:
        raise ValueError(f"bins must be a positive integer, got {bins!r}")
    mode = np.asarray(mode).reshape(-1)
    theta = crack_angles(normal, of)
    if len(theta) != len(mode):
        raise ValueError(f"normal has {len(theta)} cracks but mode {len(mode)}")
    keep = np.ones(len(mode), bool) if select is None else np.asarray(select, bool)
    edges = np.linspace(0.0, 180.0, int(bins) + 1)
    k = np.minimum((theta / 180.0 * bins).astype(int), int(bins) - 1)
    tensile = np.bincount(k[keep & (mode == TENSION)], minlength=int(bins))
    shear = np.bincount(k[keep & (mode == SHEAR)], minlength=int(bins))
    return dict(edges_deg=edges, centres_deg=0.5 * (edges[1:] + edges[:-1]), tensile=tensile,
                shear=shear, total=tensile + shear, n_tensile=int(tensile.sum()),
                n_shear=int(shear.sum()))


def result_orientation_histogram(ds, bins: int = BINS, of: str = "crack",
                                 box: tuple | None = None, until_step: int | None = None
                                 ) -> dict:
    """:func:`orientation_histogram` of a result Dataset's crack catalog.

    Args:
        ds: a test's result (``crack_normal``, ``crack_mode``, ``crack_position``,
            ``crack_step`` over ``crack``).
        bins: buckets over 0–180°.
        of: 'crack' or 'normal'.
        box: ((x0, y0), (x1, y1)) [m]: count only the cracks whose position lies in this box
            (a shear zone, the shear crack between two zones).
        until_step: count only the cracks broken at or before this step (e.g. the peak's).

    Returns:
        As :func:`orientation_histogram`.
    """
    normal = np.asarray(ds["crack_normal"].values).reshape(-1, ds.sizes.get("axis", 2))
    mode = np.asarray(ds["crack_mode"].values)
    keep = np.ones(len(mode), bool)
    if box is not None:
        p = np.asarray(ds["crack_position"].values).reshape(len(mode), -1)[:, :2]
        lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
        keep &= np.all((p >= lo) & (p <= hi), axis=1)
    if until_step is not None:
        keep &= np.asarray(ds["crack_step"].values) <= until_step
    return orientation_histogram(normal, mode, bins=bins, of=of, select=keep)
