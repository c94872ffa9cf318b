"""Particle state: disks (2D, unit thickness t = 1 m) and spheres (3D).

Positions are kept as a reference plus a displacement, ``x = ref + disp``, so that the small
increments of a quasi-static test survive in float32 (a particle at 0.1 m moving 2 nm a step
does not move at all in float32 if the position itself is integrated).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxdem.common.struct import pytree
from jaxdem.common.validation import check_finite, check_range
from jaxdem.physics.materials import check_radii


@pytree
class Particles:
    """State of n particles in d dimensions (SI).

    ``ref``, ``disp``, ``vel`` [n, d]; ``angvel`` [n] (2D) or [n, 3] (3D); ``radius``,
    ``mass`` (inertial, possibly density-scaled), ``inertia`` [n]; ``force`` [n, d] and
    ``moment`` (shape of ``angvel``) from the last step; kinematic constraints: ``fixed`` [n, d]
    (translational component prescribed), ``fixed_rot`` [n] (rotation held at zero) and
    ``prescribed_vel`` [n, d], the terminal velocity of prescribed components (ramped by the
    scene's loading ramp; zero for a fixed particle).
    """

    ref: Array
    disp: Array
    vel: Array
    angvel: Array
    radius: Array
    mass: Array
    inertia: Array
    force: Array
    moment: Array
    fixed: Array
    fixed_rot: Array
    prescribed_vel: Array

    @property
    def position(self) -> Array:
        return self.ref + self.disp

    @property
    def dim(self) -> int:
        return self.ref.shape[-1]


def disk_mass(radius: np.ndarray, density: float, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Mass and moment of inertia: 2D disk ρπR²t, ½mR² (t = 1 m); 3D sphere ρ4πR³/3, ⅖mR²."""
    r = np.asarray(radius, np.float64)
    if dim == 2:
        m = density * np.pi * r**2
        return m, 0.5 * m * r**2
    m = density * 4.0 / 3.0 * np.pi * r**3
    return m, 0.4 * m * r**2


def make_particles(position: np.ndarray, radius: np.ndarray, density: float = 2630.0,
                   velocity: np.ndarray | None = None, dtype=jnp.float64) -> Particles:
    """Particles at rest (or with ``velocity``), free to move; inputs checked before compute."""
    pos = np.asarray(position, np.float64)
    if pos.ndim != 2 or pos.shape[1] not in (2, 3):
        raise ValueError(f"position must have shape [n, 2] or [n, 3], got {pos.shape}")
    check_finite("position", pos)
    rad = np.asarray(radius, np.float64)
    if rad.shape != (pos.shape[0],):
        raise ValueError(f"radius must have shape [{pos.shape[0]}], got {rad.shape}")
    check_radii(rad)
    check_range("density", density, 0.0, np.inf, low_open=True)
    n, d = pos.shape
    mass, inertia = disk_mass(rad, density, d)
    vel = np.zeros((n, d)) if velocity is None else np.asarray(velocity, np.float64)
    check_finite("velocity", vel)
    ang = np.zeros((n,)) if d == 2 else np.zeros((n, 3))
    f = lambda a: jnp.asarray(a, dtype)  # noqa: E731
    return Particles(
        ref=f(pos), disp=f(np.zeros_like(pos)), vel=f(vel), angvel=f(ang), radius=f(rad),
        mass=f(mass), inertia=f(inertia), force=f(np.zeros_like(pos)), moment=f(ang),
        fixed=jnp.zeros((n, d), bool), fixed_rot=jnp.zeros((n,), bool),
        prescribed_vel=f(np.zeros((n, d))),
    )


def prescribe(p: Particles, mask: np.ndarray, velocity: np.ndarray | tuple[float, ...],
              hold_rotation: bool = True) -> Particles:
    """Prescribe the terminal velocity of the particles in ``mask`` (grips, fixed supports).

    ``velocity`` is a [d] vector or a [n, d] array; components given as NaN stay free.
    """
    mask = np.asarray(mask, bool)
    v = np.broadcast_to(np.asarray(velocity, np.float64), p.ref.shape)
    comp = mask[:, None] & ~np.isnan(v)
    vel = np.where(comp, np.nan_to_num(v), np.asarray(p.prescribed_vel))
    return p.set(
        fixed=jnp.asarray(np.asarray(p.fixed) | comp),
        fixed_rot=jnp.asarray(np.asarray(p.fixed_rot) | (mask & hold_rotation)),
        prescribed_vel=jnp.asarray(vel, p.vel.dtype),
    )
