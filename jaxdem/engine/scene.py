"""Assemble a scene: particles + bonds + walls + micro-parameters → (Config, Params, State).

All checks on user input happen here, on the host, before anything is compiled or stepped.
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
from scipy.spatial import cKDTree

from jaxdem.common.validation import check_finite, check_range
from jaxdem.engine.state import Config, Params, State, init_state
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
                rebuild_at: float = 0.5, stiffness_factor: np.ndarray | None = None) -> Scene:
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
    with its twin (and walls) is scaled by its own factor, a pair's point contact is the
    mean of its two particles' (as free contacts are), and a bond's k̄_n by the mean of the
    two factors; the critical time step follows.

    Refused before any compute, besides parameters out of range: particles that overlap by
    more than ``contacts.MAX_OVERLAP`` of the smaller radius (a particle overlapping a wall
    by more than that of its radius), and a wall that would move more than that of the
    smallest radius in one step (at its velocity, or a servo's ``vmax``): particles cannot
    follow it. A run in which such an overlap develops stops with
    :class:`jaxdem.engine.loop.SimulationUnstable`.
    """
    p = particles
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
    i, j = pairs[:, 0], pairs[:, 1]
    ri, rj = rad[i], rad[j]
    m = len(pairs)

    check_range("padded_bonds", padded_bonds, 0, m)
    rng = np.random.default_rng(seed)
    real = m - padded_bonds
    sigma_c = np.append(normal_strength.sample(rng, real), np.full(padded_bonds, 1e12))
    tau_c = np.append(shear_strength.sample(rng, real), np.full(padded_bonds, 1e12))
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
        kn_c, ks_c = 0.5 * (kself_n[i] + kself_n[j]), 0.5 * (kself_s[i] + kself_s[j])
        kn_bar = kn_bar * 0.5 * (fac[i] + fac[j])
        ks_bar = kn_bar / material.bond_stiffness_ratio

    # critical time step from every spring acting now (bonds, touching pairs, walls)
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
    wall_list = list(walls)
    if wall_list:
        kmax = max(w.kn_factor for w in wall_list)
        kt = kt + kmax * kself_n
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

    wall_specs, wall_params, wall_state = build_walls(wall_list, n, dim, dtype)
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
    if softening is None:
        softening = not math.isinf(beta)
    if not softening and not math.isinf(beta):
        raise ValueError("softening=False is only allowed with beta = inf")

    f = lambda a: jnp.asarray(a, dtype)  # noqa: E731
    bp = bondlaw.BondParams(
        i=jnp.asarray(i, jnp.int32), j=jnp.asarray(j, jnp.int32), kn_c=f(kn_c), ks_c=f(ks_c),
        kn_a=f(kn_bar * geo.area), ks_a=f(ks_bar * geo.area), kn_i=f(kn_bar * geo.inertia),
        ks_j=f(ks_bar * geo.polar), area=f(geo.area), rbar=f(geo.rbar), d1=f(sigma_c / kn_bar),
        tau_c=f(tau_c),
    )
    neighbor_spec = None
    free = None
    fns = None
    keys = nbl.bond_keys(i, j, n)
    if free_contacts:
        skin = 0.1 * float(rad.mean()) if skin is None else skin
        check_range("skin", skin, 0.0, math.inf, low_open=True)
        lo = pos.min(0) - 4 * rad.max()
        size = (pos.max(0) - pos.min(0)) * 1.5 + 8 * rad.max()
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

    config = Config(dim=dim, softening=bool(softening), neighbors=neighbor_spec,
                    walls=wall_specs, records=tuple(records), record_every=int(record_every))
    inv_beta = 0.0 if math.isinf(beta) else 1.0 / beta
    params = Params(
        dt=f(dt), damping=f(damping), inv_beta=f(inv_beta), unload_alpha=f(material.unload_alpha),
        friction=f(material.friction), moment_factor=f(material.moment_factor),
        ramp_steps=f(ramp_steps), bonds=bp, kn_self=f(kself_n), ks_self=f(kself_s),
        bond_ref=f((pos[j] - pos[i]).T), bond_keys=jnp.asarray(keys),
        walls=wall_params if wall_list else None,
        probes=None if probes is None else f(probes),
    )
    p = p.set(mass=f(mass), inertia=f(inertia))
    state = init_state(p, bondlaw.init_bond_state(m, dim, dtype), free,
                       wall_state if wall_list else None, ledger=config.ledger)
    info = dict(dataclasses.asdict(material), beta=beta, seed=seed, dt=dt, dt_crit=dt_crit,
                damping=damping, normal_strength=dataclasses.asdict(normal_strength),
                shear_strength=dataclasses.asdict(shear_strength), mass_scaling=mass_scaling,
                density_scale=density_scale)
    return Scene(config=config, params=params, state=state, dt_crit=dt_crit,
                 neighbor_fns=fns, info=info)
