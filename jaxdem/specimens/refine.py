"""A refined zone in a 2D assembly: each particle in the zone replaced by two smaller ones of
the same total area, by the thesis' Eqs. 42–43 (Section A.4.1; MODEL.md §14.8).

Eqs. 42–43: r₁ = s₁ + φ(s₂ − s₁), r₂ = √(r₀² − r₁²), s₁ = r₀(1 + ξ^(2/l))^(−1/2),
s₂ = r₀/√2, with ξ the baseline's radius ratio R_max/R_min, l the refinement level and
φ ∈ [0, 1]. The area is kept (r₁² + r₂² = r₀²) and the two children's ratio is
r₂/r₁ ≤ ξ^(1/l) (equal at φ = 0, one at φ = 1).

Choices where the thesis is silent (docs/notched_beam.md):

* the level l is the number of times the split is applied: level l splits every particle,
  then every child, l times, each split with the ratio ξ^(1/l), so that l levels leave at most
  ξ between the two smallest children of one parent's line (Table A.7's refined mean radius,
  half the baseline's, is what two levels give);
* the two children sit on a diameter of the parent, in a random direction (seeded), each
  touching the parent's rim from inside: the placement inside the parent with the least
  overlap between them (two disks of the parent's area cannot fit inside it without overlap:
  r₁ + r₂ > r₀ whenever r₁, r₂ > 0);
* that overlap is then removed as far as it goes by moving the new particles and a halo of
  untouched ones around the zone (eight baseline mean diameters by default; the rest are
  held), pair overlaps pushed apart in turn (a projection, :func:`separate`) until every
  overlap is at most 1e-5 × the children's mean radius (a bonded pair's point contact would
  otherwise start loaded: K_n = 1e11 N/m in 2D makes 1e-8 m of overlap 1 kN/m). The moving
  particles are not held inside the old bounding box: the zone's faces bulge by up to about
  a grain (moving the children alone, or holding them in the box, jams with overlaps of
  ~10 % of a child's radius: measured, docs/notched_beam.md); the residual overlap is
  reported;
* the bonds among held particles are kept; every pair with a moving particle gets a bond
  where it touches or lies within the bonding tolerance
  (:func:`jaxdem.specimens.genesis.install_bonds`'s default, 0.05 × the mean radius).
"""

from __future__ import annotations

import math

import numpy as np

from jaxdem.common.validation import check_range
from jaxdem.specimens.assembly import Assembly


