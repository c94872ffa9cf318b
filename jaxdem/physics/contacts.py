"""Pair kinematics and the linear point-contact law with Coulomb slip (thesis Eqs. 1–3).

Forces are the action of particle A (``i``) on particle B (``j``) with the unit normal ``n``
pointing from A to B; the normal force is a compression-positive magnitude (§1 of MODEL.md).
Vectors are tuples of component arrays (see :mod:`jaxdem.physics.geometry`).
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

from jaxdem.common.struct import pytree
from jaxdem.physics.geometry import (
    Vec,
    cross_wr,
    tangential,
    turn_shear,
    vadd,
    vdot,
    vnorm,
    vscale,
    vsub,
    vwhere,
)


@pytree
class PairKinematics:
    """Geometry and relative motion of m pairs: ``n`` unit normal A→B, ``gap`` [m]
    (δ_n > 0 open, < 0 overlap), ``ci``/``cj`` contact point relative to A and B, ``vn`` [m]
    normal relative velocity (opening positive), ``vt`` tangential relative velocity of B
    w.r.t. A at the contact point in the tangent basis, ``dw`` relative spin ω_B − ω_A."""

    n: Vec
    gap: Array
    ci: Vec
    cj: Vec
    vn: Array
    vt: Vec
    dw: object


def pair_kinematics(dx: Vec, ri: Array, rj: Array, vi: Vec, vj: Vec, wi, wj) -> PairKinematics:
    """PFC kinematics: contact point midway in the overlap (or gap), x_c = x_A + (R_A + δ_n/2) n;
    v_rel = (v_B + ω_B × (x_c − x_B)) − (v_A + ω_A × (x_c − x_A)). ``dx`` = x_B − x_A."""
    dist = vnorm(dx)
    inv = 1.0 / jnp.where(dist > 0, dist, 1.0)
    n = vscale(inv, dx)
    gap = dist - ri - rj
    ci = vscale(ri + 0.5 * gap, n)
    cj = vsub(ci, dx)
    vrel = vsub(vadd(vj, cross_wr(wj, cj)), vadd(vi, cross_wr(wi, ci)))
    dw = wj - wi if not isinstance(wi, tuple) else vsub(wj, wi)
    return PairKinematics(n=n, gap=gap, ci=ci, cj=cj, vn=vdot(vrel, n), vt=tangential(vrel, n),
                          dw=dw)


def point_contact(gap: Array, slip: Vec, shear_old: Vec, n: Vec, kn: Array, ks: Array,
                  mu: Array) -> tuple[Array, Vec]:
    """Eqs. 2–3: F_n = −K_n δ_n in overlap, no tension; ΔF_s = −K_s Δδ_s; |F_s| ≤ μ F_n.

    ``slip`` is the tangential relative displacement increment Δδ_s and ``shear_old`` the
    stored shear force on B, both in the tangent basis. Returns the normal force magnitude
    F_n [m] (compression positive) and the new shear force on B (tangent basis). An open
    contact carries nothing and forgets its shear history.
    """
    touching = gap < 0.0
    fn = jnp.where(touching, -kn * gap, 0.0)
    fs = vsub(turn_shear(shear_old, n), vscale(ks, slip))
    mag2 = vdot(fs, fs)
    limit = mu * fn
    scale = jnp.where(mag2 > limit * limit, limit * jnp.sqrt(1.0 / jnp.maximum(mag2, 1e-300)),
                      1.0)
    return fn, vwhere(touching, vscale(scale, fs), 0.0)


def bilateral_contact(gap: Array, slip: Vec, shear_old: Vec, n: Vec, kn: Array, ks: Array
                      ) -> tuple[Array, Vec]:
    """Eq. 2 without Eq. 3's limits: F_n = −K_n δ_n in overlap and in tension, ΔF_s = −K_s Δδ_s
    without slip. Not the thesis' law: the diagnostic variant for a bonded pair's point
    contact (:attr:`jaxdem.physics.materials.Material.bonded_contact`), so that the contact
    of an intact bond does not open.

    Args: as :func:`point_contact` (no friction). Returns (F_n [m], compression positive;
    the new shear force on B, tangent basis).
    """
    return -kn * gap, vsub(turn_shear(shear_old, n), vscale(ks, slip))


# The deepest overlap a contact may reach, as a fraction of the smaller radius of its pair (a
# particle's radius at a wall): beyond it the linear contact law no longer describes the
# contact, and a centre is about to cross a wall or another particle (which flips the contact
# normal). Scenes are refused (scene.build_scene) and runs stopped (loop.SimulationUnstable)
# where an overlap passes it.
MAX_OVERLAP = 0.5


def flag_deep(fn: Array, gap: Array, rmin: Array) -> Array:
    """The normal force ``fn`` set to the largest float where a contact overlaps by more than
    :data:`MAX_OVERLAP` × ``rmin``: its square overflows in the step's finiteness test of the
    forces, which stops the run at once (an elementwise select, the cheapest of the flags
    tried: docs/engine_notes.md, contacts). ``fn``, ``gap`` [m] and ``rmin`` [m] are [m]."""
    return jnp.where(gap < -MAX_OVERLAP * rmin, jnp.finfo(fn.dtype).max, fn)


def slip_loss(slip: Vec, shear_old: Vec, n: Vec, ks: Array, shear_new: Vec) -> Array:
    """Energy [J] each point contact dissipated in this step, from the shear increment
    ``slip`` and the stored shear forces before and after it (tangent basis; ``shear_new``
    the result of :func:`point_contact`): the work the increment did on the contact with the
    mean force, −½(F_s,old + F_s)·Δδ_s, less the change of the shear spring's energy,
    (|F_s|² − |F_s,old|²)/(2K_s). That is −F̄_s·Δδ_slip, Δδ_slip the part of the increment the
    spring did not take: zero while the contact sticks, the Coulomb slip work (Eq. 3) while
    it slides, and when the contact opens the shear energy it forgets (with the last work)."""
    old = turn_shear(shear_old, n)
    work = -0.5 * vdot(vadd(old, shear_new), slip)
    stored = (vdot(shear_new, shear_new) - vdot(old, old)) * 0.5 / jnp.where(ks > 0, ks, 1.0)
    return work - stored
