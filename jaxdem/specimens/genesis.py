"""Material genesis: dense random packings of disks/spheres and bond installation.

:func:`make_assembly` is the procedure PFC users know (Potyondy & Cundall 2004, the thesis'
"[98]"; MODEL.md §14.1): particles placed without overlap at reduced radii in a box, radii
expanded to the target porosity (overlaps relaxed geometrically by :func:`pack_box`), cycled
to equilibrium with the engine against fixed frictionless walls while a small isotropic stress
is installed by scaling the radii, floaters (particles with fewer than d + 1 contacts) removed
(or grown until they touch d + 1 neighbours), and parallel bonds installed at every contact
and within a small gap tolerance.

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
from jaxdem.engine.loop import run
from jaxdem.engine.scene import build_scene, contact_pairs
from jaxdem.physics.integrator import critical_time_step
from jaxdem.physics.materials import Material, contact_stiffness
from jaxdem.physics.particles import disk_mass, make_particles
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import Assembly
from jaxdem.specimens.assembly import porosity as measured_porosity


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
    pairs = contact_pairs(x, r, tol)
    count = np.bincount(pairs.reshape(-1), minlength=len(r)) if len(pairs) else \
        np.zeros(len(r), int)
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


def make_assembly(size: tuple[float, ...], rmin: float = 0.8e-3, rmax: float = 1.66e-3,
                  porosity: float | None = None, isotropic_stress: float = 0.5e6,
                  seed: int = 0, density: float = 2630.0, bond_tolerance: float = 1e-6,
                  round_steps: int = 3000, max_rounds: int = 40, tolerance: float = 0.05,
                  floaters: str = "remove", max_expansions: int = 3,
                  kinetic_ratio: float | None = None, material=None, progress: bool = False,
                  container: str = "box"):
    """A bonded assembly in the box [0, size] made the PFC way (module docstring; MODEL.md
    §14.1, A15).

    The packing is cycled ``round_steps`` at a time; after each round the mean wall stress is
    compared with the target and all radii are scaled by a common factor, found by bracketing
    the target (the stress is about linear in the factor once the packing carries load),
    until it is within ``tolerance`` of the target with the kinetic energy below
    ``kinetic_ratio`` × the strain energy (or ``max_rounds`` rounds). Floaters (fewer than
    d + 1 contacts, walls included) are then removed and bonds installed. Deterministic for a
    given ``seed``. Floaters are removed by default, not grown as PFC's floater elimination
    grows them, because the growth did not bring a large box to equilibrium within
    ``max_rounds`` (docs/design_notes.md).

    Args:
        size: the box [m], 2 or 3 components; with ``container='disk'`` size[0] = size[1] is
            the disk's diameter.
        rmin, rmax: the radius range [m] (uniform in radius).
        porosity: porosity of the expansion stage (default 0.16 in 2D, 0.37 in 3D: just
            denser than the packings jam at, so that the isotropic stress is approached from
            above).
        isotropic_stress: the stress [Pa] installed on the fixed, frictionless walls (MODEL.md
            §14.1: about 1 % of the expected UCS).
        seed: the packing seed.
        density: particle density [kg/m³].
        bond_tolerance: bonds join every pair whose gap is at most this × the mean radius
            (MODEL.md §4).
        round_steps: steps of one equilibrium round.
        max_rounds: the most rounds.
        tolerance: relative tolerance on the isotropic stress.
        floaters: 'remove' (default) removes the floaters; 'expand' instead grows each
            floater until it touches d + 1 neighbours and cycles again (PFC's floater
            elimination, up to ``max_expansions`` times), then removes what floats after that.
        max_expansions: the most floater expansions.
        kinetic_ratio: equilibrium needs the kinetic energy below this × the strain energy
            (default ``tolerance``).
        material: the :class:`~jaxdem.physics.materials.Material` of the contacts (default
            ``Material()``; friction 0 and ``density`` are imposed).
        progress: print each round's stress.
        container: 'box' (walls on the faces of [0, size]) or 'disk': a circular wall of
            diameter size[0] inscribed in the box (3D: a cylinder along z between the box's z
            faces), as PFC makes Brazilian disks: the particles pack against the wall, so the
            disk's rim is smooth (a disk carved from a box has a rim as rough as a particle,
            and rocks on flat walls).

    Returns:
        An :class:`~jaxdem.specimens.assembly.Assembly` whose ``info`` records the procedure
        and what it measured (porosity, coordination, steps, floaters removed).
    """
    import dataclasses as dc
    import functools

    import jax.numpy as jnp


    dim = len(size)
    if porosity is None:
        porosity = 0.16 if dim == 2 else 0.37
    check_range("isotropic_stress [Pa]", isotropic_stress, 0.0, 1e9, low_open=True)
    check_range("bond_tolerance (× mean radius)", bond_tolerance, 0.0, 0.5)
    check_range("tolerance", tolerance, 0.0, 1.0, low_open=True, high_open=True)
    _check_container(container, size)
    if floaters not in ("expand", "remove"):
        raise ValueError(f"floaters must be 'expand' or 'remove', got {floaters!r}")
    mat = dc.replace(material or Material(), friction=0.0, density=density)
    # 1–2: placement at reduced radii and expansion to the target porosity (overlaps relaxed
    # geometrically, the last overlaps kept)
    x, r = pack_box(tuple(size), rmin, rmax, porosity, seed, shrink=False)
    box = np.asarray(size, float)
    wall_gaps = _box_gaps(box) if container == "box" else _disk_gaps(box)
    if container == "disk":  # the particles inside the circle
        inside = wall_gaps(x, r)[:, 0] >= 0.0
        x, r = x[inside], r[inside]
    rmean = float(r.mean())
    p = make_particles(x, r, density=density)
    kn = float(np.max(contact_stiffness(mat, r, r, dim)[0]))
    contact_overlap = isotropic_stress * (2.0 * rmean) ** (dim - 1) / kn
    # the step is set for the coordination a dense packing reaches (6 in 2D, 12 in 3D): the
    # critical step of particles each held by that many of the stiffest contacts
    mass = np.asarray(p.mass)
    k_dense = np.full(mass.shape, (6.0 if dim == 2 else 12.0) * kn)
    dt = 0.8 * critical_time_step(mass, np.asarray(p.inertia), k_dense, np.zeros(mass.shape))
    walls = []
    faces = []
    if container == "box":
        for ax in range(dim):
            face = float(np.prod(np.delete(box, ax)))  # 2D: length × t (t = 1 m)
            for side in (0, 1):
                point, normal = np.zeros(dim), np.zeros(dim)
                point[ax] = side * box[ax]
                normal[ax] = 1.0 - 2.0 * side
                walls.append(Wall.plane(tuple(point), tuple(normal)))
                faces.append(face)
    else:
        centre = 0.5 * box
        thick = box[2] if dim == 3 else 1.0
        walls.append(Wall.cylinder(tuple(centre), 0.5 * box[0], inside=True,
                                   axis=(0.0, 0.0, 1.0) if dim == 3 else None))
        faces.append(math.pi * box[0] * thick)
        if dim == 3:
            for side in (0, 1):
                walls.append(Wall.plane((centre[0], centre[1], side * box[2]),
                                        (0.0, 0.0, 1.0 - 2.0 * side)))
                faces.append(math.pi * box[0] ** 2 / 4.0)
    faces = np.asarray(faces)
    # 3: cycled to equilibrium against fixed frictionless walls; the isotropic stress is
    # installed as PFC does it, by scaling all radii (the stress is linear in the overlaps)
    sc = build_scene(p, np.zeros((0, 2)), material=mat, walls=walls, dt=dt, damping=0.7,
                     records=("wall_load", "kinetic_energy", "strain_energy"),
                     record_every=200, free_capacity=4 * len(r) * dim)
    st = sc.state
    steps = 0
    reached = False
    stress = math.nan
    expansions = 0
    tol = bond_tolerance * rmean

    def set_radii(sc, st, re):
        mass, inertia = disk_mass(re, density, dim)
        f = functools.partial(jnp.asarray, dtype=st.particles.radius.dtype)
        st = st.set(particles=st.particles.set(radius=f(re), mass=f(mass), inertia=f(inertia)),
                    step=jnp.zeros_like(st.step))
        if dim == 3:
            kn_s, ks_s = contact_stiffness(mat, re, re, dim)
            sc = dc.replace(sc, params=sc.params.set(kn_self=f(kn_s), ks_self=f(ks_s)))
        return sc, st

    # the radii are r_base × f; f is found by bracketing the target stress: shrinking by the
    # mean overlap from above, growing in doubling steps from below, then regula falsi
    # (the stress is about linear in f once the packing carries load; bisection while the
    # lower bracket is loose)
    r_base = np.asarray(st.particles.radius, np.float64)
    f, lo, hi, grow = 1.0, None, None, contact_overlap / rmean
    for _ in range(max_rounds):
        res = run(sc, round_steps, state=st, chunk_records=10, progress=progress)
        sc, st = res.scene, res.state
        steps += res.steps
        load = res.records["wall_load"][-1]
        stress = float(np.mean(load / faces))
        if progress:
            print(f"genesis round: stress {stress:.4g} Pa, expansions {expansions}", flush=True)
        ke, se = res.records["kinetic_energy"][-1], res.records["strain_energy"][-1]
        xe = np.asarray(st.particles.ref + st.particles.disp, np.float64)
        re = np.asarray(st.particles.radius, np.float64)
        if abs(stress - isotropic_stress) < tolerance * isotropic_stress \
                and ke < (tolerance if kinetic_ratio is None else kinetic_ratio) * se:
            floating = _contact_count(xe, re, wall_gaps, tol) < dim + 1
            if floaters == "expand" and floating.any() and expansions < max_expansions:
                # PFC's floater elimination: a floater grows until it touches d + 1
                # neighbours, then the packing is cycled to equilibrium again
                expansions += 1
                r_base = re + _gap_to_touch(xe, re, wall_gaps, floating, dim + 1, tol)
                f, lo, hi, grow = 1.0, None, None, contact_overlap / rmean
                sc, st = set_radii(sc, st, r_base)
                continue
            reached = True
            break
        if stress > isotropic_stress:
            hi = (f, stress)
        else:
            lo = (f, stress)
        if hi is not None and lo is not None and hi[0] - lo[0] < 1e-6:
            # the stress once measured at the upper end was a transient (the packing is
            # loose right below it): drop that bracket and grow again
            hi, grow = None, contact_overlap / rmean
        if hi is not None and lo is not None:
            width = hi[0] - lo[0]
            if lo[1] < 0.2 * isotropic_stress:
                # a loose packing's stress says nothing about the distance to jamming: bisect
                f = lo[0] + 0.5 * width
            else:
                f_new = lo[0] + (isotropic_stress - lo[1]) / (hi[1] - lo[1]) * width
                f = float(np.clip(f_new, lo[0] + 0.05 * width, hi[0] - 0.05 * width))
        elif hi is not None:
            pairs = contact_pairs(xe, re, 0.0)
            over = re[pairs[:, 0]] + re[pairs[:, 1]] - np.linalg.norm(
                xe[pairs[:, 1]] - xe[pairs[:, 0]], axis=1) if len(pairs) else np.zeros(1)
            f *= 1.0 - 0.5 * float(np.mean(over)) * (1.0 - isotropic_stress / stress) / rmean
        else:
            f += grow
            grow *= 2.0
        sc, st = set_radii(sc, st, r_base * f)
    xe = np.asarray(st.particles.ref + st.particles.disp, np.float64)
    re = np.asarray(st.particles.radius, np.float64)
    # 4: floaters left (fewer than d + 1 contacts, walls included) removed, repeatedly
    keep = np.ones(len(re), bool)
    n_floaters = 0
    while True:
        idx = np.nonzero(keep)[0]
        float_now = _contact_count(xe[idx], re[idx], wall_gaps, tol) < dim + 1
        if not float_now.any():
            break
        n_floaters += int(float_now.sum())
        keep[idx[float_now]] = False
        if keep.sum() < 0.5 * len(keep):
            raise RuntimeError(f"genesis failed: {n_floaters} of {len(keep)} particles float "
                               f"(stress reached {stress:.3g} Pa of {isotropic_stress:.3g}); "
                               "raise max_rounds or lower the porosity")
    idx = np.nonzero(keep)[0]
    # 5: bonds at every contact and within the gap tolerance
    bonds = contact_pairs(xe[idx], re[idx], tol)
    info = dict(procedure="pfc: placement, expansion, equilibrium against frictionless walls "
                          "with the isotropic stress installed by radius scaling, floater "
                          "removal, bonds", seed=seed, rmin_m=rmin, rmax_m=rmax,
                expansion_porosity=porosity, isotropic_stress_pa=isotropic_stress,
                isotropic_stress_reached_pa=stress, bond_tolerance_rel=bond_tolerance,
                equilibrium_steps=steps, equilibrium_reached=reached,
                floaters=floaters, floater_expansions=expansions,
                floaters_removed=n_floaters)
    a = Assembly(xe[idx], re[idx], bonds, density, info)
    info["container"] = container
    info["box_lo_m"] = [0.0] * dim
    info["box_hi_m"] = [float(v) for v in box]
    info["porosity"] = measured_porosity(a, region=container)
    info["coordination"] = a.coordination()
    return a