def split_radii(r0, xi: float, level: int = 1, phi: float = 1.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """The two children's radii of one split, Eqs. 42–43.

    Args:
        r0: the parent radii r₀ [m] (any shape).
        xi: ξ, the baseline's radius ratio R_max/R_min (≥ 1).
        level: l, the refinement level (≥ 1).
        phi: φ ∈ [0, 1], the refinement parameter.

    Returns:
        (r₁, r₂) [m], r₁ ≤ r₂, r₁² + r₂² = r₀².
    """
    check_range("xi", xi, 1.0, math.inf)
    check_range("level", level, 1, 64)
    check_range("phi", phi, 0.0, 1.0)
    r0 = np.asarray(r0, float)
    s1 = r0 * (1.0 + xi ** (2.0 / level)) ** -0.5
    s2 = r0 / math.sqrt(2.0)
    r1 = s1 + phi * (s2 - s1)  # Eq. 42
    r2 = np.sqrt(np.maximum(r0**2 - r1**2, 0.0))  # Eq. 43
    return r1, r2


def split_positions(centre: np.ndarray, r0: np.ndarray, r1: np.ndarray, r2: np.ndarray,
                    angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The children's centres: on the parent's diameter at ``angle``, each touching the
    parent's rim from inside.

    Args:
        centre: [n, 2] parent centres [m].
        r0, r1, r2: [n] parent and children radii [m].
        angle: [n] the diameter's direction [rad].

    Returns:
        ([n, 2], [n, 2]) the centres of the r₁ and r₂ children [m].
    """
    e = np.stack([np.cos(angle), np.sin(angle)], 1)
    return centre - (r0 - r1)[:, None] * e, centre + (r0 - r2)[:, None] * e


OVERLAP_TOL = 1e-5  # the largest overlap :func:`refine` leaves, × the children's mean radius
GROW_FROM = 0.7  # the moving particles' starting size in :func:`separate`, × their radius
GROW_SWEEPS = 500  # ... grown to their full size over this many sweeps
MOMENTUM = 0.9  # heavy-ball momentum of the sweeps in :func:`separate`, restarted when the
# overlaps grow (it speeds up the slow, diffusive escape of the zone's excess area)


def _pairs(x: np.ndarray, r: np.ndarray, moving: np.ndarray, reach: float) -> np.ndarray:
    from scipy.spatial import cKDTree

    p = cKDTree(x).query_pairs(reach, output_type="ndarray")
    if len(p) == 0:
        return p.reshape(0, 2)
    return p[moving[p[:, 0]] | moving[p[:, 1]]]


def _near(x: np.ndarray, centres: np.ndarray, reach: float) -> np.ndarray:
    """[n] bool: the points ``x`` within ``reach`` of one of ``centres``."""
    from scipy.spatial import cKDTree

    if len(centres) == 0 or reach <= 0:
        return np.zeros(len(x), bool)
    d, _ = cKDTree(centres).query(x, distance_upper_bound=reach)
    return np.isfinite(d)


def overlaps(x: np.ndarray, r: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """[p] the overlaps r_i + r_j − |x_j − x_i| of ``pairs`` [m] (negative: a gap)."""
    d = np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1)
    return r[pairs[:, 0]] + r[pairs[:, 1]] - d


def separate(x: np.ndarray, r: np.ndarray, moving: np.ndarray, lo: np.ndarray | None = None,
             hi: np.ndarray | None = None, iterations: int = 5000,
             tolerance: float = 0.0) -> np.ndarray:
    """Push overlapping pairs apart, moving only the ``moving`` particles (a Jacobi
    projection: each pair's overlap split between its moving members, the moves of one sweep
    summed per particle and divided by the square root of their number, with heavy-ball
    momentum 0.9 restarted whenever the sum of squared overlaps grows), the moving ones
    grown from 0.7 of their radii to their full size over the first 500 sweeps and
    kept inside the box [lo + r, hi − r] when one is given; it stops once every overlap is
    at most ``tolerance``.

    Args:
        x: [n, 2] centres [m].
        r: [n] radii [m].
        moving: [n] bool.
        lo, hi: [2] the box [m] (None: none).
        iterations: the most sweeps.
        tolerance: the largest overlap left [m].

    Returns:
        [n, 2] the new centres (the held ones unchanged).
    """
    x = np.array(x, float)
    r = np.asarray(r, float)
    reach = 2.0 * float(r.max())
    grow = min(max(1, iterations // 2), GROW_SWEEPS)
    tol = float(tolerance)
    vel = np.zeros_like(x)
    last = math.inf
    for it in range(iterations):
        # the moving particles grow from GROW_FROM of their size over the first half (as a
        # genesis expands its radii), which untangles the overlaps a split leaves
        f = GROW_FROM + (1.0 - GROW_FROM) * min(1.0, (it + 1) / grow)
        rr = np.where(moving, f * r, r)
        if it % 10 == 0:
            pairs = _pairs(x, r, moving, 1.05 * reach)
        if len(pairs) == 0:
            break
        ov = overlaps(x, rr, pairs)
        hit = ov > 0
        if f >= 1.0 and not np.any(ov > tol):
            break
        if not hit.any():
            continue
        p, ov = pairs[hit], ov[hit]
        energy = float(np.sum(ov**2))
        if energy > last:  # restart the momentum when the overlaps grew
            vel[:] = 0.0
        last = energy
        i, j = p[:, 0], p[:, 1]
        d = x[j] - x[i]
        n = d / np.maximum(np.linalg.norm(d, axis=1), 1e-30)[:, None]
        mi, mj = moving[i], moving[j]
        share = np.where(mi & mj, 0.5, 1.0)
        push = np.zeros_like(x)
        count = np.zeros(len(x))
        np.add.at(push, i[mi], -(share * ov)[mi, None] * n[mi])
        np.add.at(push, j[mj], (share * ov)[mj, None] * n[mj])
        np.add.at(count, i[mi], 1.0)
        np.add.at(count, j[mj], 1.0)
        move = moving & (count > 0)
        step = np.zeros_like(x)
        step[move] = push[move] / np.sqrt(count[move, None])
        vel = MOMENTUM * vel + step
        x[moving] += vel[moving]
        if lo is not None:
            x[moving] = np.clip(x[moving], lo + rr[moving, None], hi - rr[moving, None])
    return x


def refine(a: Assembly, zone: np.ndarray, xi: float | None = None, level: int = 1,
           phi: float = 1.0, seed: int = 0, iterations: int = 20_000,
           halo: float = 8.0, bond_tolerance: float | None = None) -> Assembly:
    """The assembly with the particles of ``zone`` split by Eqs. 42–43 (module docstring).

    Args:
        a: a 2D bonded assembly.
        zone: [n] bool, the particles to split.
        xi: ξ the baseline radius ratio (None: R_max/R_min of ``a``).
        level: l, the refinement level: the split applied l times.
        phi: φ ∈ [0, 1].
        seed: seed of the split directions.
        iterations: the most sweeps of :func:`separate` (it stops once the overlaps are
            at most 1e-5 × the children's mean radius).
        halo: the untouched particles whose centres lie within this many baseline mean
            diameters of a split parent's centre move too (their bonds are made again), so
            that the new particles can spread into the pores around the zone.
        bond_tolerance: [m] gap within which a pair with a new particle is bonded (None:
            0.05 × the mean radius of the new assembly).

    Returns:
        The refined :class:`Assembly`: the untouched particles first (in their order), then
        the new ones; ``info``: ``refined_level``, ``refined_phi``, ``refined_xi``,
        ``refined_parents``, ``refined_children``, ``refined_max_overlap_m`` (the largest
        overlap left on a pair with a new particle; above ``refined_overlap_tolerance_m``
        the relaxation did not converge in ``iterations``), ``refined_mean_radius_m``,
        ``refined_unbonded`` (new particles left without a bond, floaters in a pore).
    """
    if a.dim != 2:
        raise ValueError("refine: the refined zone is 2D (Section A.4)")
    zone = np.asarray(zone, bool)
    if zone.shape != (a.n_particles,):
        raise ValueError(f"zone must be [{a.n_particles}] bool, got shape {zone.shape}")
    xi = float(a.radius.max() / a.radius.min()) if xi is None else float(xi)
    rng = np.random.default_rng(seed)
    x, r = a.position[zone], a.radius[zone]
    for _ in range(int(level)):
        r1, r2 = split_radii(r, xi, level, phi)
        c1, c2 = split_positions(x, r, r1, r2, rng.uniform(0.0, 2.0 * math.pi, len(r)))
        x, r = np.concatenate([c1, c2]), np.concatenate([r1, r2])
    keep = a.subset(~zone)
    pos = np.concatenate([keep.position, x])
    rad = np.concatenate([keep.radius, r])
    moving = np.r_[_near(keep.position, a.position[zone], 2.0 * halo * float(a.radius.mean())),
                   np.ones(len(r), bool)]
    old = keep.bonds[~(moving[keep.bonds[:, 0]] | moving[keep.bonds[:, 1]])]
    lo, hi = a.bounds()
    pos = separate(pos, rad, moving, None, None, iterations,
                   OVERLAP_TOL * float(r.mean()) if len(r) else 0.0)
    tol = 0.05 * float(rad.mean()) if bond_tolerance is None else float(bond_tolerance)
    cand = _pairs(pos, rad, moving, 2.0 * float(rad.max()) + tol)
    gap = -overlaps(pos, rad, cand) if len(cand) else np.zeros(0)
    new = np.sort(cand[gap <= tol], axis=1) if len(cand) else cand
    bonds = np.concatenate([old, new]).astype(np.int64)
    bonds = bonds[np.lexsort((bonds[:, 1], bonds[:, 0]))]
    info = dict(a.info)
    info.update(refined_level=int(level), refined_phi=float(phi), refined_xi=xi,
                refined_parents=int(zone.sum()), refined_children=int(len(r)),
                refined_max_overlap_m=float(max(0.0, -gap.min())) if len(gap) else 0.0,
                refined_overlap_tolerance_m=OVERLAP_TOL * float(r.mean()) if len(r) else 0.0,
                refined_mean_radius_m=float(r.mean()) if len(r) else math.nan,
                refined_unbonded=int(len(r) - len(np.intersect1d(
                    np.arange(keep.n_particles, len(rad)), bonds.ravel()))))
    return Assembly(pos, rad, bonds, a.density, info)
