"""Pair kinematics and the linear point-contact law with Coulomb slip (thesis Eqs. 1–3).

Forces are the action of particle A (``i``) on particle B (``j``) with the unit normal ``n``
pointing from A to B; the normal force is a compression-positive magnitude (§1 of MODEL.md).
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

from jaxdem.geometry import cross_wr, dot, norm, to_plane
from jaxdem.struct import pytree


@pytree
class PairKinematics:
    """Geometry and relative motion of a pair: ``n`` [k, d] unit normal A→B, ``gap`` [k]
    (δ_n > 0 open, < 0 overlap), ``ci``/``cj`` [k, d] contact point relative to A and B,
    ``vn`` [k] normal relative velocity (opening positive), ``vt`` [k, d] tangential relative
    velocity of B w.r.t. A at the contact point, ``dw`` relative spin ω_B − ω_A."""

    n: Array
    gap: Array
    ci: Array
    cj: Array
    vn: Array
    vt: Array
    dw: Array


def pair_kinematics(dx: Array, ri: Array, rj: Array, vi: Array, vj: Array, wi: Array,
                    wj: Array) -> PairKinematics:
    """PFC kinematics: contact point midway in the overlap (or gap), x_c = x_A + (R_A + δ_n/2) n;
    v_rel = (v_B + ω_B × (x_c − x_B)) − (v_A + ω_A × (x_c − x_A)). ``dx`` = x_B − x_A."""
    dist = norm(dx)
    n = dx / jnp.where(dist > 0, dist, 1.0)[..., None]
    gap = dist - ri - rj
    ci = (ri + 0.5 * gap)[..., None] * n
    cj = ci - dx
    vrel = vj + cross_wr(wj, cj) - vi - cross_wr(wi, ci)
    vn = dot(vrel, n)
    vt = vrel - vn[..., None] * n
    return PairKinematics(n=n, gap=gap, ci=ci, cj=cj, vn=vn, vt=vt, dw=wj - wi)


def point_contact(gap: Array, slip: Array, shear_old: Array, n: Array, kn: Array, ks: Array,
                  mu: Array) -> tuple[Array, Array]:
    """Eqs. 2–3: F_n = −K_n δ_n in overlap, no tension; ΔF_s = −K_s Δδ_s; |F_s| ≤ μ F_n.

    ``slip`` is the tangential relative displacement increment Δδ_s [k, d]; ``shear_old`` the
    stored shear force on B, turned into the current contact plane. Returns the normal force
    magnitude F_n [k] (compression positive) and the new shear force on B [k, d]. An open
    contact carries nothing and forgets its shear history.
    """
    touching = gap < 0.0
    fn = jnp.where(touching, -kn * gap, 0.0)
    fs = to_plane(shear_old, n) - ks[..., None] * slip
    mag = norm(fs)
    limit = mu * fn
    scale = jnp.where(mag > limit, limit / jnp.where(mag > 0, mag, 1.0), 1.0)
    fs = jnp.where(touching[..., None], fs * scale[..., None], 0.0)
    return fn, fs
