"""Assemble a scene: particles + bonds + walls + micro-parameters → (Config, Params, State).

All checks on user input happen here, on the host, before anything is compiled or stepped.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
from scipy.spatial import cKDTree

from jaxdem.common.validation import check_finite, check_range
from jaxdem.engine.stability import spectral_time_step
from jaxdem.engine.state import FLOOR_SPEED, Config, Params, State, init_state
from jaxdem.engine.step import wall_capacity, with_wall_contacts
from jaxdem.physics import bonds as bondlaw
from jaxdem.physics import neighbors as nbl
from jaxdem.physics.contacts import MAX_OVERLAP
from jaxdem.physics.integrator import critical_time_step, density_scaling, node_stiffness
from jaxdem.physics.materials import (
    Material,
    Strength,
    bond_geometry,
    bond_normal_stiffness,
    contact_stiffness,
)
from jaxdem.physics.particles import Particles
from jaxdem.physics.walls import Wall, build_walls, wall_geometry

DEFAULT_RECORDS = ("step", "wall_load", "wall_position", "kinetic_energy", "bond_counts")


def contact_pairs(position: np.ndarray, radius: np.ndarray, tolerance: float = 0.0
                  ) -> np.ndarray:
    """Pairs (i < j) in contact or with a gap below ``tolerance`` [m]: [m, 2] int."""
    tree = cKDTree(position)
    cand = tree.query_pairs(2.0 * float(np.max(radius)) + tolerance, output_type="ndarray")
    if cand.size == 0:
        return np.zeros((0, 2), np.int64)
    d = np.linalg.norm(position[cand[:, 1]] - position[cand[:, 0]], axis=1)
    gap = d - radius[cand[:, 0]] - radius[cand[:, 1]]
    pairs = cand[gap <= tolerance]
    pairs = np.sort(pairs, axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


TIME_STEP_RULES = ("pfc", "spectral")


@dataclasses.dataclass(frozen=True)
class Scene:
    """A compiled-once scene: static ``config``, traced ``params``, initial ``state``, the
    critical time step ``dt_crit`` [s] and, when free contacts are searched, the jax-md
    neighbor functions. ``info`` keeps the micro-parameters for result attributes."""

    config: Config
    params: Params
    state: State
    dt_crit: float
    neighbor_fns: object = None
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def n_particles(self) -> int:
        return int(self.state.particles.radius.shape[0])

    @property
    def n_bonds(self) -> int:
        return int(self.params.bonds.i.shape[0])


def build_scene(particles: Particles, bond_pairs: np.ndarray, material: Material = Material(),
                beta: float = math.inf, normal_strength: Strength = Strength.gaussian(50e6, 5e6),
                shear_strength: Strength = Strength.gaussian(320e6, 32e6), seed: int = 0,
                walls: list[Wall] | tuple[Wall, ...] = (), dt: float | None = None,
                safety: float = 0.8, damping: float = 0.7, ramp_steps: int = 0,
                records: tuple[str, ...] = DEFAULT_RECORDS, record_every: int = 100,
                free_contacts: bool = True, skin: float | None = None,
                free_capacity: int | None = None, mass_scaling: bool = False,
                softening: bool | None = None, probes: np.ndarray | None = None,
                padded_bonds: int = 0, density_scale: float = 1.0,
                rebuild_at: float = 0.5, stiffness_factor: np.ndarray | None = None,
                restrain: tuple[tuple[int, ...], bool] = ((), False),
                unbreakable: np.ndarray | None = None, time_step: str = "pfc",
                padding: np.ndarray | None = None, wall_lists: bool = True,
                strength_zones: tuple[tuple[np.ndarray, Strength, Strength], ...] = ()
                ) -> Scene:
    """Build a scene.

    ``beta`` the softening coefficient (``inf``: PFC's brittle parallel bond); strengths are
    drawn per bond from ``normal_strength``/``shear_strength`` with ``seed``; ``dt`` [s] the
    time step (default ``safety`` × the critical step; a ``dt`` above the critical step is
    refused); ``mass_scaling`` scales inertial masses so ``dt`` is critical everywhere (for
    quasi-static runs); ``density_scale`` s ≥ 1 is density scaling relative to the scene's own
    critical step (quasi-static runs; 1, the default, scales nothing): inertial masses are
    raised, never lowered (:func:`jaxdem.physics.integrator.density_scaling`), so that every
    particle's critical step is at least s × the unscaled critical step, and the default
    ``dt`` (``safety`` × the critical step) grows s-fold; ``free_contacts`` searches unbonded
    contacts with a jax-md neighbor list (skin default 0.1 × mean radius; rebuilt once a
    particle has moved ``rebuild_at`` × skin, :class:`jaxdem.physics.neighbors.NeighborSpec`);
    ``softening`` forces the softening branch to be compiled
    (default: only when β is finite); ``probes`` [g, n, d] weights of the linear read-outs
    recorded as ``probe_disp``/``probe_force``; the last ``padded_bonds`` bonds are padding
    (batch members padded to one size): strengths are drawn for the others only, as
    without padding; ``stiffness_factor`` [n] (> 0, default all 1) multiplies the moduli
    E_c and Ē_c of each particle (a stiff inclusion or layer): a particle's point contact
    with its twin (and walls) is scaled by its own factor, a free pair's point contact is
    the mean of its two particles', and a bond's point contact and k̄_n are scaled by the
    mean of the two factors (so that a bond between particles of factor 1 is the bond of
    the homogeneous scene, in 3D too, where the series K_n of unequal radii is not the mean
    of the twins'); the critical time step follows. ``restrain`` (translation axes, spin about
    z) is the rigid-body motion removed after every step (a disk between frictionless walls,
    whose sideways drift and rolling no contact resists;
    :func:`jaxdem.physics.integrator.remove_rigid_motion`). ``unbreakable`` [m] bool marks
    bonds that never break (a rebar layer, the elastic zone under a load stripe): their
    strengths are set to 1e12 Pa after the draws, so the other bonds draw the same strengths.
    ``strength_zones`` ((mask [m] bool, normal law, shear law), ...) gives the masked bonds
    their own strength laws (a layer of another material, Section 5.6): after the draws of
    every bond from ``normal_strength``/``shear_strength``, zone k's bonds are drawn again
    from its laws with the seed ``(seed, k + 1)``, so the other bonds keep the strengths of
    the homogeneous scene; a later zone overrides an earlier one; padding and ``unbreakable``
    bonds are left as they are.
    ``time_step`` the critical-step rule: 'pfc' (PFC's per-particle estimate min √(m/Σk),
    :func:`jaxdem.physics.integrator.critical_time_step`) or 'spectral' (the central
    differences' own limit 2/ω_max of the scene's springs at its initial state,
    :func:`jaxdem.engine.stability.spectral_time_step`); ``dt_crit`` and the default ``dt``
    follow it, and a ``dt`` above it is refused. ``padding`` [n] bool marks batch-padding
    particles (ghosts held fixed, :func:`jaxdem.specimens.disks.pad`): they never move, so
    they are left out of PFC's estimate (their springs still count in their neighbours'
    sums) and a padded member's ``dt`` is that of its unpadded specimen; each must be held
    in every translation component and in rotation. ``wall_lists`` gives each wall of a scene
    with free contacts a candidate list, rebuilt with the free-contact list
    (:func:`jaxdem.engine.step.with_wall_contacts`), so that a step evaluates a wall on the
    particles near it only; False evaluates every wall on every particle, every step.

    Refused before any compute, besides parameters out of range: particles that overlap by
    more than ``contacts.MAX_OVERLAP`` of the smaller radius (a particle overlapping a wall
    by more than that of its radius), and a wall that would move more than that of the
    smallest radius in one step (at its velocity, or a servo's ``vmax``): particles cannot
    follow it. A run in which such an overlap develops stops with
    :class:`jaxdem.engine.loop.SimulationUnstable`.
    """
    if time_step not in TIME_STEP_RULES:
        raise ValueError(f"time_step must be one of {TIME_STEP_RULES}, got {time_step!r}")
    if mass_scaling and time_step != "pfc":
        raise ValueError("mass_scaling scales each mass to PFC's per-particle estimate; it "
                         "needs time_step='pfc'")
    inp = _checked_inputs(particles, bond_pairs, beta, damping, safety, record_every,
                          ramp_steps, density_scale, rebuild_at, mass_scaling, records, probes)
    spr = _bond_springs(inp, material, normal_strength, shear_strength, seed, padded_bonds,
                        stiffness_factor, unbreakable, strength_zones)
    wall_list = list(walls)
    kt, kr = _node_springs(inp, spr, wall_list)
    given_dt = dt
    limit = _limiting(particles, padding)
    mass, inertia, dt, dt_crit = _time_step(particles, kt * limit, kr * limit,
                                            None if time_step == "spectral" else dt, safety,
                                            mass_scaling, density_scale)
    wall_specs, wall_params, wall_state = _checked_walls(inp, wall_list, dt)
    softening = _softening(softening, beta)
    neighbor_spec, free, fns, keys = _free_contacts(inp, free_contacts, skin, free_capacity,
                                                    rebuild_at)
    config = Config(dim=inp.dim, softening=softening, neighbors=neighbor_spec,
                    walls=wall_specs, records=tuple(records), record_every=int(record_every),
                    edge_onset=softening and material.softening_onset == "edge",
                    bilateral_bonded=material.bonded_contact == "bilateral",
                    restrain_axes=tuple(int(a) for a in restrain[0]),
                    restrain_spin=bool(restrain[1]))
    params, state = _assembled(inp, spr, config, material, beta, dt, damping, ramp_steps, keys,
                               wall_params if wall_list else None,
                               wall_state if wall_list else None, particles, mass, inertia,
                               free)
    if wall_lists and wall_list and free is not None:
        state = _with_wall_lists(inp, config, params, state)
    if time_step == "spectral":
        dt, dt_crit = _spectral_step(config, params, state, given_dt, safety)
        _checked_walls(inp, wall_list, dt)
        params = params.set(dt=inp.f(dt))
    info = dict(dataclasses.asdict(material), beta=beta, seed=seed, dt=dt, dt_crit=dt_crit,
                time_step=time_step,
                damping=damping, normal_strength=dataclasses.asdict(normal_strength),
                shear_strength=dataclasses.asdict(shear_strength), mass_scaling=mass_scaling,
                density_scale=density_scale)
    return Scene(config=config, params=params, state=state, dt_crit=dt_crit,
                 neighbor_fns=fns, info=info)


# ---------------------------------------------------------------------------------------
# the steps of build_scene, in order


@dataclasses.dataclass(frozen=True)
class _Inputs:
    """The checked inputs of a scene: positions ``pos`` and radii ``rad`` (float64), the
    particles' ``dtype``, the sorted bond ``pairs`` [m, 2] with their ends ``i``, ``j``, and
    the ``probes`` (float64, or None)."""

    pos: np.ndarray
    rad: np.ndarray
    dtype: object
    pairs: np.ndarray
    probes: np.ndarray | None

    @property
    def n(self) -> int:
        return self.pos.shape[0]

    @property
    def dim(self) -> int:
        return self.pos.shape[1]

    @property
    def i(self) -> np.ndarray:
        return self.pairs[:, 0]

    @property
    def j(self) -> np.ndarray:
        return self.pairs[:, 1]

    def f(self, a) -> jnp.ndarray:
        """``a`` as a jax array of the particles' dtype."""
        return jnp.asarray(a, self.dtype)


@dataclasses.dataclass(frozen=True)
class _Springs:
    """Per bond: the drawn strengths ``sigma_c``, ``tau_c`` [Pa], the point-contact
    stiffnesses ``kn_c``, ``ks_c``, the bond geometry ``geo`` and the bond stiffnesses
    ``kn_bar``, ``ks_bar``; per particle: the point contact with its twin ``kself_n``,
    ``kself_s`` (stiffness factors applied)."""

    sigma_c: np.ndarray
    tau_c: np.ndarray
    kn_c: np.ndarray
    ks_c: np.ndarray
    geo: object
    kn_bar: np.ndarray
    ks_bar: np.ndarray
    kself_n: np.ndarray
    kself_s: np.ndarray


def _checked_inputs(p: Particles, bond_pairs: np.ndarray, beta: float, damping: float,
                    safety: float, record_every: int, ramp_steps: int, density_scale: float,
                    rebuild_at: float, mass_scaling: bool, records: tuple[str, ...],
                    probes: np.ndarray | None) -> _Inputs:
    """Positions and radii, the knobs in their ranges, the probes and the bond pairs
    checked; the pairs sorted (i < j)."""
    dtype = p.ref.dtype
    pos = np.asarray(p.ref, np.float64) + np.asarray(p.disp, np.float64)
    rad = np.asarray(p.radius, np.float64)
    n, dim = pos.shape
    check_finite("position", pos)
    if np.any(rad <= 0):
        raise ValueError(f"radius must be > 0 m; smallest is {rad.min()!r}")
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    check_range("damping", damping, 0.0, 1.0, high_open=True)
    check_range("safety", safety, 0.0, 1.0, low_open=True)
    check_range("record_every", record_every, 1, math.inf)
    check_range("ramp_steps", ramp_steps, 0, math.inf)
    check_range("density_scale", density_scale, 1.0, 1e4)
    check_range("rebuild_at", rebuild_at, 0.0, 1.0, low_open=True)
    if mass_scaling and density_scale != 1.0:
        raise ValueError("mass_scaling and density_scale both scale the masses; give one")
    if {"probe_disp", "probe_force"} & set(records):
        if probes is None:
            raise ValueError("records 'probe_disp'/'probe_force' need probes [g, n, d]")
    if probes is not None:
        probes = np.asarray(probes, np.float64)
        if probes.ndim != 3 or probes.shape[1:] != (n, dim):
            raise ValueError(f"probes must have shape [g, {n}, {dim}], got {probes.shape}")
        check_finite("probes", probes)
    pairs = np.asarray(bond_pairs, np.int64).reshape(-1, 2)
    if pairs.size and (pairs.min() < 0 or pairs.max() >= n or np.any(pairs[:, 0] == pairs[:, 1])):
        raise ValueError("bond_pairs must index distinct particles in [0, n)")
    pairs = np.sort(pairs, axis=1)
    return _Inputs(pos=pos, rad=rad, dtype=dtype, pairs=pairs, probes=probes)


def _bond_springs(inp: _Inputs, material: Material, normal_strength: Strength,
                  shear_strength: Strength, seed: int, padded_bonds: int,
                  stiffness_factor: np.ndarray | None,
                  unbreakable: np.ndarray | None = None,
                  zones: tuple[tuple[np.ndarray, Strength, Strength], ...] = ()) -> _Springs:
    """The bond strengths drawn (for the bonds that are not padding; each zone's bonds again
    from the zone's laws; 1e12 Pa for the ``unbreakable`` ones), the bond and contact
    stiffnesses, scaled by ``stiffness_factor``."""
    n, dim, rad, i, j = inp.n, inp.dim, inp.rad, inp.i, inp.j
    ri, rj = rad[i], rad[j]
    m = len(inp.pairs)
    check_range("padded_bonds", padded_bonds, 0, m)
    rng = np.random.default_rng(seed)
    real = m - padded_bonds
    sigma_c = np.append(normal_strength.sample(rng, real), np.full(padded_bonds, 1e12))
    tau_c = np.append(shear_strength.sample(rng, real), np.full(padded_bonds, 1e12))
    for k, (mask, normal, shear) in enumerate(zones):
        mask = np.asarray(mask, bool)
        if mask.shape != (m,):
            raise ValueError(f"strength_zones[{k}]: the mask must be a bool mask of the {m} "
                             f"bonds, got shape {mask.shape}")
        pick = np.flatnonzero(mask[:real])
        zone_rng = np.random.default_rng((seed, k + 1))
        sigma_c[pick] = normal.sample(zone_rng, pick.size)
        tau_c[pick] = shear.sample(zone_rng, pick.size)
    if unbreakable is not None:
        keep = np.asarray(unbreakable, bool)
        if keep.shape != (m,):
            raise ValueError(f"unbreakable must be a bool mask of the {m} bonds, got shape "
                             f"{keep.shape}")
        sigma_c = np.where(keep, 1e12, sigma_c)
        tau_c = np.where(keep, 1e12, tau_c)
    kn_c, ks_c = contact_stiffness(material, ri, rj, dim)
    geo = bond_geometry(material, ri, rj, dim)
    kn_bar = bond_normal_stiffness(material, ri, rj)
    ks_bar = kn_bar / material.bond_stiffness_ratio
    kself_n, kself_s = contact_stiffness(material, rad, rad, dim)
    if stiffness_factor is not None:
        fac = np.broadcast_to(np.asarray(stiffness_factor, np.float64), (n,))
        check_finite("stiffness_factor", fac)
        if np.any(fac <= 0):
            raise ValueError(f"stiffness_factor must be > 0; particle {int(np.argmin(fac))} "
                             f"has {fac.min()!r}")
        kself_n, kself_s = kself_n * fac, kself_s * fac
        pair = 0.5 * (fac[i] + fac[j])  # a factor of 1 leaves a bond as it is
        kn_c, ks_c = kn_c * pair, ks_c * pair
        kn_bar = kn_bar * pair
        ks_bar = kn_bar / material.bond_stiffness_ratio
    return _Springs(sigma_c=sigma_c, tau_c=tau_c, kn_c=kn_c, ks_c=ks_c, geo=geo,
                    kn_bar=kn_bar, ks_bar=ks_bar, kself_n=kself_n, kself_s=kself_s)


def _node_springs(inp: _Inputs, spr: _Springs, wall_list: list[Wall]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Per particle the translational and rotational spring sums (kt, kr) of every spring
    acting now, for the critical time step: bonds, touching free pairs (refused when they
    overlap by more than ``MAX_OVERLAP``) and the stiffest wall."""
    n, pos, rad, pairs, i, j = inp.n, inp.pos, inp.rad, inp.pairs, inp.i, inp.j
    ri, rj = rad[i], rad[j]
    kn_c, ks_c, geo, kn_bar, ks_bar = spr.kn_c, spr.ks_c, spr.geo, spr.kn_bar, spr.ks_bar
    kself_n, kself_s = spr.kself_n, spr.kself_s
    kt_b = np.maximum(kn_c + kn_bar * geo.area, ks_c + ks_bar * geo.area)
    # rotational: bending/twist springs plus the shear springs acting at lever arm R
    kr_bi = kn_bar * geo.inertia + ks_bar * geo.polar + (ks_c + ks_bar * geo.area) * ri**2
    kr_bj = kn_bar * geo.inertia + ks_bar * geo.polar + (ks_c + ks_bar * geo.area) * rj**2
    kt, kr = node_stiffness(n, i, j, kt_b, kr_bi, kr_bj)
    touching = contact_pairs(pos, rad, 0.0)
    if len(touching):
        ti, tj = touching[:, 0], touching[:, 1]
        over = rad[ti] + rad[tj] - np.linalg.norm(pos[tj] - pos[ti], axis=1)
        depth = over / np.minimum(rad[ti], rad[tj])
        k = int(np.argmax(depth))
        if depth[k] > MAX_OVERLAP:
            raise ValueError(f"particles {ti[k]} and {tj[k]} overlap by {over[k]!r} m, "
                             f"{depth[k]:.3g} of the smaller radius; at most {MAX_OVERLAP} is "
                             "allowed (beyond it the linear contact law does not hold and the "
                             "contact normal is ill-defined)")
        keys = set(map(tuple, pairs.tolist()))
        free_now = np.array([t not in keys for t in map(tuple, touching.tolist())], bool)
        fi, fj = touching[free_now, 0], touching[free_now, 1]
        kf = 0.5 * (kself_n[fi] + kself_n[fj])
        kfs = 0.5 * (kself_s[fi] + kself_s[fj])
        a, b = node_stiffness(n, fi, fj, np.maximum(kf, kfs), kfs * rad[fi] ** 2,
                              kfs * rad[fj] ** 2)
        kt, kr = kt + a, kr + b
    if wall_list:
        kmax = max(w.kn_factor for w in wall_list)
        kt = kt + kmax * kself_n
    return kt, kr


def _limiting(p: Particles, padding: np.ndarray | None) -> np.ndarray:
    """[n] 1.0 for the particles that limit the time step, 0.0 for the ``padding`` ones
    (refused unless each is held in every translation component and in rotation)."""
    n = int(p.radius.shape[0])
    if padding is None:
        return np.ones(n)
    mask = np.asarray(padding, bool)
    if mask.shape != (n,):
        raise ValueError(f"padding must be a bool mask of the {n} particles, got shape "
                         f"{mask.shape}")
    held = np.all(np.asarray(p.fixed, bool), axis=1) & np.asarray(p.fixed_rot, bool)
    loose = np.flatnonzero(mask & ~held)
    if loose.size:
        raise ValueError(f"padding: particle {int(loose[0])} is not held fixed (every "
                         "translation component and the rotation prescribed); only fixed "
                         "ghosts may be left out of the time step")
    return np.where(mask, 0.0, 1.0)


def _spectral_step(config: Config, params: Params, state: State, dt: float | None,
                   safety: float) -> tuple[float, float]:
    """``(dt, dt_crit)`` of the spectral rule: ``dt_crit`` = 2/ω_max of the assembled scene,
    ``dt`` the given one (refused above it) or ``safety`` × it."""
    dt_crit = spectral_time_step(config, params, state)
    if dt is None:
        if not np.isfinite(dt_crit):
            raise ValueError("dt must be given for a scene without any spring")
        return safety * dt_crit, dt_crit
    if float(dt) > dt_crit:
        raise ValueError(f"dt = {dt!r} s is above the spectral critical time step "
                         f"{dt_crit!r} s (2/ω_max, engine.stability.spectral_time_step); "
                         f"allowed (0, {dt_crit!r}]")
    check_range("dt", dt, 0.0, dt_crit, low_open=True)
    return float(dt), dt_crit


def _time_step(p: Particles, kt: np.ndarray, kr: np.ndarray, dt: float | None, safety: float,
               mass_scaling: bool, density_scale: float
               ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """The inertial masses (mass or density scaled), the time step ``dt`` (default ``safety``
    × critical; refused above it) and the critical step: ``(mass, inertia, dt, dt_crit)``."""
    mass = np.asarray(p.mass, np.float64)
    inertia = np.asarray(p.inertia, np.float64)
    if mass_scaling:
        if dt is None:
            raise ValueError("mass_scaling needs an explicit dt [s]")
        mass, inertia = density_scaling(mass, inertia, kt, kr, dt)
    if density_scale != 1.0:
        dt0 = critical_time_step(mass, inertia, kt, kr)
        if not np.isfinite(dt0):
            raise ValueError("density_scale needs a scene with springs")
        mass, inertia = density_scaling(mass, inertia, kt, kr, density_scale * dt0)
    dt_crit = critical_time_step(mass, inertia, kt, kr)
    if not np.isfinite(dt_crit):
        dt_crit = math.inf
    if dt is None:
        if not np.isfinite(dt_crit):
            raise ValueError("dt must be given for a scene without any spring")
        dt = safety * dt_crit
    if float(dt) > dt_crit:
        raise ValueError(f"dt = {dt!r} s is above the critical time step {dt_crit!r} s "
                         "(PFC's estimate min √(m/Σk), integrator.critical_time_step); "
                         f"allowed (0, {dt_crit!r}]")
    check_range("dt", dt, 0.0, dt_crit, low_open=True)
    return mass, inertia, dt, dt_crit


def _checked_walls(inp: _Inputs, wall_list: list[Wall], dt: float) -> tuple:
    """The walls built (:func:`jaxdem.physics.walls.build_walls`: specs, params, state),
    refusing one that moves more than ``MAX_OVERLAP`` of the smallest radius a step or that
    a particle overlaps by more than that of its radius."""
    n, dim, pos, rad = inp.n, inp.dim, inp.pos, inp.rad
    wall_specs, wall_params, wall_state = build_walls(wall_list, n, dim, inp.dtype)
    xc = tuple(jnp.asarray(pos[:, c]) for c in range(dim))
    for k, w in enumerate(wall_list):
        speed = float(w.vmax) if w.servo else float(np.linalg.norm(w.velocity or 0.0))
        if speed * dt > MAX_OVERLAP * rad.min():
            raise ValueError(f"wall {k} would move {speed * dt!r} m in a step of {dt!r} s at "
                             f"{speed!r} m/s (its {'vmax' if w.servo else 'velocity'}), more "
                             f"than {MAX_OVERLAP} of the smallest radius {rad.min()!r} m: the "
                             "particles cannot follow it; lower the wall speed or dt")
        g = np.asarray(wall_geometry(wall_specs[k], k, wall_params, wall_state, xc,
                                     jnp.asarray(rad))[0])
        q = int(np.argmin(g / rad))
        if g[q] < -MAX_OVERLAP * rad[q]:
            raise ValueError(f"particle {q} overlaps wall {k} by {-g[q]!r} m, more than "
                             f"{MAX_OVERLAP} of its radius {rad[q]!r} m")
    return wall_specs, wall_params, wall_state


def _with_wall_lists(inp: _Inputs, config: Config, params: Params, state: State) -> State:
    """The state with the walls' candidate lists, sized by the particles near each wall now
    (:func:`jaxdem.engine.step.wall_capacity`; a first build with room for every particle
    counts them)."""
    counted = with_wall_contacts(config, params, state, inp.n)
    return with_wall_contacts(config, params, state,
                              wall_capacity(counted.walls.near.count, inp.n))


def _softening(softening: bool | None, beta: float) -> bool:
    """Whether the softening branch is compiled (default: when β is finite)."""
    if softening is None:
        softening = not math.isinf(beta)
    if not softening and not math.isinf(beta):
        raise ValueError("softening=False is only allowed with beta = inf")
    return bool(softening)


def neighbor_box(position: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box of the neighbor grid a scene builds for its free contacts: from 4 r_max below
    the particles' lowest centre, 1.5 times their extent plus 8 r_max long on each axis (room
    for the specimen to deform, and for a test to park particles in: the scratch test's
    debris graveyard). Every particle must stay inside it.

    Args:
        position: [n, d] particle centres [m].
        radius: [n] radii [m].

    Returns:
        (origin [d], size [d]) [m].
    """
    pos = np.asarray(position, float)
    rmax = float(np.max(radius))
    return pos.min(0) - 4 * rmax, (pos.max(0) - pos.min(0)) * 1.5 + 8 * rmax


def _free_contacts(inp: _Inputs, free_contacts: bool, skin: float | None,
                   free_capacity: int | None, rebuild_at: float) -> tuple:
    """The bond keys and, with ``free_contacts``, the neighbor spec, the jax-md neighbor
    functions and the free-contact list allocated (enlarged once when the default capacity
    is short): ``(spec, free, fns, keys)``, None for the first three without."""
    n, pos, rad, f = inp.n, inp.pos, inp.rad, inp.f
    neighbor_spec = None
    free = None
    fns = None
    keys = nbl.bond_keys(inp.i, inp.j, n)
    if free_contacts:
        skin = 0.1 * float(rad.mean()) if skin is None else skin
        check_range("skin", skin, 0.0, math.inf, low_open=True)
        lo, size = neighbor_box(pos, rad)
        cap = max(64, n // 10) if free_capacity is None else free_capacity
        neighbor_spec = nbl.NeighborSpec(skin=float(skin), cutoff=2.0 * float(rad.max()),
                                         origin=tuple(lo.tolist()),
                                         box=tuple(size.tolist()), capacity=int(cap),
                                         rebuild_at=float(rebuild_at))
        fns = nbl.neighbor_fns(neighbor_spec)
        free = nbl.allocate(neighbor_spec, fns, f(pos), f(rad), jnp.asarray(keys))
        need = int(free.count)
        if need > cap and free_capacity is None:
            neighbor_spec = dataclasses.replace(neighbor_spec, capacity=int(need * 2) + 16)
            free = nbl.allocate(neighbor_spec, fns, f(pos), f(rad), jnp.asarray(keys))
    return neighbor_spec, free, fns, keys


def _assembled(inp: _Inputs, spr: _Springs, config: Config, material: Material, beta: float,
               dt: float, damping: float, ramp_steps: int, keys: np.ndarray, wall_params,
               wall_state, particles: Particles, mass: np.ndarray, inertia: np.ndarray, free
               ) -> tuple[Params, State]:
    """The traced parameters and the initial state, in the particles' dtype."""
    f, pos, i, j, geo = inp.f, inp.pos, inp.i, inp.j, spr.geo
    kn_bar, ks_bar = spr.kn_bar, spr.ks_bar
    bp = bondlaw.BondParams(
        i=jnp.asarray(i, jnp.int32), j=jnp.asarray(j, jnp.int32), kn_c=f(spr.kn_c),
        ks_c=f(spr.ks_c), kn_a=f(kn_bar * geo.area), ks_a=f(ks_bar * geo.area),
        kn_i=f(kn_bar * geo.inertia), ks_j=f(ks_bar * geo.polar), area=f(geo.area),
        rbar=f(geo.rbar), d1=f(spr.sigma_c / kn_bar), tau_c=f(spr.tau_c),
    )
    inv_beta = 0.0 if math.isinf(beta) else 1.0 / beta
    params = Params(
        dt=f(dt), damping=f(damping), inv_beta=f(inv_beta), unload_alpha=f(material.unload_alpha),
        friction=f(material.friction), moment_factor=f(material.moment_factor),
        ramp_steps=f(ramp_steps), bonds=bp, kn_self=f(spr.kself_n), ks_self=f(spr.kself_s),
        bond_ref=f((pos[j] - pos[i]).T), bond_keys=jnp.asarray(keys), walls=wall_params,
        probes=None if inp.probes is None else f(inp.probes),
    )
    p = particles.set(mass=f(mass), inertia=f(inertia))
    state = init_state(p, bondlaw.init_bond_state(len(inp.pairs), config.dim, inp.dtype,
                                                  config.edge_onset), free,
                       wall_state, ledger=config.ledger)
    if config.ledger:
        params = params.set(energy_allowance=f(energy_allowance(config, params, state)))
    return params, state


def energy_allowance(config: Config, params: Params, state: State) -> float:
    """The initial kinetic and strain energy of ``state`` plus the floor (the whole inertial
    mass at ``FLOOR_SPEED``) [J]: what the energy cause of a ledger scene allows beyond the
    loading's work (:data:`jaxdem.engine.state.ENERGY_FACTOR`)."""
    kinetic, strain = _initial_energies(config, params, state)
    floor = 0.5 * float(np.sum(np.asarray(state.particles.mass))) * FLOOR_SPEED**2
    return float(kinetic) + float(strain) + floor


@functools.partial(jax.jit, static_argnums=0)
def _initial_energies(config: Config, params: Params, state: State):
    """The kinetic and strain energies of ``state`` [J] as one compiled program (evaluated op
    by op they were hundreds of small compilations, docs/engine_notes.md)."""
    from jaxdem.engine.records import kinetic_energy, strain_energy

    return kinetic_energy(params, state), strain_energy(config, params, state)
