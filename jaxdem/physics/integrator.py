"""Central-difference time integration with local non-viscous damping (PFC), the critical
time step, and density scaling for quasi-static runs.

Law of motion (PFC): v(t+Δt/2) = v(t−Δt/2) + [F + F_d]/m Δt, F_d = −α |F| sign(v), with the
same law for rotations; x(t+Δt) = x(t) + v(t+Δt/2) Δt. α = 0.7 is PFC's default (§5.3.1, A19).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxdem.physics.particles import Particles


def integrate(p: Particles, force: Array, moment: Array, dt: Array, damping: Array,
              ramp: Array) -> Particles:
    """One central-difference step; prescribed components take ``prescribed_vel × ramp``."""
    f = force - damping * jnp.abs(force) * jnp.sign(p.vel)
    vel = p.vel + f * (dt / p.mass)[:, None]
    vel = jnp.where(p.fixed, p.prescribed_vel * ramp, vel)
    m = moment - damping * jnp.abs(moment) * jnp.sign(p.angvel)
    if p.angvel.ndim == 1:
        ang = jnp.where(p.fixed_rot, 0.0, p.angvel + m * dt / p.inertia)
    else:
        ang = jnp.where(p.fixed_rot[:, None], 0.0, p.angvel + m * (dt / p.inertia)[:, None])
    return p.set(vel=vel, angvel=ang, disp=p.disp + vel * dt, force=force, moment=moment)


def remove_rigid_motion(p: Particles, axes: tuple[int, ...], spin: bool) -> Particles:
    """Remove the assembly's rigid-body velocity along ``axes`` and, with ``spin``, its rigid
    rotation about z (the plane's normal in 2D), from the mobile particles (no component
    prescribed): the mass-weighted projection a rigid-motion filter makes,
    V_a = Σm v_a / Σm, Ω = L_z / I_z about the centre of mass with
    L_z = Σ m (r × v)_z + Σ I ω_z and I_z = Σ m (r_x² + r_y²) + Σ I; then v_a −= V_a,
    v −= Ω ẑ × r, ω_z −= Ω. Motion relative to the rigid one (a split disk's halves moving
    apart) is kept; the kinetic energy can only fall.

    Args:
        p: particles after :func:`integrate`.
        axes: translation components removed (static), e.g. ``(0,)``.
        spin: remove the rigid rotation about z (static).

    Returns:
        The particles with the filtered velocities and spins.
    """
    mobile = ~jnp.any(p.fixed, axis=1)
    m = jnp.where(mobile, p.mass, 0.0)
    mtot = jnp.maximum(jnp.sum(m), 1e-300)
    vel = p.vel
    for a in axes:
        va = jnp.sum(m * vel[:, a]) / mtot
        vel = vel.at[:, a].add(jnp.where(mobile, -va, 0.0))
    ang = p.angvel
    if spin:
        x = p.ref + p.disp
        c = jnp.sum(m[:, None] * x, axis=0) / mtot
        rx, ry = x[:, 0] - c[0], x[:, 1] - c[1]
        inertia = jnp.where(mobile, p.inertia, 0.0)
        wz = ang if ang.ndim == 1 else ang[:, 2]
        lz = jnp.sum(m * (rx * vel[:, 1] - ry * vel[:, 0]) + inertia * wz)
        iz = jnp.maximum(jnp.sum(m * (rx * rx + ry * ry) + inertia), 1e-300)
        om = lz / iz
        vel = vel.at[:, 0].add(jnp.where(mobile, om * ry, 0.0))
        vel = vel.at[:, 1].add(jnp.where(mobile, -om * rx, 0.0))
        dw = jnp.where(mobile & ~p.fixed_rot, om, 0.0)
        ang = ang - dw if ang.ndim == 1 else ang.at[:, 2].add(-dw)
    return p.set(vel=vel, angvel=ang)


def node_stiffness(n: int, i: np.ndarray, j: np.ndarray, k_trans: np.ndarray,
                   k_rot_i: np.ndarray, k_rot_j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sum pair stiffnesses onto particles: translational and rotational [n]."""
    kt = np.zeros(n)
    kr = np.zeros(n)
    np.add.at(kt, i, k_trans)
    np.add.at(kt, j, k_trans)
    np.add.at(kr, i, k_rot_i)
    np.add.at(kr, j, k_rot_j)
    return kt, kr


def critical_time_step(mass: np.ndarray, inertia: np.ndarray, k_trans: np.ndarray,
                       k_rot: np.ndarray) -> float:
    """PFC's estimate Δt_crit = min_i min(√(m_i/k_t,i), √(I_i/k_r,i)) over particles with
    springs; k_t,i and k_r,i are the sums of the translational and rotational stiffnesses of
    every spring acting on particle i. For a mass between springs the true central-difference
    limit is larger (2/ω_max ≥ √2·√(m/Σk) by Gershgorin), so this is a conservative limit."""
    kt = np.asarray(k_trans)
    kr = np.asarray(k_rot)
    dt_t = np.where(kt > 0, np.sqrt(mass / np.where(kt > 0, kt, 1.0)), np.inf)
    dt_r = np.where(kr > 0, np.sqrt(inertia / np.where(kr > 0, kr, 1.0)), np.inf)
    out = float(min(dt_t.min(initial=np.inf), dt_r.min(initial=np.inf)))
    return out


def density_scaling(mass: np.ndarray, inertia: np.ndarray, k_trans: np.ndarray,
                    k_rot: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Scale the inertial masses (never down) so that ``dt`` equals every particle's
    critical step: m_i ≥ k_t,i Δt², I_i ≥ k_r,i Δt² (quasi-static runs only: it slows waves)."""
    return np.maximum(mass, k_trans * dt**2), np.maximum(inertia, k_rot * dt**2)


def step_work(old: Particles, new: Particles, dt: Array, damping: Array
              ) -> tuple[Array, Array]:
    """Energy [J] of one :func:`integrate` step from ``old`` to ``new``: (damping loss, driver
    work).

    For a free component the central-difference identity ½m(v₊² − v₋²) = (F + F_d)·v̄ Δt,
    v̄ = (v₋ + v₊)/2, holds exactly, so local damping removes −F_d·v̄ Δt ≥ 0
    (F_d = −α|F| sign(v₋)). A prescribed component (a grip, a fixed particle) is driven: what
    the driver puts in is its kinetic-energy change less the work of the contact forces on
    it, ½m(v₊² − v₋²) − F·v̄ Δt. Rotations alike."""
    f, v0, v1 = new.force, old.vel, new.vel
    vbar = 0.5 * (v0 + v1)
    fd = -damping * jnp.abs(f) * jnp.sign(v0)
    free = ~new.fixed
    m = new.mass[:, None]
    loss = -jnp.sum(jnp.where(free, fd * vbar, 0.0)) * dt
    drive = jnp.sum(jnp.where(free, 0.0, 0.5 * m * (v1 * v1 - v0 * v0) - f * vbar * dt))
    mo, w0, w1 = new.moment, old.angvel, new.angvel
    wbar = 0.5 * (w0 + w1)
    md = -damping * jnp.abs(mo) * jnp.sign(w0)
    held = new.fixed_rot if w0.ndim == 1 else new.fixed_rot[:, None]
    inertia = new.inertia if w0.ndim == 1 else new.inertia[:, None]
    loss = loss - jnp.sum(jnp.where(held, 0.0, md * wbar)) * dt
    drive = drive + jnp.sum(jnp.where(held, 0.5 * inertia * (w1 * w1 - w0 * w0) - mo * wbar * dt,
                                      0.0))
    return loss, drive
