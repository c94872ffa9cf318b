"""What a scene records every ``record_every`` steps, chosen at trace time.

Only the names a scene asks for are computed. :data:`REGISTRY` holds one :class:`Record` per
name: its function ``(config, params, state) -> array``, unit and description
(:data:`RECORDS`, name → description, is derived from it).

Energy balance. The records ``wall_work``, ``driver_work``, ``damping_work``,
``friction_work`` and ``bond_break_energy`` read sums the step keeps in the state's energy
ledger (:class:`jaxdem.engine.state.Ledger`), only in scenes that record one of them (the others
compute none of their terms). With ``kinetic_energy_step``, ``strain_energy`` and
``bond_dissipation`` they close the balance of a run from its start:

    wall_work + driver_work = Δkinetic_energy_step + Δstrain_energy + damping_work
                              + friction_work + bond_dissipation + bond_break_energy

(:func:`energy_balance`; MODEL.md §11's U_t = Σ F·Δx of the loading walls and U_s, with
Eq. 40 for the bonds): exactly for linear springs (the central-difference identities), to
the integration error where contacts open and close and bonds break (a measured residual:
docs/engine_notes.md, records).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxdem.engine.state import LEDGER_RECORDS, Config, Params, State
from jaxdem.physics import bonds as bondlaw
from jaxdem.physics.geometry import comps, norm, shear_vector, stack
from jaxdem.physics.walls import wall_geometry


def particle_kinetic_energy(p) -> Array:
    """Translational + rotational kinetic energy [J] of particles ``p``: ½Σ m v² + ½Σ I ω²
    (inertial masses, the half-step velocities the state holds)."""
    e = 0.5 * jnp.sum(p.mass * jnp.sum(p.vel**2, -1))
    w2 = p.angvel**2 if p.angvel.ndim == 1 else jnp.sum(p.angvel**2, -1)
    return e + 0.5 * jnp.sum(p.inertia * w2)


def kinetic_energy(prm: Params, st: State) -> Array:
    """Translational + rotational kinetic energy [J] (inertial masses)."""
    return particle_kinetic_energy(st.particles)


def kinetic_energy_step(prm: Params, st: State) -> Array:
    """Kinetic energy [J] as the central differences balance it against :func:`strain_energy`
    (the configuration of the last step's forces): ½Σ m v₊·(v₊ − F Δt/m), with v₊ the
    half-step velocity the step produced and F its contact forces (rotations alike); without
    damping ½Σ m v₋·v₊. The sum of this and the strain energy of linear springs is the
    invariant of the central-difference scheme (½ v₋ᵀMv₊ + ½ xᵀKx), conserved exactly; the
    half-step :func:`kinetic_energy` with it oscillates by O(ωΔt)."""
    p = st.particles
    dt = prm.dt
    e = 0.5 * jnp.sum(p.mass * jnp.sum(p.vel**2, -1)) - 0.5 * dt * jnp.sum(p.force * p.vel)
    w2 = p.angvel**2 if p.angvel.ndim == 1 else jnp.sum(p.angvel**2, -1)
    return e + 0.5 * jnp.sum(p.inertia * w2) - 0.5 * dt * jnp.sum(p.moment * p.angvel)


def _contact_energy(gap: Array, shear: tuple, kn: Array, ks: Array) -> Array:
    """Σ F_n²/(2K_n) + |F_s|²/(2K_s) with ``shear`` the components in the tangent basis."""
    over = jnp.maximum(-gap, 0.0)
    return jnp.sum(0.5 * kn * over**2 + 0.5 * sum(c * c for c in shear) / ks)


def strain_energy(cfg: Config, prm: Params, st: State) -> Array:
    """Elastic energy stored in bonds, point contacts (bonded and free) and walls [J], in the
    configuration at which the last step computed its forces (that of the bond state and the
    shear histories: positions and walls one step back, x − vΔt; a servo cylinder's radius as
    it is now); before the first step, the initial one."""
    p = st.particles
    bp = prm.bonds
    e = jnp.sum(bondlaw.strain_energy(bp, st.bonds, prm.inv_beta, prm.unload_alpha,
                                      cfg.softening))
    back = jnp.where(st.step > 0, prm.dt, 0.0)
    disp = p.disp - back * p.vel
    dx = prm.bond_ref + (disp[bp.j] - disp[bp.i]).T
    gap = jnp.sqrt(jnp.sum(dx**2, 0)) - p.radius[bp.i] - p.radius[bp.j]
    e = e + _contact_energy(gap, st.bonds.contact_shear, bp.kn_c, bp.ks_c)
    x = p.ref + disp
    n = x.shape[0]
    if st.free is not None:
        i, j = st.free.pairs[:, 0], st.free.pairs[:, 1]
        live = i < n
        i0, j0 = jnp.where(live, i, 0), jnp.where(live, j, 0)
        g = jnp.where(live, norm(x[j0] - x[i0]) - p.radius[i0] - p.radius[j0], 1.0)
        kn = 0.5 * (prm.kn_self[i0] + prm.kn_self[j0])
        ks = 0.5 * (prm.ks_self[i0] + prm.ks_self[j0])
        e = e + _contact_energy(g, st.free.shear, kn, ks)
    walls = st.walls.set(disp=st.walls.disp - back * st.walls.vel) if cfg.walls else None
    for k, spec in enumerate(cfg.walls):
        g, _ = wall_geometry(spec, k, prm.walls, walls, comps(x), p.radius)
        f = prm.walls.kn_factor[k]
        e = e + _contact_energy(g, st.walls.shear[k], f * prm.kn_self, f * prm.ks_self)
    return e


def bond_counts(prm: Params, st: State) -> Array:
    """[3] int: bonds softening now (intact, δ_m > δ̄_1), ever softened N_d, broken N_b."""
    soft = bondlaw.is_softened(prm.bonds, st.bonds, prm.inv_beta)
    broken = bondlaw.is_broken(st.bonds)
    return jnp.stack([jnp.sum(soft & ~broken), jnp.sum(soft), jnp.sum(broken)]).astype(jnp.int32)


def dissipated_bond_energy(prm: Params, st: State) -> Array:
    """Energy dissipated by bond softening and breakage (Eq. 40, summed) [J]."""
    return jnp.sum(bondlaw.dissipated_energy(prm.bonds, st.bonds, prm.inv_beta,
                                             prm.unload_alpha))


@dataclasses.dataclass(frozen=True)
class Record:
    """One recordable quantity: ``fn(cfg, prm, st) -> Array``, its ``unit`` (SI; "" for a
    count or a number) and a ``description`` (with the shape beyond the record axis)."""

    fn: Callable[[Config, Params, State], Array]
    unit: str
    description: str


def _ledger(field: str) -> Callable[[Config, Params, State], Array]:
    return lambda cfg, prm, st: getattr(st.ledger, field)


def _moment_max(cfg: Config, prm: Params, st: State) -> Array:
    m = st.particles.moment
    return jnp.max(jnp.abs(m) if m.ndim == 1 else norm(m))


# The records a scene may ask for (``Config.records``), by name.
REGISTRY: dict[str, Record] = {
    "step": Record(lambda cfg, prm, st: st.step, "", "step number"),
    "wall_force": Record(lambda cfg, prm, st: st.walls.force, "N",
                         "force of the particles on each wall, [w, d]"),
    "wall_load": Record(lambda cfg, prm, st: st.walls.load, "N",
                        "compressive normal load on each wall, [w]"),
    "wall_position": Record(lambda cfg, prm, st: st.walls.origin + st.walls.disp, "m",
                            "reference point of each wall, [w, d]"),
    "wall_radius": Record(lambda cfg, prm, st: st.walls.radius, "m",
                          "radius of each cylindrical wall, [w]"),
    "kinetic_energy": Record(lambda cfg, prm, st: kinetic_energy(prm, st), "J",
                             "kinetic energy (half-step velocities)"),
    "kinetic_energy_step": Record(lambda cfg, prm, st: kinetic_energy_step(prm, st), "J",
                                  "kinetic energy at the configuration of strain_energy, "
                                  "½Σ m v₊·(v₊ − FΔt/m) (the central-difference pair of "
                                  "strain_energy in the energy balance)"),
    "strain_energy": Record(strain_energy, "J",
                            "elastic energy in bonds, contacts and walls"),
    "bond_counts": Record(lambda cfg, prm, st: bond_counts(prm, st), "",
                          "softening now, ever softened (N_d), broken (N_b), [3]"),
    "bond_dissipation": Record(lambda cfg, prm, st: dissipated_bond_energy(prm, st), "J",
                               "energy dissipated by bonds (Eq. 40)"),
    "max_speed": Record(lambda cfg, prm, st: jnp.max(norm(st.particles.vel)), "m/s",
                        "largest particle speed"),
    "particle_moment_max": Record(_moment_max, "N·m",
                                  "largest particle moment magnitude"),
    "probe_disp": Record(lambda cfg, prm, st: jnp.einsum("gnd,nd->g", prm.probes,
                                                         st.particles.disp), "m",
                         "Σ_i w_gi · u_i for each probe g of the scene (displacements), [g]"),
    "probe_force": Record(lambda cfg, prm, st: jnp.einsum("gnd,nd->g", prm.probes,
                                                          st.particles.force), "N",
                          "Σ_i w_gi · F_i for each probe g (contact forces; grip reactions), "
                          "[g]"),
    "wall_work": Record(_ledger("wall_work"), "J",
                        "work done by the walls on the particles since the start, Σ F·Δx of "
                        "the walls (U_t of MODEL.md §11, Eq. 44)"),
    "driver_work": Record(_ledger("driver_work"), "J",
                          "work done by the drivers of prescribed velocity components (grips, "
                          "supports) since the start"),
    "damping_work": Record(_ledger("damping_work"), "J",
                           "energy removed by local damping since the start, Σ −F_d·v̄ Δt"),
    "friction_work": Record(_ledger("friction_work"), "J",
                            "energy dissipated by Coulomb slip at point contacts (Eq. 3; "
                            "bonded pairs, free contacts, walls) since the start, with the "
                            "shear energy dropped when a contact opens"),
    "bond_break_energy": Record(_ledger("break_energy"), "J",
                                "shear, bending and twist energy the bonds held when they "
                                "broke (released at breakage; not in Eq. 40, MODEL.md A13)"),
}

# name -> description with its unit, derived from the registry
RECORDS: dict[str, str] = {name: f"{r.description} [{r.unit}]" if r.unit else r.description
                           for name, r in REGISTRY.items()}

BALANCE_RECORDS = ("kinetic_energy_step", "strain_energy", "bond_dissipation", *LEDGER_RECORDS)


def energy_balance(rec: dict[str, np.ndarray], initial: float = 0.0) -> dict[str, np.ndarray]:
    """The energy balance of recorded runs (records :data:`BALANCE_RECORDS`): ``input`` =
    wall + driver work + ``initial`` (the kinetic and strain energy at the start [J]),
    ``stored`` = kinetic (:func:`kinetic_energy_step`) + strain energy, ``dissipated`` =
    damping + friction + bond dissipation (Eq. 40) + bond break energy, and ``residual`` =
    input − stored − dissipated, all [J] over the records."""
    missing = [k for k in BALANCE_RECORDS if k not in rec]
    if missing:
        raise ValueError(f"the energy balance needs the records {missing}")
    inp = rec["wall_work"] + rec["driver_work"] + initial
    stored = rec["kinetic_energy_step"] + rec["strain_energy"]
    lost = (rec["damping_work"] + rec["friction_work"] + rec["bond_dissipation"]
            + rec["bond_break_energy"])
    return dict(input=inp, stored=stored, dissipated=lost, residual=inp - stored - lost)


def make_record_fn(cfg: Config) -> Callable[[Params, State], dict[str, Array]]:
    """The recording function of a configuration: computes only ``cfg.records``
    (:data:`REGISTRY`), in their order."""
    unknown = set(cfg.records) - set(REGISTRY)
    if unknown:
        raise ValueError(f"unknown record names {sorted(unknown)}; allowed: {sorted(REGISTRY)}")
    fns = [(name, REGISTRY[name].fn) for name in cfg.records]

    def record(prm: Params, st: State) -> dict[str, Array]:
        return {name: fn(cfg, prm, st) for name, fn in fns}

    return record


def bond_normals(prm: Params, st: State) -> Array:
    """Current unit normals of the bonded pairs, [m, d]."""
    p = st.particles
    dx = (prm.bond_ref + (p.disp[prm.bonds.j] - p.disp[prm.bonds.i]).T).T
    return dx / norm(dx)[:, None]


def bond_shear_vectors(prm: Params, st: State) -> tuple[Array, Array]:
    """Bond shear force F̄_s and point-contact shear force as global vectors [m, d]."""
    n = tuple(bond_normals(prm, st).T)
    b = st.bonds
    return stack(shear_vector(b.shear, n)), stack(shear_vector(b.contact_shear, n))


def crack_catalog(prm: Params, st: State) -> dict[str, np.ndarray]:
    """The micro-cracks (broken bonds) so far, as numpy arrays ordered by break step:
    ``bond`` index, ``step``, ``mode`` (1 tension, 2 shear), ``position`` [c, d] contact point
    at breakage, ``normal`` [c, d] bond normal at breakage, ``rbar`` bond radius, ``damage`` ξ
    at breakage, ``energy`` released [J] (Eq. 40 plus the stored normal energy)."""
    b = st.bonds
    broken = np.asarray(b.break_step) >= 0
    idx = np.nonzero(broken)[0]
    order = np.argsort(np.asarray(b.break_step)[idx], kind="stable")
    idx = idx[order]
    ref_i = np.asarray(st.particles.ref)[np.asarray(prm.bonds.i)[idx]]
    xi = np.asarray(bondlaw.damage(prm.bonds, b, prm.inv_beta))[idx]
    energy = np.asarray(bondlaw.dissipated_energy(prm.bonds, b, prm.inv_beta,
                                                  prm.unload_alpha))[idx]
    return dict(bond=idx, step=np.asarray(b.break_step)[idx],
                mode=np.asarray(b.break_mode)[idx],
                position=ref_i + np.stack([np.asarray(c) for c in b.break_position], 1)[idx],
                normal=np.stack([np.asarray(c) for c in b.break_normal], 1)[idx],
                rbar=np.asarray(prm.bonds.rbar)[idx], damage=xi, energy=energy)


def crack_variables(cat: dict[str, np.ndarray]) -> dict[str, tuple]:
    """The crack catalog of :func:`crack_catalog` as xarray variables over ``crack``."""
    return {
        "crack_step": ("crack", cat["step"].astype(np.int64)),
        "crack_mode": ("crack", cat["mode"].astype(np.int8),
                       {"long_name": "1 tension, 2 shear"}),
        "crack_position": (("crack", "axis"), cat["position"], {"units": "m"}),
        "crack_normal": (("crack", "axis"), cat["normal"]),
        "crack_rbar": ("crack", cat["rbar"], {"units": "m"}),
        "crack_damage": ("crack", cat["damage"]),
        "crack_energy": ("crack", cat["energy"], {"units": "J"}),
    }
