"""Dimension-generic vector helpers: one code path for 2D (disks) and 3D (spheres).

In 2D an angular quantity (angular velocity, moment) is the scalar z-component, shape ``[n]``;
in 3D it is a vector, shape ``[n, 3]``. The dimension is read from the static array shapes.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array


def dot(a: Array, b: Array) -> Array:
    """Row-wise dot product of ``[..., d]`` arrays."""
    return jnp.sum(a * b, axis=-1)


def norm(a: Array) -> Array:
    """Row-wise Euclidean norm."""
    return jnp.sqrt(dot(a, a))


def cross_wr(w: Array, r: Array) -> Array:
    """Velocity ``w × r`` of a point at offset ``r`` of a body spinning at ``w``."""
    if r.shape[-1] == 2:
        return jnp.stack([-w * r[..., 1], w * r[..., 0]], axis=-1)
    return jnp.cross(w, r)


def cross_rf(r: Array, f: Array) -> Array:
    """Moment ``r × f`` of a force ``f`` at offset ``r`` (scalar in 2D, vector in 3D)."""
    if r.shape[-1] == 2:
        return r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]
    return jnp.cross(r, f)


def ang_norm(m: Array) -> Array:
    """Magnitude of an angular quantity (|m| in 2D, vector norm in 3D)."""
    return jnp.abs(m) if m.ndim == 1 else norm(m)


def to_plane(v: Array, n: Array) -> Array:
    """Rotate a stored vector into the plane normal to the current unit normal ``n``.

    The component along ``n`` is removed and the length restored, which is the usual DEM
    update of incremental shear forces and bending moments when the contact frame turns.
    """
    vt = v - dot(v, n)[..., None] * n
    old = norm(v)
    new = norm(vt)
    scale = jnp.where(new > 0, old / jnp.where(new > 0, new, 1.0), 0.0)
    return vt * scale[..., None]
