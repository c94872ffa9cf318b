"""One time step of a bonded-particle scene, as an ``(init_fn, step_fn)`` pair (jax-md style).

The step reads as the physics does: bonds (with their point contacts) → free contacts → walls →
law of motion → walls move. Everything a scene does not need is left out at trace time from
the static :class:`~jaxdem.engine.state.Config` (the state types live in
:mod:`jaxdem.engine.state`): no softening branch when every bond is brittle (β = ∞), no
neighbor list when no free contact can form, no wall code without walls.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxdem.common.struct import materialize
from jaxdem.engine.records import particle_kinetic_energy
from jaxdem.engine.state import (
    CAUSE_ENERGY,
    CAUSE_NONFINITE,
    CAUSE_PAIR_OVERLAP,
    CAUSE_WALL_OVERLAP,
    CAUSES,
    ENERGY_FACTOR,
    LEDGER_RECORDS,
    Config,
    Ledger,
    Params,
    State,
    empty_ledger,
    init_state,
    ramp_factor,
)
from jaxdem.physics import bonds as bondlaw
from jaxdem.physics import neighbors as nbl
from jaxdem.physics.contacts import flag_deep, pair_kinematics, point_contact, slip_loss
from jaxdem.physics.geometry import normal_cross, shear_vector
from jaxdem.physics.integrator import integrate, remove_rigid_motion, step_work
from jaxdem.physics.walls import (
    find_wall_contacts,
    move_walls,
    wall_contact_loads,
    wall_forces,
    wall_moved,
    wall_work,
)

# The state names are defined in jaxdem.engine.state and re-exported here, so that
# ``from jaxdem.engine.step import Config, Params, State`` keeps working.
__all__ = [
    "CAUSES", "CAUSE_ENERGY", "CAUSE_NONFINITE", "CAUSE_PAIR_OVERLAP", "CAUSE_WALL_OVERLAP",
    "ENERGY_FACTOR", "LEDGER_RECORDS",
    "Config", "Ledger", "Params", "State", "bonded_forces", "empty_ledger", "free_forces",
    "init_state", "make_rebuild", "make_step", "ramp_factor", "rebuild_due", "simulate",
    "fresh_wall_contacts", "wall_capacity", "wall_skin", "with_wall_contacts",
]


def _gather_columns(cols: list[Array], i: Array, j: Array) -> tuple[list[Array], list[Array]]:
    """Gather the per-particle columns ``cols`` (each [n] or [n, c]) at both ends of m pairs;
    returns the columns of A and of B as lists of [m] arrays.

    One gather per column and end, not one [n, k] table (docs/engine_notes.md, step).
    """
    def at(idx: Array) -> list[Array]:
        out = []
        for c in cols:
            g = c[idx]
            out += [g] if c.ndim == 1 else [g[:, k] for k in range(c.shape[1])]
        return out

    return at(i), at(j)


def _kinematics(dim: int, args: tuple, token: Array):
    """:func:`jaxdem.physics.contacts.pair_kinematics` of ``args``, materialised once in 3D
    (:func:`jaxdem.common.struct.materialize`) and left to XLA's fusion in 2D (the faster
    choice in each, docs/engine_notes.md); ``token`` a traced boolean true at run time."""
    kin = pair_kinematics(*args)
    return materialize(kin, token) if dim == 3 else kin


def _split(cols: list[Array], sizes: tuple[int, ...]) -> list:
    out, k = [], 0
    for s in sizes:
        out.append(cols[k] if s == 0 else tuple(cols[k:k + s]))
        k += max(s, 1)
    return out


def _scatter_pairs(n: int, parts: list[tuple]) -> list[Array]:
    """Add per-pair columns to both pair ends (index n is dropped): one [n] array per column.

    ``parts`` holds ``(i, j, columns on i, columns on j)`` of every pair list (bonds, free
    contacts; a wall's candidates with ``j`` None); all of them accumulate into the same
    arrays. Column by column, so that no computed columns are stacked or concatenated
    (docs/engine_notes.md, step).
    """
    out = []
    for c in range(len(parts[0][2])):
        z = jnp.zeros((n,), parts[0][2][c].dtype)
        for i, j, rows_i, rows_j in parts:
            z = z.at[i].add(rows_i[c], mode="drop")
            if j is not None:
                z = z.at[j].add(rows_j[c], mode="drop")
        out.append(z)
    return out


def _ang(m, dim: int) -> list[Array]:
    return [m] if dim == 2 else list(m)


def _sub_ang(a, b):
    return a - b if not isinstance(a, tuple) else tuple(x - y for x, y in zip(a, b, strict=True))


def _add_ang(a, b):
    return a + b if not isinstance(a, tuple) else tuple(x + y for x, y in zip(a, b, strict=True))


def _unpack_forces(out: list[Array], dim: int) -> tuple[Array, Array]:
    force = jnp.stack(out[:dim], axis=1)
    moment = out[dim] if dim == 2 else jnp.stack(out[dim:], axis=1)
    return force, moment


def _pair_loads(kin, ra: Array, rb: Array, fnorm: Array, ftan: tuple):
    """Global force on B and the moments on A and B of a contact force F_n n + F_s acting at
    the contact point: with x_c − x_A = a n and x_c − x_B = −b n (a = R_A + δ_n/2,
    b = R_B + δ_n/2), M_A = −a (n × F_s) and M_B = −b (n × F_s)."""
    f = tuple(fnorm * nk + sk for nk, sk in zip(kin.n, shear_vector(ftan, kin.n), strict=True))
    nxs = normal_cross(kin.n, ftan)
    half = 0.5 * kin.gap
    return f, _scale_ang(-(ra + half), nxs), _scale_ang(-(rb + half), nxs)


def _scale_ang(s: Array, m):
    return s * m if not isinstance(m, tuple) else tuple(s * x for x in m)


def bonded_forces(cfg: Config, prm: Params, st: State, inc_dt: Array
                  ) -> tuple[bondlaw.BondState, tuple, tuple]:
    """New bond state and the loads of all bonded pairs (bond + point contact) as
    ``(i, j, columns on i, columns on j)`` for :func:`_scatter_pairs` (force components, then
    moment components); ``inc_dt`` turns relative velocities into this step's increments.
    A pair overlapping by more than ``contacts.MAX_OVERLAP`` of its bond radius
    R̄ = λ̄ min(R_A, R_B) gets the largest float as normal force
    (:func:`jaxdem.physics.contacts.flag_deep`), which stops the run. The third item is
    ``(slip, release)``: with :attr:`Config.ledger` the energy the pairs' point contacts
    dissipated by slip and the shear/bending energy of the bonds that broke in this step [J]
    (else None)."""
    p = st.particles
    bp = prm.bonds
    i, j = bp.i, bp.j
    d = cfg.dim
    a = 0 if d == 2 else 3
    ca, cb = _gather_columns([p.disp, p.vel, p.angvel, p.radius], i, j)
    ua, va, wa, ra = _split(ca, (d, d, a, 0))
    ub, vb, wb, rb = _split(cb, (d, d, a, 0))
    dx = tuple(prm.bond_ref[k] + ub[k] - ua[k] for k in range(d))
    kin = _kinematics(d, (dx, ra, rb, va, vb, wa, wb), prm.dt > 0)
    bs, fnorm, ftan, mb = bondlaw.bond_step(bp, st.bonds, kin, inc_dt, st.step, ua,
                                            prm.inv_beta, prm.unload_alpha, prm.friction,
                                            prm.moment_factor, cfg.softening,
                                            cfg.edge_onset, cfg.bilateral_bonded)
    # R̄ = λ̄ min(R_A, R_B), read by the bond law anyway (cheaper than a min of the radii)
    f, mi, mj = _pair_loads(kin, ra, rb, flag_deep(fnorm, kin.gap, bp.rbar), ftan)
    mi = _sub_ang(mi, mb)
    mj = _add_ang(mj, mb)
    aux = (None, None)
    if cfg.ledger:
        slip = tuple(inc_dt * v for v in kin.vt)
        aux = (jnp.sum(slip_loss(slip, st.bonds.contact_shear, kin.n, bp.ks_c,
                                 bs.contact_shear)),
               jnp.sum(bondlaw.break_release(bp, st.bonds, bs, kin, inc_dt)))
    return bs, (i, j, [-x for x in f] + _ang(mi, d), list(f) + _ang(mj, d)), aux


def free_forces(cfg: Config, prm: Params, st: State, x: Array, inc_dt: Array,
                rebuild: bool = True) -> tuple[nbl.FreeContacts, tuple, tuple]:
    """The unbonded point contacts (Eqs. 2–3): new list state, their loads and their slip
    loss as for :func:`bonded_forces`, after a rebuild test unless the caller has already
    made it (``rebuild=False``)."""
    p = st.particles
    fc = st.free
    if rebuild:
        fc = nbl.maybe_rebuild(cfg.neighbors, fc, x, p.radius, prm.bond_keys)
    n = p.radius.shape[0]
    d = cfg.dim
    a = 0 if d == 2 else 3
    i, j = fc.pairs[:, 0], fc.pairs[:, 1]
    live = i < n
    i0 = jnp.where(live, i, 0)
    j0 = jnp.where(live, j, 0)
    ca, cb = _gather_columns([x, p.vel, p.angvel, p.radius, prm.kn_self, prm.ks_self], i0, j0)
    xa, va, wa, ra, kna, ksa = _split(ca, (d, d, a, 0, 0, 0))
    xb, vb, wb, rb, knb, ksb = _split(cb, (d, d, a, 0, 0, 0))
    kin = _kinematics(d, (tuple(xb[k] - xa[k] for k in range(d)), ra, rb, va, vb, wa, wb),
                      prm.dt > 0)
    gap = jnp.where(live, kin.gap, 1.0)
    slip = tuple(inc_dt * v for v in kin.vt)
    ks = 0.5 * (ksa + ksb)
    fn, fs = point_contact(gap, slip, fc.shear, kin.n, 0.5 * (kna + knb), ks, prm.friction)
    f, mi, mj = _pair_loads(kin, ra, rb, flag_deep(fn, gap, jnp.minimum(ra, rb)), fs)
    lost = jnp.sum(slip_loss(slip, fc.shear, kin.n, ks, fs)) if cfg.ledger else None
    return (fc.set(shear=fs), (i, j, [-v for v in f] + _ang(mi, d), list(f) + _ang(mj, d)),
            lost)


def _bad_cause(pair_loads: tuple[Array, Array], wall_loads: tuple[Array, Array]) -> Array:
    """Cause code (:data:`CAUSES`) of a step whose velocities are not finite: the particle
    pairs' loads overflowed (an overlap flagged by contacts.flag_deep), else the walls', else
    the velocities themselves."""
    def ok(loads):
        return jnp.isfinite(sum(jnp.sum(a * a) for a in loads))

    return jnp.where(~ok(pair_loads), CAUSE_PAIR_OVERLAP,
                     jnp.where(~ok(wall_loads), CAUSE_WALL_OVERLAP,
                               CAUSE_NONFINITE)).astype(jnp.int32)


def make_step(cfg: Config, rebuild: bool = True, wall_list: bool = True):
    """Return ``step_fn(params, state) -> state`` for the static configuration ``cfg``.

    With ``rebuild=False`` the step makes no neighbor-list rebuild test; the caller rebuilds
    with :func:`make_rebuild` when :func:`rebuild_due` says so (see
    :func:`jaxdem.engine.chunks.chunk_fn`).

    A state whose walls carry candidate lists (:func:`with_wall_contacts`) has each wall
    evaluated on its candidates only, unless ``wall_list=False`` (every particle: the exact
    batched chunk). The lists must be current at the start (:func:`fresh_wall_contacts`,
    which the run loops call before every chunk); the rebuilds (:func:`rebuild_lists`) keep
    them so, and flag an overflow that the run loops redo the chunk for.

    A scene with the energy ledger (and ``params.energy_allowance``) also goes bad, with
    :data:`CAUSE_ENERGY`, at the first step whose kinetic energy exceeds
    :data:`ENERGY_FACTOR` × (wall work + driver work + allowance); a scene without it compiles
    no such test.
    """

    rebuild_fn = make_rebuild(cfg)

    def step_fn(prm: Params, st: State) -> State:
        p = st.particles
        # increments are velocity × Δt since the previous step; the first step has none (a
        # particle's initial velocity is not motion from before the bonds existed)
        inc_dt = jnp.where(st.step > 0, prm.dt, 0.0)
        if rebuild and cfg.neighbors is not None:
            st = rebuild_fn(prm, st)
        bs, loads, (lost, release) = bonded_forces(cfg, prm, st, inc_dt)
        parts = [loads]
        free = st.free
        x = None
        if cfg.neighbors is not None or cfg.walls:
            x = p.ref + p.disp
        if cfg.neighbors is not None:
            free, loads, lost_free = free_forces(cfg, prm, st, x, inc_dt, rebuild=False)
            parts.append(loads)
            if cfg.ledger:
                lost = lost + lost_free
        walls = st.walls
        ramp = ramp_factor(st.step, prm.ramp_steps)
        listed = (bool(cfg.walls) and wall_list and cfg.neighbors is not None
                  and walls.near is not None)
        if listed:  # the walls' loads on their candidates, added with the pairs'
            wall_parts, walls, lost_wall = wall_contact_loads(
                cfg.walls, prm.walls, walls, x, p.vel, p.angvel, p.radius, prm.kn_self,
                prm.ks_self, inc_dt, ledger=cfg.ledger)
            pair_loads = [c for part in parts for c in part[2] + part[3]]
            wall_loads = [c for _, cols in wall_parts for c in cols]
            parts += [(idx, None, cols, None) for idx, cols in wall_parts]
        force, moment = _unpack_forces(_scatter_pairs(p.radius.shape[0], parts), cfg.dim)
        if not listed:
            pair_loads = wall_loads = (force, moment)
        if cfg.walls:
            if not listed:
                f3, m3, walls, lost_wall = wall_forces(
                    cfg.walls, prm.walls, walls, x, p.vel, p.angvel, p.radius, prm.kn_self,
                    prm.ks_self, inc_dt, ledger=cfg.ledger)
                wall_loads = (f3, m3)
                force, moment = force + f3, moment + m3
            walls = move_walls(cfg.walls, prm.walls, walls, ramp, prm.dt)
            if cfg.ledger:
                lost = lost + lost_wall
        p_old = p
        p = integrate(p, force, moment, prm.dt, prm.damping, ramp)
        restrained = 0.0
        p_free = p
        if cfg.restrain_axes or cfg.restrain_spin:
            p = remove_rigid_motion(p, cfg.restrain_axes, cfg.restrain_spin)
            if cfg.ledger:  # the kinetic energy the filter removed, booked with damping
                restrained = (particle_kinetic_energy(p_free) - particle_kinetic_energy(p))
            p = p.set(disp=p_free.disp + (p.vel - p_free.vel) * prm.dt)
        # Σv² overflows long before v does, so the derived records stay finite as well; so
        # does the velocity a too deep overlap gives (contacts.flag_deep), whose cause is
        # looked up in the step that goes bad only
        finite = jnp.isfinite(jnp.sum(p.vel * p.vel) + jnp.sum(p.angvel * p.angvel))
        first = (st.bad_step < 0) & ~finite
        bad = jnp.where(first, st.step, st.bad_step)
        cause = jax.lax.cond(first, lambda: _bad_cause(pair_loads, wall_loads),
                             lambda: jnp.asarray(0, jnp.int32))
        bad_cause = jnp.where(first, cause, st.bad_cause).astype(st.bad_cause.dtype)
        ledger = st.ledger
        if cfg.ledger:
            if ledger is None:
                raise ValueError("this configuration records the energy ledger "
                                 f"({[r for r in cfg.records if r in LEDGER_RECORDS]}) but "
                                 "the state carries none: make the state with "
                                 "init_state(..., ledger=True)")
            damp, drive = step_work(p_old, p_free, prm.dt, prm.damping)
            w = wall_work(cfg.walls, st.walls, walls) if cfg.walls else 0.0
            ledger = Ledger(wall_work=ledger.wall_work + w,
                            driver_work=ledger.driver_work + drive,
                            damping_work=ledger.damping_work + damp + restrained,
                            friction_work=ledger.friction_work + lost,
                            break_energy=ledger.break_energy + release)
            if prm.energy_allowance is not None:
                supplied = ledger.wall_work + ledger.driver_work + prm.energy_allowance
                # the half-step kinetic energy, not the one the central differences balance
                # (records.kinetic_energy_step): with the strain energy that one is conserved
                # by a linear spring even past the stability limit, where it turns negative
                # while the motion grows, so it cannot see a blow-up
                burst = (bad < 0) & finite & (particle_kinetic_energy(p)
                                              > ENERGY_FACTOR * supplied)
                bad = jnp.where(burst, st.step, bad)
                bad_cause = jnp.where(burst, CAUSE_ENERGY, bad_cause).astype(bad_cause.dtype)
        return State(particles=p, bonds=bs, free=free, walls=walls, step=st.step + 1,
                     bad_step=bad, bad_cause=bad_cause, ledger=ledger)

    return step_fn


def rebuild_due(cfg: Config, st: State) -> Array:
    """Whether the free-contact list (and with it the walls' candidate lists) must be rebuilt
    before the next step: some particle, or with candidate lists some wall, has moved more
    than ``rebuild_at`` × skin since the last build."""
    p = st.particles
    due = nbl.rebuild_due(cfg.neighbors, st.free, p.ref + p.disp)
    if st.walls is not None and st.walls.near is not None:
        spec = cfg.neighbors
        due = due | (wall_moved(st.walls) > spec.rebuild_at * spec.skin)
    return due


def rebuild_lists(cfg: Config, prm: Params, st: State) -> State:
    """``st`` with the free-contact list rebuilt at the particles' current positions, and the
    walls' candidate lists where the state has them (their slots kept, an earlier overflow
    kept flagged)."""
    p = st.particles
    x = p.ref + p.disp
    st = st.set(free=nbl.rebuild(cfg.neighbors, st.free, x, p.radius, prm.bond_keys))
    if st.walls is not None and st.walls.near is not None:
        st = with_wall_contacts(cfg, prm, st, st.walls.near.idx.shape[1], keep_overflow=True)
    return st


def make_rebuild(cfg: Config):
    """``rebuild_fn(params, state) -> state``: :func:`rebuild_lists` if it is due."""

    def rebuild_fn(prm: Params, st: State) -> State:
        return jax.lax.cond(rebuild_due(cfg, st), lambda s: rebuild_lists(cfg, prm, s),
                            lambda s: s, st)

    return rebuild_fn


def wall_skin(spec: nbl.NeighborSpec) -> float:
    """The skin of the walls' candidate lists [m]: a particle and a wall each move at most
    max(``rebuild_at``, ½) × skin between builds (the batched chunks redo a block past ½), so
    a particle whose gap to a wall was below twice that at the build is the only kind that
    can touch it before the next."""
    return 2.0 * max(spec.rebuild_at, 0.5) * spec.skin


def wall_capacity(counts, n: int) -> int:
    """Slots of a wall's candidate list: twice the most candidates any wall has now, plus 64,
    at most ``n`` (a list that outgrows them is flagged, and the run loop redoes the chunk
    with lists of this size for the new count: :func:`fresh_wall_contacts`)."""
    return int(min(n, 2 * int(np.max(np.asarray(counts))) + 64))


def with_wall_contacts(cfg: Config, prm: Params, st: State, capacity: int,
                       keep_overflow: bool = False) -> State:
    """``st`` with the walls' candidate lists built at the particles' current positions, for
    the free-contact list in place (its ``n_builds``), ``capacity`` slots per wall
    (:func:`jaxdem.physics.walls.find_wall_contacts`); ``keep_overflow`` keeps an overflow
    flagged by an earlier build (inside a chunk)."""
    p = st.particles
    sticky = st.walls.near.overflow if keep_overflow and st.walls.near is not None else False
    return st.set(walls=find_wall_contacts(cfg.walls, prm.walls, st.walls, p.ref + p.disp,
                                           p.radius, wall_skin(cfg.neighbors), capacity,
                                           st.free.n_builds, sticky))


def fresh_wall_contacts(cfg: Config, prm: Params, st: State) -> State:
    """``st`` with walls' candidate lists that a serial chunk can start from (host side):
    built again when they were made for another free-contact list (a host reallocation, a
    batched chunk's rebuilds) or overflowed, with room for twice the candidates
    (:func:`wall_capacity`); ``st`` itself when they are current or absent."""
    near = None if st.walls is None else st.walls.near
    if near is None or cfg.neighbors is None or (int(near.build) == int(st.free.n_builds)
                                                 and not bool(near.overflow)):
        return st
    n = st.particles.radius.shape[0]
    st = with_wall_contacts(cfg, prm, st, near.idx.shape[1])
    if bool(st.walls.near.overflow):
        st = with_wall_contacts(cfg, prm, st, wall_capacity(st.walls.near.count, n))
    return st


def simulate(cfg: Config):
    """``(init_fn, step_fn)``: ``init_fn(particles, bonds, free, walls)`` and the step."""
    return init_state, jax.named_call(make_step(cfg), name="jaxdem_step")
