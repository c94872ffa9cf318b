"""Material genesis: dense random packings of disks/spheres and bond installation.

:func:`make_assembly` is the procedure PFC users know (Potyondy & Cundall 2004, the thesis'
"[98]"; MODEL.md §14.1): particles placed at reduced radii in a container, radii expanded to
the target porosity, brought to frictionless static equilibrium against the fixed walls with
a small isotropic stress installed by scaling the radii, floaters (particles with fewer than
d + 1 contacts) grown until they touch d + 1 neighbours, and parallel bonds installed at every
contact.

:func:`pack_box` is the geometric packer (numpy + scipy k-d tree): particles are placed at random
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

from jaxdem.common.validation import check_range
from jaxdem.engine.scene import contact_pairs
from jaxdem.physics.materials import Material, contact_stiffness
from jaxdem.specimens.assembly import Assembly
from jaxdem.specimens.fabric import contact_counts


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


def _check_container(container: str, size: tuple[float, ...]) -> None:
    """A container is 'box' or 'disk'; a disk (inscribed in the square) needs size[0] ==
    size[1], its diameter."""
    if container not in ("box", "disk"):
        raise ValueError(f"container must be 'box' or 'disk', got {container!r}")
    if container == "disk" and abs(size[0] - size[1]) > 1e-12 * size[0]:
        raise ValueError("container='disk' needs size[0] == size[1] (the diameter)")


def pack_box(size: tuple[float, ...], rmin: float = 0.8e-3, rmax: float = 1.66e-3,
             porosity: float | None = None, seed: int = 0, max_iter: int = 3000,
             grow_iter: int = 300, tol: float = 1e-4, shrink: bool = True,
             container: str = "box") -> tuple[np.ndarray, np.ndarray]:
    """Dense random packing in the box [0, size] (2D or 3D); radii uniform in [rmin, rmax].

    ``container`` 'disk' packs inside the circle (3D: the cylinder along z) inscribed in the
    square size[0] = size[1] instead, each particle held within the rim as a frictionless
    circular wall holds it, so the packing's edge is as smooth as PFC's genesis inside a
    circular wall makes it (a disk carved from a box has a rim as rough as a particle).

    ``porosity`` defaults to 0.18 (2D) / 0.42 (3D). Returns positions [n, d] and radii [n].
    The packing is relaxed until every overlap is below ``tol`` × mean radius (or for
    ``max_iter`` sweeps); unless ``shrink`` is false, what overlap is left is then removed by
    shrinking each particle by half its largest overlap, so the assembly starts free of
    contact forces.
    """
    dim = len(size)
    if dim not in (2, 3):
        raise ValueError(f"size must have 2 or 3 components, got {len(size)}")
    for k, s in enumerate(size):
        # a side may be thin (the 3D Brazilian slice is 10 mm, about four diameters)
        check_range(f"size[{k}] (two largest particle diameters at least)", s,
                    4 * rmax, math.inf)
    check_range("rmin", rmin, 0.0, rmax, low_open=True)
    if porosity is None:
        porosity = 0.18 if dim == 2 else 0.42
    check_range("porosity", porosity, 0.1 if dim == 2 else 0.3, 0.6)
    _check_container(container, size)
    rng = np.random.default_rng(seed)
    box = np.asarray(size, float)
    rim = 0.5 * box[0]  # the disk container's radius, centred in the square
    area = math.pi * rim**2 / (box[0] * box[1]) if container == "disk" else 1.0
    n = int(round(area * particle_count(size, rmin, rmax, porosity)))
    r = rng.uniform(rmin, rmax, n)
    x = rng.uniform(0, 1, (n, dim)) * (box - 2 * rmax) + rmax
    if container == "disk":  # uniform in the circle
        rho = (rim - rmax) * np.sqrt(rng.uniform(0, 1, n))
        phi = rng.uniform(0, 2 * math.pi, n)
        x[:, 0] = rim + rho * np.cos(phi)
        x[:, 1] = rim + rho * np.sin(phi)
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
        if container == "disk":  # back inside the rim, radially
            dxy = x[:, :2] - rim
            rho = np.linalg.norm(dxy, axis=1)
            out = rho > rim - rs
            x[out, :2] = rim + dxy[out] * ((rim - rs[out]) / rho[out])[:, None]
        if s >= 1.0 and (over.size == 0 or over.max() < tol * rmean):
            break
    if not shrink:
        return x, r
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


def _box_gaps(box: np.ndarray):
    """Gaps [n, 2d] of particles to the walls of the box [0, box] (lower, upper per axis)."""

    def gaps(x: np.ndarray, r: np.ndarray) -> np.ndarray:
        return np.stack([g for ax in range(x.shape[1])
                         for g in (x[:, ax] - r, box[ax] - x[:, ax] - r)], 1)

    return gaps


def _disk_gaps(box: np.ndarray):
    """Gaps [n, w] of particles to a disk container inscribed in the box [0, box]: the circle
    (2D) or the cylinder along z and its two end planes (3D)."""
    c = 0.5 * box[:2]
    radius = 0.5 * box[0]

    def gaps(x: np.ndarray, r: np.ndarray) -> np.ndarray:
        g = [radius - np.linalg.norm(x[:, :2] - c, axis=1) - r]
        if x.shape[1] == 3:
            g += [x[:, 2] - r, box[2] - x[:, 2] - r]
        return np.stack(g, 1)

    return gaps


def _contact_count(x: np.ndarray, r: np.ndarray, wall_gaps, tol: float) -> np.ndarray:
    """Contacts of each particle (gap ≤ ``tol``) with the others and with the container's
    walls (``wall_gaps(x, r)`` [n, w])."""
    count = contact_counts(len(r), contact_pairs(x, r, tol))
    return count + np.sum(wall_gaps(x, r) <= tol, axis=1)


def _gap_to_touch(x: np.ndarray, r: np.ndarray, wall_gaps, which: np.ndarray,
                  k: int, tol: float) -> np.ndarray:
    """Radius increase [n] that makes each particle in ``which`` touch its k nearest
    neighbours (particles or walls); zero for the others."""
    grow = np.zeros(len(r))
    idx = np.nonzero(which)[0]
    if idx.size == 0:
        return grow
    tree = cKDTree(x)
    kq = min(len(r), k + 12)
    dist, nb = tree.query(x[idx], kq)
    gaps = dist[:, 1:] - r[idx, None] - r[nb[:, 1:]]
    gaps = np.sort(np.concatenate([gaps, wall_gaps(x[idx], r[idx])], 1), 1)
    grow[idx] = np.maximum(gaps[:, k - 1], 0.0) + tol
    return grow


def _wall_stiffness(mat: Material, r: np.ndarray, dim: int) -> np.ndarray:
    """K_n [n] of each particle against a rigid wall: as against an equal particle, the
    engine's wall contact (:mod:`jaxdem.physics.walls`)."""
    return contact_stiffness(mat, r, r, dim)[0]


