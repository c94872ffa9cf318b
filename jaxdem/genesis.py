"""Material genesis: dense random packings of disks/spheres and bond installation.

:func:`pack_box` is a geometric packer (numpy + scipy k-d tree): particles are placed at random
at reduced radii in a box, the radii are grown to the target porosity while overlaps are
relaxed by moving each pair apart along its normal, until the largest overlap is a small
fraction of the mean radius. It makes deterministic, nearly force-free dense assemblies for the
engine's tests and benchmarks; bonds are then installed at every contact (and within a small
gap tolerance) by :func:`install_bonds`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from jaxdem.scene import contact_pairs
from jaxdem.validation import check_range


def particle_count(size: tuple[float, ...], rmin: float, rmax: float, porosity: float) -> int:
    """Number of particles (radii uniform in [rmin, rmax]) filling ``size`` at ``porosity``."""
    dim = len(size)
    vol = float(np.prod(size))
    if dim == 2:
        mean_v = math.pi * (rmax**3 - rmin**3) / (3 * (rmax - rmin)) if rmax > rmin \
            else math.pi * rmin**2
    else:
        mean_v = 4 / 3 * math.pi * (rmax**4 - rmin**4) / (4 * (rmax - rmin)) if rmax > rmin \
            else 4 / 3 * math.pi * rmin**3
    return int(round((1 - porosity) * vol / mean_v))


def pack_box(size: tuple[float, ...], rmin: float = 0.8e-3, rmax: float = 1.66e-3,
             porosity: float | None = None, seed: int = 0, max_iter: int = 3000,
             grow_iter: int = 300, tol: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """Dense random packing in the box [0, size] (2D or 3D); radii uniform in [rmin, rmax].

    ``porosity`` defaults to 0.18 (2D) / 0.42 (3D). Returns positions [n, d] and radii [n].
    The packing is relaxed until every overlap is below ``tol`` × mean radius (or for
    ``max_iter`` sweeps); what overlap is left is then removed by shrinking each particle by
    half its largest overlap, so the assembly starts free of contact forces.
    """
    dim = len(size)
    if dim not in (2, 3):
        raise ValueError(f"size must have 2 or 3 components, got {len(size)}")
    for k, s in enumerate(size):
        check_range(f"size[{k}] (ten mean particle diameters at least)", s,
                    10 * (rmin + rmax), math.inf)
    check_range("rmin", rmin, 0.0, rmax, low_open=True)
    if porosity is None:
        porosity = 0.18 if dim == 2 else 0.42
    check_range("porosity", porosity, 0.1 if dim == 2 else 0.3, 0.6)
    rng = np.random.default_rng(seed)
    n = particle_count(size, rmin, rmax, porosity)
    r = rng.uniform(rmin, rmax, n)
    box = np.asarray(size, float)
    x = rng.uniform(0, 1, (n, dim)) * (box - 2 * rmax) + rmax
    rmean = r.mean()
    grow = grow_iter
    margin = 0.2 * rmean
    x_list = None
    for it in range(max_iter):
        s = min(1.0, 0.6 + 0.4 * it / grow)
        rs = r * s
        # Verlet-style candidate list, refreshed once anything moved half the margin
        if x_list is None or np.max(np.abs(x - x_list)) > 0.5 * margin:
            cand = cKDTree(x).query_pairs(2 * rmax + margin, output_type="ndarray")
            x_list = x.copy()
        pairs = cand
        dvec = x[pairs[:, 1]] - x[pairs[:, 0]]
        d = np.linalg.norm(dvec, axis=1)
        over = rs[pairs[:, 0]] + rs[pairs[:, 1]] - d
        hit = over > 0
        pairs, dvec, d, over = pairs[hit], dvec[hit], d[hit], over[hit]
        nvec = dvec / np.maximum(d, 1e-300)[:, None]
        move = np.zeros_like(x)
        # heavier (larger) particles move less
        wa = rs[pairs[:, 1]] ** dim / (rs[pairs[:, 0]] ** dim + rs[pairs[:, 1]] ** dim)
        np.add.at(move, pairs[:, 0], -(0.55 * over * wa)[:, None] * nvec)
        np.add.at(move, pairs[:, 1], (0.55 * over * (1 - wa))[:, None] * nvec)
        x = x + move
        x = np.clip(x, rs[:, None], box - rs[:, None])
        if s >= 1.0 and (over.size == 0 or over.max() < tol * rmean):
            break
    # remove what overlap is left by shrinking each particle by half its largest overlap
    pairs = cKDTree(x).query_pairs(2 * rmax, output_type="ndarray")
    d = np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1)
    over = np.maximum(r[pairs[:, 0]] + r[pairs[:, 1]] - d, 0.0)
    shrink = np.zeros(n)
    np.maximum.at(shrink, pairs[:, 0], 0.5 * over)
    np.maximum.at(shrink, pairs[:, 1], 0.5 * over)
    return x, r - shrink


def install_bonds(position: np.ndarray, radius: np.ndarray, tolerance: float | None = None
                  ) -> np.ndarray:
    """Bond pairs at every contact and within ``tolerance`` [m] of contact: [m, 2], i < j.

    The default, 0.05 × mean radius, bridges the small gaps :func:`pack_box` leaves when it
    removes the last overlaps (it gives a bond coordination of about 4 in 2D); MODEL.md §4
    suggests 1e-6 × mean radius for packings cycled to equilibrium with contact forces."""
    tol = 0.05 * float(np.mean(radius)) if tolerance is None else tolerance
    return contact_pairs(position, radius, tol)


def coordination(n: int, pairs: np.ndarray) -> float:
    """Mean number of bonds (or contacts) per particle."""
    return 2.0 * len(pairs) / max(n, 1)
