"""The state of a bonded-particle scene: the static :class:`Config`, the traced
:class:`Params`, the :class:`State` a step advances (with its energy :class:`Ledger`), and the
codes of why a run was stopped (:data:`CAUSES`).

The step itself is :mod:`jaxdem.engine.step`.
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
from jax import Array

from jaxdem.common.struct import pytree
from jaxdem.physics import bonds as bondlaw
from jaxdem.physics import neighbors as nbl
from jaxdem.physics.particles import Particles
from jaxdem.physics.walls import WallParams, WallSpec, WallState

# The records that read the energy ledger (:class:`Ledger`); a scene that asks for none of
# them carries no ledger and computes none of its terms.
LEDGER_RECORDS = ("wall_work", "driver_work", "damping_work", "friction_work",
                  "bond_break_energy")

# Why a run was stopped: the codes of ``State.bad_cause`` (what :class:`jaxdem.engine.loop.
# SimulationUnstable` reports). An overlap deeper than ``contacts.MAX_OVERLAP`` of the smaller
# radius (for a bond slot: of the bond radius R̄ = λ̄ min(R_A, R_B), the same for λ̄ = 1) gives
# its contact the largest float as force (contacts.flag_deep), so that the velocities
# overflow; in that step only, the pair forces and the wall forces are tested for it. (A
# particle whose every velocity component is prescribed is not tested.) A scene that keeps the
# energy ledger is also stopped when its kinetic energy exceeds ENERGY_FACTOR times what the
# loading supplied (:func:`jaxdem.engine.step.make_step`): a bounded blow-up, caught before it
# breaks every bond.
CAUSE_NONFINITE, CAUSE_PAIR_OVERLAP, CAUSE_WALL_OVERLAP, CAUSE_ENERGY = 1, 2, 3, 4
CAUSES = {
    CAUSE_NONFINITE: "non-finite particle velocities",
    CAUSE_PAIR_OVERLAP: "two particles overlap by more than half the smaller radius",
    CAUSE_WALL_OVERLAP: "a particle overlaps a wall by more than half its radius",
    CAUSE_ENERGY: "kinetic energy above what the loading supplied (more than 100 times the "
                  "work of the walls and drivers plus the initial stored energy and a floor)",
}

# The energy cause: the (half-step) kinetic energy K > ENERGY_FACTOR × (W_walls + W_drivers +
# E_0 + floor). Energy conservation bounds the kinetic energy by the work supplied W plus the
# initial energy E_0 (the rest is stored or dissipated, never negative), so only a numerical
# blow-up crosses it by much. The factor is 100, not 10: the half-step K of a stable
# oscillation exceeds the conserved energy by 1/(1 − (ωΔt/2)²), about 1.45 at the default
# steps (Δt ≤ Δt_crit, itself below 2/ω by 1.8–2.5 in tests/engine/test_stability.py) but 25
# at 0.98 × 2/ω, a step that test forces and that stays stable; and a blow-up grows K
# geometrically, so the tenfold margin costs a few steps (measured: a spring at
# 1.00001 × 2/ω is stopped by this cause at step 5; without the ledger the overlap cause
# stops it at step 784, its kinetic energy then 1e10 times the launch's). The floor is the
# kinetic energy of the scene's whole (inertial) mass at FLOOR_SPEED, so that a scene the
# loading has not yet worked on is not stopped for rounding noise.
ENERGY_FACTOR = 100.0
FLOOR_SPEED = 1e-3  # [m/s]


@dataclasses.dataclass(frozen=True)
class Config:
    """Static (compile-time) configuration of a scene: hashable, no arrays.

    ``dim`` 2 or 3; ``softening`` compile the softening branch (some bond has finite β);
    ``neighbors`` settings of the free-contact list (None: no free contacts are searched);
    ``walls`` one :class:`WallSpec` per wall; ``records`` names of the quantities recorded
    every ``record_every`` steps (see :mod:`jaxdem.engine.records`); a scene that records any of
    :data:`LEDGER_RECORDS` carries the energy :class:`Ledger` (:attr:`ledger`);
    ``edge_onset`` softening starts on the bonds' edge stretch, not the centre stretch
    (:attr:`jaxdem.physics.materials.Material.softening_onset`); ``bilateral_bonded`` an
    intact bond's point contact acts in tension too (:attr:`Material.bonded_contact`, a
    diagnostic); ``restrain_axes`` and
    ``restrain_spin`` the rigid-body motion removed after every step
    (:func:`jaxdem.physics.integrator.remove_rigid_motion`; none by default).
    """

    dim: int
    softening: bool
    neighbors: nbl.NeighborSpec | None = None
    walls: tuple[WallSpec, ...] = ()
    records: tuple[str, ...] = ()
    record_every: int = 100
    edge_onset: bool = False
    bilateral_bonded: bool = False
    restrain_axes: tuple[int, ...] = ()
    restrain_spin: bool = False

    @property
    def ledger(self) -> bool:
        """Whether the step keeps the energy ledger (some record reads it)."""
        return any(name in LEDGER_RECORDS for name in self.records)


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
    displacements or forces (lateral strain, grip reactions; see :mod:`jaxdem.engine.records`);
    ``energy_allowance`` [J] the initial stored (kinetic + strain) energy plus the floor of
    the energy cause (:data:`ENERGY_FACTOR`; None: no energy check, a scene without ledger).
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
    energy_allowance: Array | None = None


@pytree
class Ledger:
    """Energies summed over the steps since the start [J] (scalars in the scene's float type:
    in float32 the sums carry a relative rounding error of ~1e-7 per step), kept only by
    scenes that record them (:data:`LEDGER_RECORDS`). With the kinetic and strain energies and the
    bond dissipation of Eq. 40 they close the balance

        wall_work + driver_work = Δkinetic_energy_step + Δstrain_energy + damping_work
                                  + friction_work + bond_dissipation + bond_break_energy

    (records of those names, :func:`jaxdem.engine.records.energy_balance`) up to the
    central-difference error. ``wall_work`` work of the walls on the particles
    (:func:`jaxdem.physics.walls.wall_work`); ``driver_work`` work of the drivers of prescribed
    velocity components (grips, supports; :func:`jaxdem.physics.integrator.step_work`);
    ``damping_work`` energy removed by local damping; ``friction_work`` energy dissipated by
    Coulomb slip at point contacts (bonded pairs, free contacts, walls) and the shear energy
    forgotten when a contact opens (:func:`jaxdem.physics.contacts.slip_loss`); ``break_energy``
    shear, bending and twist energy held by bonds when they broke
    (:func:`jaxdem.physics.bonds.break_release`; Eq. 40 counts the normal spring only, A13)."""

    wall_work: Array
    driver_work: Array
    damping_work: Array
    friction_work: Array
    break_energy: Array


def empty_ledger(dtype=jnp.float64) -> Ledger:
    """A ledger with every sum at zero."""
    z = jnp.zeros((), dtype)
    return Ledger(wall_work=z, driver_work=z, damping_work=z, friction_work=z, break_energy=z)


@pytree
class State:
    """Simulation state: particles, bonds, free contacts (or None), walls (or None), the
    step counter, ``bad_step`` (the first step at which the run went bad, else −1) with
    ``bad_cause`` (why: a code of :data:`CAUSES`, 0 while none), and the energy ``ledger``
    (None unless the scene records it, :attr:`Config.ledger`).

    A run goes bad when the velocities are no longer finite, or when a contact (bonded pair,
    free contact, wall) overlaps by more than ``contacts.MAX_OVERLAP`` of the smaller radius
    (an impact or a wall faster than the particles can follow, or a time step too large),
    which :func:`jaxdem.physics.contacts.flag_deep` turns into an overflowing force."""

    particles: Particles
    bonds: bondlaw.BondState
    free: nbl.FreeContacts | None
    walls: WallState | None
    step: Array
    bad_step: Array
    bad_cause: Array
    ledger: Ledger | None = None


def init_state(particles: Particles, bonds: bondlaw.BondState, free: nbl.FreeContacts | None,
               walls: WallState | None, ledger: bool = False) -> State:
    """The state at step 0; with ``ledger`` an empty energy ledger (for a configuration with
    :attr:`Config.ledger`)."""
    return State(particles=particles, bonds=bonds, free=free, walls=walls,
                 step=jnp.asarray(0, jnp.int32), bad_step=jnp.asarray(-1, jnp.int32),
                 bad_cause=jnp.asarray(0, jnp.int32),
                 ledger=empty_ledger(particles.ref.dtype) if ledger else None)



def ramp_factor(step: Array, ramp_steps: Array) -> Array:
    """Linear ramp of prescribed velocities to their terminal value over ``ramp_steps``."""
    return jnp.clip((step + 1.0) / jnp.maximum(ramp_steps, 1.0), 0.0, 1.0)
