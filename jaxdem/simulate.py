"""One time step of a bonded-particle scene, as an ``(init_fn, step_fn)`` pair (jax-md style).

The step reads as the physics does: bonds (with their point contacts) → free contacts → walls →
law of motion → walls move. Everything a scene does not need is left out at trace time from
the static :class:`Config`: no softening branch when every bond is brittle (β = ∞), no
neighbor list when no free contact can form, no wall code without walls.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
from jax import Array

from jaxdem import bonds as bondlaw
from jaxdem import neighbors as nbl
from jaxdem.contacts import pair_kinematics, point_contact
from jaxdem.geometry import normal_cross, shear_vector
from jaxdem.integrator import integrate
from jaxdem.particles import Particles
from jaxdem.struct import materialize, pytree
from jaxdem.walls import WallParams, WallSpec, WallState, move_walls, wall_forces


@dataclasses.dataclass(frozen=True)
class Config:
    """Static (compile-time) configuration of a scene: hashable, no arrays.

    ``dim`` 2 or 3; ``softening`` compile the softening branch (some bond has finite β);
    ``neighbors`` settings of the free-contact list (None: no free contacts are searched);
    ``walls`` one :class:`WallSpec` per wall; ``records`` names of the quantities recorded
    every ``record_every`` steps (see :mod:`jaxdem.records`).
    """

    dim: int
    softening: bool
    neighbors: nbl.NeighborSpec | None = None
    walls: tuple[WallSpec, ...] = ()
    records: tuple[str, ...] = ()
    record_every: int = 100


@pytree
class Params:
    """Traced parameters (may differ between sweep members without recompiling).

    ``dt`` [s]; ``damping`` local damping α; ``inv_beta`` 1/β (0 for the brittle bond);
    ``unload_alpha`` α of Eq. 40; ``friction`` μ; ``moment_factor`` β̄ of Eq. 7;
    ``ramp_steps`` steps over which prescribed velocities ramp to their terminal value;
    ``bonds`` per-bond constants; ``kn_self``/``ks_self`` [n] point contact of each particle
    with its twin (a pair's stiffness is their mean); ``bond_ref`` [d, m] bond vectors x_j − x_i
    at installation; ``bond_keys`` sorted bonded-pair keys; ``walls`` wall parameters;
    ``probes`` [g, n, d] weights of linear read-outs Σ_i w_gi · u_i of the particle
    displacements or forces (lateral strain, grip reactions; see :mod:`jaxdem.records`).
    """

    dt: Array
    damping: Array
    inv_beta: Array
    unload_alpha: Array
    friction: Array
    moment_factor: Array
    ramp_steps: Array
    bonds: bondlaw.BondParams
    kn_self: Array
    ks_self: Array
    bond_ref: Array
    bond_keys: Array
    walls: WallParams | None
    probes: Array | None = None


@pytree
class State:
    """Simulation state: particles, bonds, free contacts (or None), walls (or None), the
    step counter, and ``bad_step`` (first step whose velocities were not finite, else −1)."""

    particles: Particles
    bonds: bondlaw.BondState
    free: nbl.FreeContacts | None
    walls: WallState | None
    step: Array
    bad_step: Array


def ramp_factor(step: Array, ramp_steps: Array) -> Array:
    """Linear ramp of prescribed velocities to their terminal value over ``ramp_steps``."""
    return jnp.clip((step + 1.0) / jnp.maximum(ramp_steps, 1.0), 0.0, 1.0)


def _gather_table(cols: list[Array], i: Array, j: Array) -> tuple[list[Array], list[Array]]:
    """Gather the per-particle columns ``cols`` (each [n] or [n, c]) for both ends of m pairs
    with one gather per end; returns the columns of A and of B as lists of [m] arrays."""
    table = jnp.concatenate([c[:, None] if c.ndim == 1 else c for c in cols], axis=1)
    ta = table[i]
    tb = table[j]
    return [ta[:, k] for k in range(table.shape[1])], [tb[:, k] for k in range(table.shape[1])]


def _split(cols: list[Array], sizes: tuple[int, ...]) -> list:
    out, k = [], 0
    for s in sizes:
        out.append(cols[k] if s == 0 else tuple(cols[k:k + s]))
        k += max(s, 1)
    return out


def _scatter_pairs(n: int, parts: list[tuple]) -> list[Array]:
    """Add per-pair columns to both pair ends (index n is dropped): one [n] array per column.

    ``parts`` holds ``(i, j, columns on i, columns on j)`` of every pair list (bonds, free
    contacts); all of them accumulate into the same arrays. Column by column, so that no
    computed columns are stacked or concatenated: fused into a concatenation, XLA:CPU
    re-evaluates the whole force expression for every element of every column (measured
    several times slower in 3D).
    """
    out = []
    for c in range(len(parts[0][2])):
        z = jnp.zeros((n,), parts[0][2][c].dtype)
        for i, j, rows_i, rows_j in parts:
            z = z.at[i].add(rows_i[c], mode="drop").at[j].add(rows_j[c], mode="drop")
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
                  ) -> tuple[bondlaw.BondState, tuple]:
    """New bond state and the loads of all bonded pairs (bond + point contact) as
    ``(i, j, columns on i, columns on j)`` for :func:`_scatter_pairs` (force components, then
    moment components); ``inc_dt`` turns relative velocities into this step's increments."""
    p = st.particles
    bp = prm.bonds
    i, j = bp.i, bp.j
    d = cfg.dim
    a = 0 if d == 2 else 3
    ca, cb = _gather_table([p.disp, p.vel, p.angvel, p.radius], i, j)
    ua, va, wa, ra = _split(ca, (d, d, a, 0))
    ub, vb, wb, rb = _split(cb, (d, d, a, 0))
    dx = tuple(prm.bond_ref[k] + ub[k] - ua[k] for k in range(d))
    kin = materialize(pair_kinematics(dx, ra, rb, va, vb, wa, wb), prm.dt > 0)
    bs, fnorm, ftan, mb = bondlaw.bond_step(bp, st.bonds, kin, inc_dt, st.step, ua,
                                            prm.inv_beta, prm.unload_alpha, prm.friction,
                                            prm.moment_factor, cfg.softening)
    f, mi, mj = _pair_loads(kin, ra, rb, fnorm, ftan)
    mi = _sub_ang(mi, mb)
    mj = _add_ang(mj, mb)
    return bs, (i, j, [-x for x in f] + _ang(mi, d), list(f) + _ang(mj, d))


def free_forces(cfg: Config, prm: Params, st: State, x: Array, inc_dt: Array,
                rebuild: bool = True) -> tuple[nbl.FreeContacts, tuple]:
    """The unbonded point contacts (Eqs. 2–3): new list state and their loads as for
    :func:`bonded_forces`, after a rebuild test unless the caller has already made it
    (``rebuild=False``)."""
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
    ca, cb = _gather_table([x, p.vel, p.angvel, p.radius, prm.kn_self, prm.ks_self], i0, j0)
    xa, va, wa, ra, kna, ksa = _split(ca, (d, d, a, 0, 0, 0))
    xb, vb, wb, rb, knb, ksb = _split(cb, (d, d, a, 0, 0, 0))
    kin = materialize(pair_kinematics(tuple(xb[k] - xa[k] for k in range(d)), ra, rb, va, vb,
                                      wa, wb), prm.dt > 0)
    gap = jnp.where(live, kin.gap, 1.0)
    fn, fs = point_contact(gap, tuple(inc_dt * v for v in kin.vt), fc.shear, kin.n,
                           0.5 * (kna + knb), 0.5 * (ksa + ksb), prm.friction)
    f, mi, mj = _pair_loads(kin, ra, rb, fn, fs)
    return fc.set(shear=fs), (i, j, [-v for v in f] + _ang(mi, d), list(f) + _ang(mj, d))


def make_step(cfg: Config, rebuild: bool = True):
    """Return ``step_fn(params, state) -> state`` for the static configuration ``cfg``.

    With ``rebuild=False`` the step makes no neighbor-list rebuild test; the caller rebuilds
    with :func:`make_rebuild` when :func:`rebuild_due` says so (see ``loop.chunk_fn``).
    """

    def step_fn(prm: Params, st: State) -> State:
        p = st.particles
        # increments are velocity × Δt since the previous step; the first step has none (a
        # particle's initial velocity is not motion from before the bonds existed)
        inc_dt = jnp.where(st.step > 0, prm.dt, 0.0)
        bs, loads = bonded_forces(cfg, prm, st, inc_dt)
        parts = [loads]
        free = st.free
        x = None
        if cfg.neighbors is not None or cfg.walls:
            x = p.ref + p.disp
        if cfg.neighbors is not None:
            free, loads = free_forces(cfg, prm, st, x, inc_dt, rebuild)
            parts.append(loads)
        force, moment = _unpack_forces(_scatter_pairs(p.radius.shape[0], parts), cfg.dim)
        walls = st.walls
        ramp = ramp_factor(st.step, prm.ramp_steps)
        if cfg.walls:
            f3, m3, walls = wall_forces(cfg.walls, prm.walls, walls, x, p.vel, p.angvel,
                                        p.radius, prm.kn_self, prm.ks_self, inc_dt)
            force, moment = force + f3, moment + m3
            walls = move_walls(cfg.walls, prm.walls, walls, ramp, prm.dt)
        p = integrate(p, force, moment, prm.dt, prm.damping, ramp)
        # Σv² overflows long before v does, so the derived records stay finite as well
        finite = jnp.isfinite(jnp.sum(p.vel * p.vel) + jnp.sum(p.angvel * p.angvel))
        bad = jnp.where((st.bad_step < 0) & ~finite, st.step, st.bad_step)
        return State(particles=p, bonds=bs, free=free, walls=walls, step=st.step + 1,
                     bad_step=bad)

    return step_fn


def rebuild_due(cfg: Config, st: State) -> Array:
    """Whether the free-contact list must be rebuilt before the next step."""
    p = st.particles
    return nbl.rebuild_due(cfg.neighbors, st.free, p.ref + p.disp)


def make_rebuild(cfg: Config):
    """``rebuild_fn(params, state) -> state``: rebuild the free-contact list if it is due."""

    def rebuild_fn(prm: Params, st: State) -> State:
        p = st.particles
        return st.set(free=nbl.maybe_rebuild(cfg.neighbors, st.free, p.ref + p.disp, p.radius,
                                             prm.bond_keys))

    return rebuild_fn


def init_state(particles: Particles, bonds: bondlaw.BondState, free: nbl.FreeContacts | None,
               walls: WallState | None) -> State:
    """The state at step 0."""
    return State(particles=particles, bonds=bonds, free=free, walls=walls,
                 step=jnp.asarray(0, jnp.int32), bad_step=jnp.asarray(-1, jnp.int32))


def simulate(cfg: Config):
    """``(init_fn, step_fn)``: ``init_fn(particles, bonds, free, walls)`` and the step."""
    return init_state, jax.named_call(make_step(cfg), name="jaxdem_step")
