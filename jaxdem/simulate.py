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
from jaxdem.geometry import cross_rf
from jaxdem.integrator import integrate
from jaxdem.particles import Particles
from jaxdem.struct import pytree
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
    with its twin (a pair's stiffness is their mean); ``bond_ref`` [m, d] bond vectors x_j − x_i
    at installation; ``bond_keys`` sorted bonded-pair keys; ``walls`` wall parameters.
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


def _scatter(n: int, i: Array, j: Array, fi: Array, fj: Array) -> Array:
    idx = jnp.concatenate([i, j])
    val = jnp.concatenate([fi, fj])
    return jnp.zeros((n,) + val.shape[1:], val.dtype).at[idx].add(val, mode="drop")


def bonded_forces(cfg: Config, prm: Params, st: State) -> tuple[bondlaw.BondState, Array, Array]:
    """Forces and moments of all bonded pairs (bond + point contact) on the particles."""
    p = st.particles
    bp = prm.bonds
    i, j = bp.i, bp.j
    n = p.radius.shape[0]
    dx = prm.bond_ref + (p.disp[j] - p.disp[i])
    kin = pair_kinematics(dx, p.radius[i], p.radius[j], p.vel[i], p.vel[j], p.angvel[i],
                          p.angvel[j])
    # materialise the kinematics once: XLA:CPU otherwise recomputes them in every consumer
    kin = jax.lax.optimization_barrier(kin)
    bs, f, mb = bondlaw.bond_step(bp, st.bonds, kin, prm.dt, st.step, p.ref[i] + p.disp[i],
                                  prm.inv_beta, prm.unload_alpha, prm.friction,
                                  prm.moment_factor, cfg.softening)
    force = _scatter(n, i, j, -f, f)
    moment = _scatter(n, i, j, cross_rf(kin.ci, -f) - mb, cross_rf(kin.cj, f) + mb)
    return bs, force, moment


def free_forces(cfg: Config, prm: Params, st: State, x: Array
                ) -> tuple[nbl.FreeContacts, Array, Array]:
    """Forces of the unbonded point contacts (Eqs. 2–3) after a rebuild test."""
    p = st.particles
    fc = nbl.maybe_rebuild(cfg.neighbors, st.free, x, p.radius, prm.bond_keys)
    n = p.radius.shape[0]
    i, j = fc.pairs[:, 0], fc.pairs[:, 1]
    live = i < n
    i0 = jnp.where(live, i, 0)
    j0 = jnp.where(live, j, 0)
    kin = pair_kinematics(x[j0] - x[i0], p.radius[i0], p.radius[j0], p.vel[i0], p.vel[j0],
                          p.angvel[i0], p.angvel[j0])
    kin = jax.lax.optimization_barrier(kin)
    kn = 0.5 * (prm.kn_self[i0] + prm.kn_self[j0])
    ks = 0.5 * (prm.ks_self[i0] + prm.ks_self[j0])
    gap = jnp.where(live, kin.gap, 1.0)
    fn, fs = point_contact(gap, kin.vt * prm.dt, fc.shear, kin.n, kn, ks, prm.friction)
    f = fn[:, None] * kin.n + fs
    force = _scatter(n, i, j, -f, f)
    moment = _scatter(n, i, j, cross_rf(kin.ci, -f), cross_rf(kin.cj, f))
    return fc.set(shear=fs), force, moment


def make_step(cfg: Config):
    """Return ``step_fn(params, state) -> state`` for the static configuration ``cfg``."""

    def step_fn(prm: Params, st: State) -> State:
        p = st.particles
        bs, force, moment = bonded_forces(cfg, prm, st)
        free = st.free
        x = None
        if cfg.neighbors is not None or cfg.walls:
            x = p.ref + p.disp
        if cfg.neighbors is not None:
            free, f2, m2 = free_forces(cfg, prm, st, x)
            force, moment = force + f2, moment + m2
        walls = st.walls
        ramp = ramp_factor(st.step, prm.ramp_steps)
        if cfg.walls:
            f3, m3, walls = wall_forces(cfg.walls, prm.walls, walls, x, p.vel, p.angvel,
                                        p.radius, prm.kn_self, prm.ks_self, prm.dt)
            force, moment = force + f3, moment + m3
            walls = move_walls(cfg.walls, prm.walls, walls, ramp, prm.dt)
        p = integrate(p, force, moment, prm.dt, prm.damping, ramp)
        finite = jnp.isfinite(jnp.sum(p.vel))
        bad = jnp.where((st.bad_step < 0) & ~finite, st.step, st.bad_step)
        return State(particles=p, bonds=bs, free=free, walls=walls, step=st.step + 1,
                     bad_step=bad)

    return step_fn


def init_state(particles: Particles, bonds: bondlaw.BondState, free: nbl.FreeContacts | None,
               walls: WallState | None) -> State:
    """The state at step 0."""
    return State(particles=particles, bonds=bonds, free=free, walls=walls,
                 step=jnp.asarray(0, jnp.int32), bad_step=jnp.asarray(-1, jnp.int32))


def simulate(cfg: Config):
    """``(init_fn, step_fn)``: ``init_fn(particles, bonds, free, walls)`` and the step."""
    return init_state, jax.named_call(make_step(cfg), name="jaxdem_step")