def _pair_factor(mat: Material, dim: int) -> float:
    """The pair stiffness in :func:`jaxdem.specimens.relax.relax`'s form: 2D the constant K_n
    [N/m]; 3D the factor c [N/m²] of K_n = c r_A r_B/(r_A + r_B) (K_n of two spheres of
    radius 1 m, times 2)."""
    if dim == 2:
        return float(contact_stiffness(mat, np.ones(1), np.ones(1), 2)[0][0])
    if mat.contact_3d != "series":
        raise ValueError("the genesis needs Material(contact_3d='series') in 3D")
    return 2.0 * float(contact_stiffness(mat, np.ones(1), np.ones(1), 3)[0][0])


def make_assembly(size: tuple[float, ...], rmin: float = 0.8e-3, rmax: float = 1.66e-3,
                  porosity: float | None = None, isotropic_stress: float = 0.5e6,
                  seed: int = 0, density: float = 2630.0, bond_tolerance: float = 1e-6,
                  container: str = "box", floaters: str = "expand", max_expansions: int = 40,
                  floater_steps: int = 4000,
                  ladder: tuple[float, ...] = (100.0, 10.0, 1.0), force_tol: float = 1e-3,
                  stress_tol: float = 1e-3, max_steps: int = 200_000, material=None,
                  progress: bool = False) -> Assembly:
    """A bonded assembly in a container made the PFC way (Potyondy & Cundall 2004, the
    thesis' [98]; MODEL.md §14.1, A15).

    1. Particles are placed at random at reduced radii (uniform in [rmin, rmax]) in the
       container and their radii expanded to the target ``porosity`` while overlaps are
       relaxed (:func:`pack_box`).
    2. The packing is brought to frictionless static equilibrium against the container's
       fixed walls, with the isotropic stress installed by scaling all radii by one factor
       (:func:`jaxdem.specimens.relax.relax`). The stress is approached down a ``ladder``
       (by default 100, 10 and 1 × the target): a packing this close to jamming (overlaps
       about 10⁻⁵ R̄ at 0.5 MPa) relaxes slowly from afar, fast from a packing at equilibrium
       under a larger stress.
    3. Floater elimination: every particle with fewer than d + 1 contacts (walls included)
       grows until it touches d + 1 neighbours, and step 2 is repeated at the target stress,
       until none is left (or ``max_expansions`` times; what floats then is kept and
       counted). No particle is removed.
    4. Parallel bonds are installed at every contact (gap at most ``bond_tolerance`` × the
       mean radius, MODEL.md §4), with no load; the point contacts keep their locked-in
       forces (the overlaps are kept).

    Args:
        size: the container [m], 2 or 3 components: 'box' [0, size]; 'disk' the circle of
            diameter size[0] = size[1] inscribed in the square (3D: the cylinder along z of
            height size[2]).
        rmin, rmax: the radius range [m] (uniform in radius).
        porosity: porosity of the expansion stage (default 0.16 in 2D, 0.37 in 3D).
        isotropic_stress: the stress [Pa] installed (MODEL.md §14.1: about 1 % of the
            expected UCS).
        seed: the packing seed.
        density: particle density [kg/m³].
        bond_tolerance: bonds join every pair whose gap is at most this × the mean radius.
        container: 'box' or 'disk'.
        floaters: 'expand' (PFC's floater elimination) or 'keep' (step 3 skipped).
        max_expansions: the most floater expansions.
        floater_steps: the most minimiser steps of one floater round (× √(n/2000) above
            2,000 particles: relaxation takes longer across a larger packing).
        ladder: the stresses of step 2 as multiples of ``isotropic_stress``, ending at 1.
        force_tol: equilibrium needs the mean out-of-balance force below this × the target
            contact force σ₀ (2R̄)^(d−1) t …
        stress_tol: … and the mean stress within this relative tolerance of the target.
        max_steps: the most minimiser steps of one relaxation.
        material: the :class:`~jaxdem.physics.materials.Material` of the contacts (default
            ``Material()``; only its contact stiffness is used: the genesis is frictionless).
        progress: print each stage.

    Returns:
        An :class:`~jaxdem.specimens.assembly.Assembly` whose ``info`` records the procedure
        and what it measured (:func:`jaxdem.specimens.fabric.packing_report`: porosity,
        coordination, floaters, fabric, overlaps; the stress reached on each wall; steps).
    """
    from jaxdem.specimens.fabric import packing_report
    from jaxdem.specimens.relax import relax

    dim = len(size)
    if porosity is None:
        porosity = 0.16 if dim == 2 else 0.37
    check_range("isotropic_stress [Pa]", isotropic_stress, 0.0, 1e9, low_open=True)
    check_range("bond_tolerance (× mean radius)", bond_tolerance, 0.0, 0.5)
    check_range("force_tol", force_tol, 0.0, 1.0, low_open=True)
    check_range("stress_tol", stress_tol, 0.0, 1.0, low_open=True)
    _check_container(container, size)
    if floaters not in ("expand", "keep"):
        raise ValueError(f"floaters must be 'expand' or 'keep', got {floaters!r}")
    if not ladder or ladder[-1] != 1.0 or any(v <= 0 for v in ladder):
        raise ValueError(f"ladder must be positive multiples of the stress ending at 1, got "
                         f"{ladder!r}")
    mat = material or Material()
    # 1: placement at reduced radii and expansion to the target porosity
    x, r = pack_box(tuple(size), rmin, rmax, porosity, seed, shrink=False,
                    container=container)
    box = np.asarray(size, float)
    wall_gaps = _box_gaps(box) if container == "box" else _disk_gaps(box)
    inside = np.all(wall_gaps(x, r) >= -1e-12 * rmax, axis=1)
    x, r = x[inside], r[inside]
    unit = 0.5 * (rmin + rmax)
    kpair = _pair_factor(mat, dim)

    def equilibrium(x, r_base, f, stress, tol, steps=max_steps):
        return relax(x, r_base, tuple(size), container, stress, kpair,
                     _wall_stiffness(mat, f * r_base, dim), factor=f, length_unit=unit,
                     max_steps=steps, force_tol=tol, stress_tol=stress_tol,
                     progress=progress)

    # 2: static equilibrium, the isotropic stress installed by radius scaling (the stages
    # before the last to 10 × force_tol: they only bring the packing close; a floater round
    # to √10 × force_tol, for at most ``floater_steps`` × √(n/2000): enough to tell the
    # floaters; the last equilibrium, to the full tolerance, is checked for floaters again)
    coarse, medium = min(10.0 * force_tol, 0.1), min(math.sqrt(10.0) * force_tol, 0.1)
    r_base, f, steps, stages = r, 1.0, 0, []
    for m in ladder:
        eq = equilibrium(x, r_base, f, m * isotropic_stress, coarse)
        x, f, steps = eq.position, eq.factor, steps + eq.steps
        stages.append(eq.converged)
    # 3: floater elimination by growth
    tol = bond_tolerance * float(np.mean(eq.radius))
    expansions, floating = 0, np.zeros(len(r), bool)
    first_floaters, final = None, False
    rounds = int(floater_steps * max(1.0, math.sqrt(len(r) / 2000.0)))
    while True:
        re = f * r_base
        # a round's packing is not fully relaxed: a contact open by less than twice the mean
        # overlap is counted there; the final equilibrium's count uses the bond tolerance
        detect = tol if final else max(tol, 2.0 * _mean_overlap(x, re))
        floating = _contact_count(x, re, wall_gaps, detect) < dim + 1
        if first_floaters is None:
            first_floaters = int(floating.sum())
        if progress:
            print(f"genesis: {int(floating.sum())} floaters after {expansions} expansions",
                  flush=True)
        if floaters == "keep" or not floating.any() or expansions >= max_expansions:
            if final:
                break
            # the last equilibrium to the full tolerance; floaters it makes are grown again
            eq = equilibrium(x, r_base, f, isotropic_stress, force_tol)
            x, f, steps, final = eq.position, eq.factor, steps + eq.steps, True
            stages.append(eq.converged)
            continue
        expansions += 1
        # grow to touch the (d + 1)-th neighbour, overlapping it by the mean overlap
        over = _mean_overlap(x, re)
        grow = _gap_to_touch(x, re, wall_gaps, floating, dim + 1, over)
        r_base = (re + grow) / f
        eq = equilibrium(x, r_base, f, isotropic_stress, medium, rounds)
        x, f, steps, final = eq.position, eq.factor, steps + eq.steps, False
    re = f * r_base
    # 4: bonds at every contact
    bonds = contact_pairs(x, re, tol)
    a = Assembly(x, re, bonds, density, {})
    region = "box" if container == "box" else "disk"
    report = packing_report(a, region=region, tolerance=tol)
    a.info.update(
        procedure="pfc: placement at reduced radii, expansion, frictionless static equilibrium "
                  "against fixed walls with the isotropic stress installed by radius scaling "
                  "(FIRE minimisation down a stress ladder), floaters grown to d + 1 contacts, "
                  "bonds at every contact",
        seed=seed, rmin_m=rmin, rmax_m=rmax, expansion_porosity=porosity,
        isotropic_stress_pa=isotropic_stress, isotropic_stress_reached_pa=eq.stress,
        wall_stress_pa=[float(v) for v in eq.wall_stress], bond_tolerance_rel=bond_tolerance,
        equilibrium_steps=steps, equilibrium_reached=bool(all(stages)),
        residual_force_max_rel=eq.max_force, radius_factor=f, floaters=floaters,
        floater_expansions=expansions, floaters_before=first_floaters,
        floaters_left=int(floating.sum()), floaters_removed=0, container=container,
        box_lo_m=[0.0] * dim, box_hi_m=[float(v) for v in box],
        contact_3d=mat.contact_3d if dim == 3 else "-",
        **{k: v for k, v in report.items()})
    return a


def _mean_overlap(x: np.ndarray, r: np.ndarray) -> float:
    """Mean overlap [m] of the touching pairs."""
    pairs = contact_pairs(x, r, 0.0)
    if not len(pairs):
        return 0.0
    d = np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1)
    return float(np.mean(np.maximum(r[pairs[:, 0]] + r[pairs[:, 1]] - d, 0.0)))
