"""Shared builders and a step-by-step scan recorder for the physics tests.

Every scene here uses SI units and the MODEL.md §13 reference geometry: equal radii
R = 1.23 mm, λ̄ = 1, Ē_c = E_c = 50 GPa, ρ = 2630 kg/m³.
"""

from __future__ import annotations

import functools
import math
import os
import pathlib

import jax
import jax.numpy as jnp
import numpy as np

from jaxdem.engine.records import bond_shear_vectors
from jaxdem.engine.scene import Scene, build_scene
from jaxdem.engine.step import make_step
from jaxdem.physics.materials import Strength
from jaxdem.physics.particles import make_particles, prescribe
from jaxdem.specimens.assembly import load
from jaxdem.specimens.shipped import shipped_dir, shipped_path

REPO = pathlib.Path(__file__).resolve().parents[1]  # the checkout the tests run in
R = 1.23e-3  # [m] MODEL.md §13
E_BAR = 50e9  # [Pa] bond modulus = contact modulus (Table 2.1)
KN_BAR = E_BAR / (2 * R)  # [Pa/m] k̄_n = Ē_c/(R_A + R_B) = 2.0325e13
UNBREAKABLE = Strength.gaussian(1e15, 0.0)  # [Pa] strength no test load can reach


def bond_area(dim: int, rbar: float = R) -> float:
    """A = 2R̄t (2D, t = 1 m) or πR̄² (3D)."""
    return 2.0 * rbar if dim == 2 else np.pi * rbar**2


def bond_inertia(dim: int, rbar: float = R) -> float:
    """I = 2R̄³t/3 (2D) or πR̄⁴/4 (3D)."""
    return 2.0 * rbar**3 / 3.0 if dim == 2 else np.pi * rbar**4 / 4.0


def bonded_pair(dim: int, v1=None, spin_free: bool = False, driven: bool = True,
                **scene_kw) -> Scene:
    """Two touching particles (A at the origin, B at 2R on x) with one bond.

    A is fixed; B moves at the prescribed velocity ``v1`` ([d] vector, default at rest) with
    its rotation held at zero unless ``spin_free`` (then a scan may drive it, see
    :func:`scan`). With ``driven=False`` B is free and ``v1`` is its initial velocity.
    No free contacts, no damping by default.
    """
    pos = np.zeros((2, dim))
    pos[1, 0] = 2 * R
    v = np.zeros(dim) if v1 is None else np.asarray(v1, float)
    p = make_particles(pos, [R, R], velocity=None if driven else np.stack([0 * v, v]))
    p = prescribe(p, np.array([True, False]), np.zeros(dim))
    if driven:
        p = prescribe(p, np.array([False, True]), v, hold_rotation=not spin_free)
    kw = dict(free_contacts=False, damping=0.0, records=("step",), record_every=100)
    kw.update(scene_kw)
    return build_scene(p, np.array([[0, 1]]), **kw)


@functools.cache
def _scan_fn(cfg, n_steps: int):
    step = make_step(cfg)

    def one(carry, _):
        prm, st, w, spin = carry
        # drive particle 1's angular velocity (the integrator would change it) when asked
        p = st.particles
        st = st.set(particles=p.set(angvel=p.angvel.at[1].set(
            jnp.where(spin, w, p.angvel[1]))))
        x = st.particles.ref + st.particles.disp  # configuration the forces are computed at
        st = step(prm, st)
        p, b = st.particles, st.bonds
        out = dict(
            step=st.step,
            force1=p.force[1],
            vel1=p.vel[1],
            moment1=p.moment[1],
            rel=x[1] - x[0] - p.ref[1] + p.ref[0],
            gap=jnp.linalg.norm(x[1] - x[0]) - p.radius[0] - p.radius[1],
        )
        if b.stretch.shape[0]:
            shear_vec, _ = bond_shear_vectors(prm, st)
            out.update(stretch=b.stretch[0], max_stretch=b.max_stretch[0], shear=shear_vec[0],
                       moment=jnp.stack([c[0] for c in b.moment]) if isinstance(b.moment, tuple)
                       else b.moment[0],
                       broken=b.break_step[0] >= 0)
            if b.twist is not None:
                out["twist"] = b.twist[0]
        return (prm, st, w, spin), out

    def run(prm, st, w, spin):
        (_, st, _, _), traj = jax.lax.scan(one, (prm, st, w, spin), None, length=n_steps)
        return st, traj

    return jax.jit(run)


def scan(scene: Scene, n_steps: int, state=None, spin=None):
    """Run ``n_steps`` steps of a scene and record the bond of slot 0 (if any) and the
    force/moment on particle 1 after every step (numpy arrays, leading step axis). ``rel``
    (displacement of 1 relative to 0) and ``gap`` belong to the configuration at which that
    step's forces were evaluated, i.e. the positions before the step's position update;
    ``vel1`` is the half-step velocity the step produced.

    ``spin``: angular velocity imposed on particle 1 before every step (2D scalar, 3D vector).
    One compiled function per (configuration, length), with or without ``spin``.
    """
    st = scene.state if state is None else state
    dtype = st.particles.angvel.dtype
    w = jnp.zeros(st.particles.angvel.shape[1:], dtype) if spin is None else jnp.asarray(
        spin, dtype)
    fn = _scan_fn(scene.config, int(n_steps))
    st, traj = fn(scene.params, st, w, jnp.asarray(spin is not None))
    return st, {k: np.asarray(v) for k, v in traj.items()}


# the shipped specimens the lab-test tests use
DISKS = str(shipped_dir() / "disks")  # 2D 40 mm (seeds 0, 1), 80 mm (seed 0); a 3D slice
D40 = 0.04  # [m] diameter of the shipped 40 mm disks
SMALL_2D = shipped_path("rect2d_25x50mm_seed0.nc")  # 212 disks, 377 bonds


def shipped_disk(seed: int):
    """The shipped 2D 40 mm disk of ``seed``."""
    return load(os.path.join(DISKS, f"disk2d_D40mm_seed{seed}.nc"))


def triangular_lattice(nx: int, ny: int, r: float = 1.2e-3):
    """A bonded triangular lattice of ``nx`` × ``ny`` touching disks of radius ``r`` [m]
    (rows along x, every other row shifted by r), bonds at every contact."""
    from jaxdem.engine.scene import contact_pairs
    from jaxdem.specimens.assembly import Assembly

    pts = [((2 * i + (j % 2)) * r + r, j * math.sqrt(3) * r + r)
           for j in range(ny) for i in range(nx)]
    x = np.array(pts)
    rad = np.full(len(x), r)
    return Assembly(x, rad, contact_pairs(x, rad, 1e-9))
