"""The parallel bond with displacement softening (thesis Eqs. 4–9, 11, 40; MODEL.md §3–§10).

Bonds are a fixed-capacity list of pairs (i, j), built once at genesis; a broken bond keeps its
slot with ``break_step >= 0`` so breakage never changes array shapes. The point contact of a
bonded pair is evaluated here with its bond (it acts in parallel while the bond lives and alone
after it breaks), so the list of free contacts stays short.

Normal law in the tension-positive traction ``T = −F̄_n`` (MODEL.md §5, §6):

* elastic while the largest stretch δ_m ≤ δ̄_1 = σ̄_c/k̄_n: ``T = k̄_n A δ̄_n`` (Eq. 4);
* softening envelope (Eq. 6): ``T = A[σ̄_c − β k̄_n (δ̄_n − δ̄_1)]`` up to δ̄_2 = δ̄_1(1+β)/β
  (Eq. 8 with the σ̄_c/k̄_n correction, A01);
* unloading/reloading from (δ_m, T_m) on one line of stiffness α k̄_n A (A06, α = 1 default);
* failure (Eq. 7): δ̄_n + β̄ R̄|θ̄| ≥ δ̄_2 (edge stretch; β̄ the moment factor, A35) or
  |F̄_s|/A ≥ τ̄_c. β = ∞ is PFC's brittle parallel bond and compiles no softening branch.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxdem.common.struct import pytree
from jaxdem.physics.contacts import PairKinematics, bilateral_contact, point_contact
from jaxdem.physics.geometry import Vec, turn_shear, vadd, vdot, vnorm, vscale, vsub, vwhere

INTACT = -1
MODE_NONE, MODE_TENSION, MODE_SHEAR = 0, 1, 2


@pytree
class BondParams:
    """Per-bond constants [m] = number of bonds (all SI).

    ``i``, ``j`` particle indices (i < j); ``kn_c``, ``ks_c`` point-contact stiffness [N/m];
    ``kn_a`` = k̄_n A and ``ks_a`` = k̄_s A [N/m]; ``kn_i`` = k̄_n I [N·m]; ``ks_j`` = k̄_s J [N·m]
    (3D twist); ``area`` A [m²]; ``rbar`` R̄ [m]; ``d1`` δ̄_1 = σ̄_c/k̄_n [m]; ``tau_c`` τ̄_c [Pa].
    """

    i: Array
    j: Array
    kn_c: Array
    ks_c: Array
    kn_a: Array
    ks_a: Array
    kn_i: Array
    ks_j: Array
    area: Array
    rbar: Array
    d1: Array
    tau_c: Array


@pytree
class BondState:
    """Per-bond state; vectors are tuples of component arrays, each [m] (structure of
    arrays: the step then never stacks or concatenates computed columns).

    ``stretch`` δ̄_n and ``max_stretch`` δ_m [m] (frozen at breakage); bond ``shear`` F̄_s
    (N) in the tangent basis (1 component in 2D, along t = (−n_y, n_x); 3 in 3D); bending
    ``moment`` M̄ ([m] in 2D, a 3-tuple in 3D, N·m); ``twist`` M̄_t [m] (3D only, else None);
    ``contact_shear`` the point contact's shear force (tangent basis); the crack record:
    ``break_step`` (−1 intact), ``break_mode`` (1 tension, 2 shear), ``break_position``
    (d components) contact point at breakage relative to particle i's reference position (so the
    step needs no extra gather; :func:`jaxdem.engine.records.crack_catalog` gives absolute
    positions) and ``break_normal`` (d components) at breakage."""

    stretch: Array
    max_stretch: Array
    shear: Vec
    moment: object
    twist: Array | None
    contact_shear: Vec
    break_step: Array
    break_mode: Array
    break_position: Vec
    break_normal: Vec
    onset: Array | None = None


def init_bond_state(n_bonds: int, dim: int, dtype=jnp.float64,
                    edge_onset: bool = False) -> BondState:
    """Bonds installed unloaded (MODEL.md §4): zero stretch, force and moment; with
    ``edge_onset`` an ``onset`` column (+inf: softening not started) for :func:`bond_step`."""
    k = 1 if dim == 2 else 3
    z = jnp.zeros((n_bonds,), dtype)
    return BondState(
        stretch=z, max_stretch=z, shear=(z,) * k,
        moment=z if dim == 2 else (z,) * 3,
        twist=None if dim == 2 else z,
        contact_shear=(z,) * k,
        break_step=jnp.full((n_bonds,), INTACT, jnp.int32),
        break_mode=jnp.zeros((n_bonds,), jnp.int8),
        break_position=(z,) * dim, break_normal=(z,) * dim,
        onset=jnp.full((n_bonds,), jnp.inf, dtype) if edge_onset else None,
    )


def onset_stretch(bp: BondParams, bs: BondState) -> Array:
    """δ̄_1 of each bond [m]: σ̄_c/k̄_n, or with the edge onset (``bs.onset`` kept) the centre
    stretch at which the edge stretch first reached it, once it has (Eq. 5 with the bending
    term: F̄_n,max = A(σ̄_c − |M̄|R̄/I))."""
    if bs.onset is None:
        return bp.d1
    return jnp.where(jnp.isfinite(bs.onset), bs.onset, bp.d1)


def traction(stretch: Array, max_stretch: Array, d1: Array, kn_a: Array, inv_beta: Array,
             alpha: Array, softening: bool) -> Array:
    """Tension-positive bond traction T(δ̄_n, δ_m) (Eqs. 4–6 and the unloading rule A06).

    ``max_stretch`` must already include the current stretch. With ``softening=False``
    (β = ∞ for every bond) only the elastic line is compiled.
    """
    elastic = kn_a * stretch
    if not softening:
        return elastic
    width = d1 * inv_beta  # δ̄_2 − δ̄_1 = σ̄_c/(β k̄_n); 0 for β = ∞
    xi = jnp.clip((max_stretch - d1) / jnp.maximum(width, 1e-300), 0.0, 1.0)
    t_m = kn_a * d1 * (1.0 - xi)  # envelope at δ_m
    soft = t_m - alpha * kn_a * (max_stretch - stretch)
    return jnp.where(max_stretch <= d1, elastic, soft)


def break_stretch(d1: Array, inv_beta: Array, softening: bool) -> Array:
    """δ̄_c = δ̄_2 = (σ̄_c/k̄_n)(1+β)/β (Eq. 8, A01); δ̄_1 for β = ∞."""
    return d1 * (1.0 + inv_beta) if softening else d1


def damage(bp: BondParams, bs: BondState, inv_beta: Array) -> Array:
    """Degree of softening ξ = (δ_m − δ̄_1)/(δ̄_2 − δ̄_1), clipped to [0, 1] (Eq. 14, A09)."""
    d1 = onset_stretch(bp, bs)
    width = d1 * inv_beta
    return jnp.where(width > 0, jnp.clip((bs.max_stretch - d1) / jnp.maximum(width, 1e-300),
                                         0.0, 1.0), 0.0)


def is_softened(bp: BondParams, bs: BondState, inv_beta: Array) -> Array:
    """Bonds that ever entered softening, δ_m > δ̄_1 with finite β (N_d counts these, A10); a
    brittle bond (β = ∞) never softens, even when its breaking step overshoots δ̄_1. With the
    edge onset: the bonds whose edge stretch has reached δ̄_1."""
    if bs.onset is not None:
        return jnp.isfinite(bs.onset) & (inv_beta > 0)
    return (bs.max_stretch > bp.d1) & (inv_beta > 0)


def is_broken(bs: BondState) -> Array:
    return bs.break_step >= 0


def bond_step(bp: BondParams, bs: BondState, kin: PairKinematics, dt: Array, step: Array,
              position_i: Vec, inv_beta: Array, alpha: Array, mu: Array, moment_factor: Array,
              softening: bool, edge_onset: bool = False, bilateral: bool = False
              ) -> tuple[BondState, Array, Vec, object]:
    """Advance every bond one step; return (state, normal force on B along n, tangential
    force on B in the tangent basis, bond moment on B).

    Order (MODEL.md §7): kinematics → δ_m → T, F̄_s, M̄ (Eq. 4) → failure test (Eq. 7) →
    forces of a bond failing in this step are zeroed before they are applied. The point
    contact of the pair (Eqs. 2–3) is included in both force parts. The moment on A is the
    negative of the returned bond moment; the moments of the forces about the particle
    centres are added by the caller.

    ``edge_onset`` (static; MODEL.md A04's variant, PFC's stress check; needs the state's
    ``onset`` column, :func:`init_bond_state`): softening starts when the edge stretch
    δ̄_n + β̄R̄|θ̄| first reaches δ̄_1 (the bond's tension σ̄ = F̄/A + |M̄|R̄/I reaches σ̄_c);
    the centre stretch then, δ_on (clipped to [1e-6, 1] δ̄_1), replaces δ̄_1 in Eq. 6: the
    envelope falls from k̄_nAδ_on with slope βk̄_nA to zero at δ_on(1+β)/β, where the bond
    also fails; Eq. 7 still applies. Without bending both onsets are the same law.

    ``bilateral`` (static; not the thesis' law, a diagnostic): while the bond is intact its
    point contact acts in tension too and does not slip
    (:func:`jaxdem.physics.contacts.bilateral_contact`); once broken, Eqs. 2–3.
    """
    intact = bs.break_step < 0
    n = kin.n
    dim = len(n)
    slip = vscale(dt, kin.vt)
    stretch = jnp.where(intact, bs.stretch + kin.vn * dt, bs.stretch)
    shear = vsub(turn_shear(bs.shear, n), vscale(bp.ks_a, slip))
    if dim == 2:
        moment = bs.moment - bp.kn_i * kin.dw * dt
        twist = None
        theta = jnp.abs(moment) / bp.kn_i
    else:
        dwn = vdot(kin.dw, n)
        bend = vsub(kin.dw, vscale(dwn, n))
        moment = vsub(turn_shear(bs.moment, n), vscale(bp.kn_i * dt, bend))
        twist = bs.twist - bp.ks_j * dwn * dt
        theta = vnorm(moment) / bp.kn_i
    edge = stretch + moment_factor * bp.rbar * theta
    d1 = bp.d1
    onset = bs.onset
    if edge_onset:
        # softening starts when the edge stretch reaches δ̄_1; from there Eq. 6 runs in the
        # centre stretch from the force at onset (δ_m restarts there: T stays continuous)
        starts = intact & ~jnp.isfinite(onset) & (edge >= d1) & (inv_beta > 0)
        onset = jnp.where(starts, jnp.clip(stretch, 1e-6 * d1, d1), onset)
        d1 = jnp.where(jnp.isfinite(onset), onset, d1)
        base = jnp.where(starts, jnp.minimum(stretch, d1), bs.max_stretch)
    else:
        base = bs.max_stretch
    max_stretch = jnp.where(intact, jnp.maximum(base, stretch), bs.max_stretch)
    t = traction(stretch, max_stretch, d1, bp.kn_a, inv_beta, alpha, softening)
    fail_t = edge >= break_stretch(bp.d1, inv_beta, softening)
    if edge_onset:  # or its softened envelope is spent (T_m = 0)
        fail_t = fail_t | (jnp.isfinite(onset) & (max_stretch >= break_stretch(d1, inv_beta,
                                                                               softening)))
    fail_s = vdot(shear, shear) >= (bp.tau_c * bp.area) ** 2
    breaking = intact & (fail_t | fail_s)
    alive = intact & ~breaking
    t = jnp.where(alive, t, 0.0)
    shear = vwhere(alive, shear, 0.0)
    if dim == 2:
        moment = jnp.where(alive, moment, 0.0)
    else:
        moment = vwhere(alive, moment, 0.0)
        twist = jnp.where(alive, twist, 0.0)

    fn, fc_s = point_contact(kin.gap, slip, bs.contact_shear, n, bp.kn_c, bp.ks_c, mu)
    if bilateral:
        fn_b, fs_b = bilateral_contact(kin.gap, slip, bs.contact_shear, n, bp.kn_c, bp.ks_c)
        fn = jnp.where(alive, fn_b, fn)
        fc_s = vwhere(alive, fs_b, fc_s)
    f_normal = fn - t
    f_tangent = vadd(shear, fc_s)
    bond_moment = moment if dim == 2 else vadd(moment, vscale(twist, n))

    new = bs.set(stretch=stretch, max_stretch=max_stretch, shear=shear, moment=moment,
                 twist=twist, contact_shear=fc_s, onset=onset)

    def record_cracks(b: BondState) -> BondState:
        mode = jnp.where(fail_t, MODE_TENSION, MODE_SHEAR).astype(jnp.int8)
        return b.set(
            break_step=jnp.where(breaking, step, b.break_step),
            break_mode=jnp.where(breaking, mode, b.break_mode),
            break_position=vwhere(breaking, vadd(position_i, kin.ci), b.break_position),
            break_normal=vwhere(breaking, n, b.break_normal))

    # the crack record is written only in steps where some bond breaks
    new = jax.lax.cond(jnp.any(breaking), record_cracks, lambda b: b, new)
    return new, f_normal, f_tangent, bond_moment


def normal_work(bp: BondParams, bs: BondState, inv_beta: Array, alpha: Array) -> Array:
    """Work done on each bond's normal spring to its current (or breaking) state [J].

    Envelope work to δ_m minus what unloading to δ̄_n gave back. For a broken bond this is the
    energy its breakage released (Eq. 40 plus the stored T²/(2αk), MODEL.md §10).
    """
    k = bp.kn_a
    d1 = onset_stretch(bp, bs)
    dm = bs.max_stretch
    un = bs.stretch
    t_peak = k * d1
    soft = dm > d1
    xi = damage(bp, bs, inv_beta)
    t_m = t_peak * (1.0 - xi)
    d2 = d1 * (1.0 + inv_beta)
    w_env = jnp.where(soft, 0.5 * t_peak * d1 + 0.5 * (t_peak + t_m) * (jnp.minimum(dm, d2) - d1),
                      0.5 * k * un**2)
    t_now = t_m - alpha * k * (dm - un)
    w_back = (t_m**2 - t_now**2) / (2.0 * alpha * k)
    return jnp.where(soft, w_env - w_back, w_env)


def dissipated_energy(bp: BondParams, bs: BondState, inv_beta: Array, alpha: Array) -> Array:
    """Energy dissipated per bond [J]: Eq. 40 for intact bonds (zero before softening) and the
    whole normal work for broken ones ("all the stored elastic energy is released")."""
    k = bp.kn_a
    xi = damage(bp, bs, inv_beta)
    d1 = onset_stretch(bp, bs)
    t_m = k * d1 * (1.0 - xi)
    w = normal_work(bp, bs, inv_beta, alpha)
    t_now = t_m - alpha * k * (bs.max_stretch - bs.stretch)
    stored = jnp.where(bs.max_stretch > d1, t_now**2 / (2.0 * alpha * k),
                       0.5 * k * bs.stretch**2)
    return jnp.where(is_broken(bs), w, w - stored)


def strain_energy(bp: BondParams, bs: BondState, inv_beta: Array, alpha: Array,
                  softening: bool) -> Array:
    """Elastic energy stored in intact bonds [J]: normal, shear, bending (and twist)."""
    d1 = onset_stretch(bp, bs)
    t = traction(bs.stretch, bs.max_stretch, d1, bp.kn_a, inv_beta, alpha, softening)
    kn_eff = jnp.where(bs.max_stretch > d1, alpha * bp.kn_a, bp.kn_a)
    e = 0.5 * t**2 / kn_eff + 0.5 * vdot(bs.shear, bs.shear) / bp.ks_a
    m2 = vdot(bs.moment, bs.moment) if isinstance(bs.moment, tuple) else bs.moment**2
    e = e + 0.5 * m2 / bp.kn_i
    if bs.twist is not None:
        e = e + 0.5 * bs.twist**2 / jnp.where(bp.ks_j > 0, bp.ks_j, 1.0)
    return jnp.where(is_broken(bs), 0.0, e)


def triangle_energy(sigma_c: np.ndarray, area: np.ndarray, kn_bar: np.ndarray,
                    beta: float) -> np.ndarray:
    """E_oAB = σ̄_c² A (1+β)/(2 k̄_n β): the nominal energy of one bond breakage (§9)."""
    factor = 1.0 if np.isinf(beta) else (1.0 + beta) / beta
    return sigma_c**2 * area * factor / (2.0 * kn_bar)


def break_release(bp: BondParams, old: BondState, new: BondState, kin: PairKinematics,
                  dt: Array) -> Array:
    """Shear, bending (and twist) energy [J] released by each bond that broke in this step
    (zero for the others): what breakage releases beside the normal work of Eq. 40
    (:func:`dissipated_energy` leaves these terms out, MODEL.md A13). For each spring, the
    energy it held before the step, F²/(2k), plus the work of this step's increment with the
    mean of the old force and the zero it is set to, −½F·Δ (as :func:`jaxdem.physics.contacts.
    slip_loss` counts a contact). ``old``/``new`` the states before and after the step,
    ``kin`` and ``dt`` as given to :func:`bond_step`."""
    breaking = (old.break_step < 0) & (new.break_step >= 0)
    n = kin.n
    shear = turn_shear(old.shear, n)
    e = 0.5 * vdot(shear, shear) / bp.ks_a - 0.5 * dt * vdot(shear, kin.vt)
    if len(n) == 2:
        e = e + 0.5 * old.moment**2 / bp.kn_i - 0.5 * dt * old.moment * kin.dw
    else:
        dwn = vdot(kin.dw, n)
        bend = vsub(kin.dw, vscale(dwn, n))
        moment = turn_shear(old.moment, n)
        e = e + 0.5 * vdot(moment, moment) / bp.kn_i - 0.5 * dt * vdot(moment, bend)
        e = e + (0.5 * old.twist**2 / jnp.where(bp.ks_j > 0, bp.ks_j, 1.0)
                 - 0.5 * dt * old.twist * dwn)
    return jnp.where(breaking, e, 0.0)
