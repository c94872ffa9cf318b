"""Dimension-generic vector helpers: one code path for 2D (disks) and 3D (spheres).

Per-pair vectors inside the force kernels are tuples of component arrays ``(x, y[, z])``,
each of shape ``[m]`` (structure of arrays): XLA then fuses every operation elementwise over
contiguous arrays, which on a CPU is several times faster than reducing over a trailing axis
of length 2 or 3. An angular quantity (spin, moment) is a single array ``[m]`` in 2D (its
z-component) and a 3-tuple in 3D.

Tangential (shear) quantities are kept in the contact's tangent basis: in 2D one component
along t = (−n_y, n_x), which turns with the contact by construction (as PFC2D does); in 3D
the full in-plane vector, turned into the current contact plane each step.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

Vec = tuple  # tuple of component arrays


def comps(a: Array) -> Vec:
    """``[m, d]`` array → tuple of d component arrays."""
    return tuple(a[..., k] for k in range(a.shape[-1]))


def stack(v: Vec) -> Array:
    """Tuple of components → ``[m, d]`` array."""
    return jnp.stack(v, axis=-1)


def vdot(a: Vec, b: Vec) -> Array:
    out = a[0] * b[0]
    for x, y in zip(a[1:], b[1:], strict=True):
        out = out + x * y
    return out


def vnorm(a: Vec) -> Array:
    return jnp.sqrt(vdot(a, a))


def vadd(a: Vec, b: Vec) -> Vec:
    return tuple(x + y for x, y in zip(a, b, strict=True))


def vsub(a: Vec, b: Vec) -> Vec:
    return tuple(x - y for x, y in zip(a, b, strict=True))


def vscale(s: Array, a: Vec) -> Vec:
    return tuple(s * x for x in a)


def vwhere(c: Array, a: Vec, b: Vec | float) -> Vec:
    if not isinstance(b, tuple):
        b = (b,) * len(a)
    return tuple(jnp.where(c, x, y) for x, y in zip(a, b, strict=True))


def cross_wr(w, r: Vec) -> Vec:
    """Velocity ``w × r`` of a point at offset ``r`` on a body spinning at ``w``."""
    if len(r) == 2:
        return (-w * r[1], w * r[0])
    return (w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0])


def cross_rf(r: Vec, f: Vec):
    """Moment ``r × f`` (an array in 2D, a 3-tuple in 3D)."""
    if len(r) == 2:
        return r[0] * f[1] - r[1] * f[0]
    return (r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0])


def tangential(v: Vec, n: Vec) -> Vec:
    """Tangential part of ``v`` in the tangent basis: (v·t,) in 2D; v − (v·n)n in 3D."""
    if len(n) == 2:
        return (n[0] * v[1] - n[1] * v[0],)
    return vsub(v, vscale(vdot(v, n), n))


def turn_shear(s: Vec, n: Vec) -> Vec:
    """Turn a stored tangential vector into the current contact plane (identity in 2D, where
    the basis turns with the contact); in 3D the normal component is removed and the length
    kept."""
    if len(n) == 2:
        return s
    vt = vsub(s, vscale(vdot(s, n), n))
    old2 = vdot(s, s)
    new2 = vdot(vt, vt)
    return vscale(jnp.sqrt(old2 / jnp.maximum(new2, 1e-300)) * (new2 > 0), vt)


def normal_cross(n: Vec, s: Vec):
    """n × (global vector of the tangential quantity ``s``): ``s`` itself in 2D (n × t = 1),
    the cross product in 3D. The moment of a contact force f = F_n n + F_s about a particle
    centre at −a n from the contact point is a (n × F_s), whatever F_n is."""
    if len(n) == 2:
        return s[0]
    return cross_rf(n, s)


def shear_vector(s: Vec, n: Vec) -> Vec:
    """A tangential quantity as a global vector (2D: s·t with t = (−n_y, n_x))."""
    if len(n) == 2:
        return (-n[1] * s[0], n[0] * s[0])
    return s


# --- row-layout helpers ([m, d] arrays) for host-side and non-hot code -------------------

def dot(a: Array, b: Array) -> Array:
    """Row-wise dot product of ``[..., d]`` arrays."""
    return jnp.sum(a * b, axis=-1)


def norm(a: Array) -> Array:
    """Row-wise Euclidean norm."""
    return jnp.sqrt(dot(a, a))
