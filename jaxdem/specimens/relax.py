"""Static equilibrium of a frictionless packing in a rigid container at a given isotropic
stress, with all radii scaled by one common factor: the state PFC's genesis cycles towards
(Potyondy & Cundall 2004; MODEL.md §14.1), found by energy minimisation instead of damped
cycling.

The packing's potential is the point contacts' elastic energy, U = Σ ½ K_n δ² over every
particle pair and particle–wall pair in overlap δ > 0 (Eq. 2 with friction off: the genesis
is frictionless). The radii are r_i = f r⁰_i, with one common factor f as the only extra
degree of freedom, and the minimised function is

    H(x, f) = U(x, f) − d σ₀ V ln f,

whose stationarity in f is Σ_c F_c l_c = d σ₀ V, i.e. the mean stress of the assembly
(Love–Weber, branch lengths l_c = r_A + r_B, and r_i for wall contacts) equals the target
σ₀; stationarity in x is force balance of every particle. Fixed walls, radius scaling: this is
PFC's procedure for installing the isotropic stress, solved as one minimisation.

The minimiser is jax-md's FIRE (Bitzek et al. 2006), in units of the mean radius (length) and
of the target contact force σ₀ (2R̄)^(d−1) t (force), so that the residual forces are O(1); the
pair search is a jax-md neighbour list, rebuilt on the host whenever a particle has moved half
its skin.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from jaxdem.common.struct import pytree

#: the container shapes: 'box' (planes on the faces of [0, size]); 'disk' (the circle of
#: diameter size[0] inscribed in the square; 3D: the cylinder along z and its two end planes)
CONTAINERS = ("box", "disk")


@dataclasses.dataclass(frozen=True)
class Relaxed:
    """The minimiser's answer: ``position`` [n, d] [m], ``radius`` [n] [m] (scaled by
    ``factor``), ``stress`` the mean stress [Pa] (Love–Weber over the container's volume),
    ``wall_stress`` [w] the normal stress [Pa] on each wall (box: −x, +x, −y, +y(, −z, +z);
    disk: rim(, bottom, top)), ``max_force`` the largest out-of-balance particle force over the
    target contact force [-], ``steps`` FIRE steps, ``converged``."""

    position: np.ndarray
    radius: np.ndarray
    factor: float
    stress: float
    wall_stress: np.ndarray
    max_force: float
    steps: int
    converged: bool


def container_volume(size: tuple[float, ...], container: str) -> float:
    """The container's volume [m³] (2D: area × t, t = 1 m)."""
    size = np.asarray(size, float)
    if container == "box":
        return float(np.prod(size))
    area = math.pi * 0.25 * size[0] ** 2
    return area * (size[2] if len(size) == 3 else 1.0)


def wall_faces(size: tuple[float, ...], container: str) -> np.ndarray:
    """The area [m²] of each wall of the container (2D: length × t, t = 1 m), in the order of
    :attr:`Relaxed.wall_stress`."""
    size = np.asarray(size, float)
    dim = len(size)
    if container == "box":
        return np.array([float(np.prod(np.delete(size, ax))) for ax in range(dim)
                         for _ in (0, 1)])
    thick = size[2] if dim == 3 else 1.0
    faces = [math.pi * size[0] * thick]
    if dim == 3:
        faces += [math.pi * 0.25 * size[0] ** 2] * 2
    return np.asarray(faces)


def _wall_gaps(size: np.ndarray, container: str):
    """``gaps(x) -> [n, w]``: distance from each centre to each wall (jax)."""
    import jax.numpy as jnp

    dim = len(size)
    if container == "box":
        def gaps(x):
            return jnp.stack([g for ax in range(dim)
                              for g in (x[:, ax], size[ax] - x[:, ax])], 1)
        return gaps
    centre = 0.5 * size[:2]
    rim = 0.5 * size[0]

    def gaps(x):
        rho = jnp.sqrt(jnp.sum((x[:, :2] - centre) ** 2, -1))
        g = [rim - rho]
        if dim == 3:
            g += [x[:, 2], size[2] - x[:, 2]]
        return jnp.stack(g, 1)
    return gaps


# FIRE 2.0's parameters (Guénolé et al. 2020, Table 1)
N_DELAY, F_INC, F_DEC, ALPHA_START, F_ALPHA, DT_MIN_RATIO = 20, 1.1, 0.5, 0.25, 0.99, 0.002


@pytree
class Fire:
    """The minimiser's state: ``position``, ``velocity``, ``force``, ``mass`` [n + 1, d] (the
    last row the radius factor's coordinate), the step ``dt`` and its bound ``dt_max``, the
    mixing ``alpha``, steps uphill-free ``n_pos``, ``steps`` done."""

    position: object
    velocity: object
    force: object
    mass: object
    dt: object
    dt_max: object
    alpha: object
    n_pos: object
    steps: object


def _factor_scale(n: int, dim: int) -> float:
    """S of the radius factor's coordinate u, f = 1 + u/S: with S = 2 √(2 d n) the coordinate
    is about as stiff as one particle's position and its force as large, so that FIRE's
    mixing of velocity and force directions treats it as one more particle."""
    return 2.0 * math.sqrt(2.0 * dim * n)


def _pair_stiffness(dim: int, kscale, ra, rb):
    """K_n(r⁰_A, r⁰_B) in the minimiser's units: 2D the constant ``kscale``; 3D the series of
    the two spheres' stiffnesses, ``kscale`` r_A r_B / (r_A + r_B) (see
    :func:`jaxdem.physics.materials.contact_stiffness`)."""
    if dim == 2:
        return kscale
    return kscale * ra * rb / (ra + rb)


@functools.lru_cache(maxsize=16)
def _minimiser(dim: int, container: str, size: tuple, skin: float, cutoff: float,
               segment: int):
    """``(neighbor_fn, init, segment_fn, measures)`` for one container, cutoff and units, in
    the minimiser's units (cached, so that repeated rounds compile once)."""
    import jax
    import jax.numpy as jnp
    from jax_md import partition, space

    size_a = np.asarray(size, float)
    gaps_fn = _wall_gaps(size_a, container)
    disp, _ = space.free()
    fns = partition.neighbor_list(disp, jnp.asarray(size_a * 1.001 + cutoff), cutoff,
                                  dr_threshold=skin, capacity_multiplier=1.5,
                                  format=partition.OrderedSparse)
    last = []

    def allocate(x, grow: bool = False):
        """The list at ``x``, built with the buffers of this minimiser's last list (jax-md
        sizes its buffers, and makes a new cell-list function, at every allocation: as
        shapes and static data they would recompile every call); ``grow``: allocate anew."""
        nb = None
        if last and not grow:
            nb = last[0].update(x)
            if bool(nb.did_buffer_overflow):
                nb = None
        if nb is None:
            nb = fns.allocate(x)
            if last:
                nb = dataclasses.replace(nb, cell_list_fn=last[0].cell_list_fn)
            last[:] = [nb]
        return nb

    def energy(X, neighbor, r0, kscale, kwall, c):
        n = r0.shape[0]
        x = X[:n]
        f = 1.0 + X[n, 0] / _factor_scale(n, dim)
        r = f * r0
        i, j = neighbor.idx[0], neighbor.idx[1]
        ok = i < n
        ii, jj = jnp.where(ok, i, 0), jnp.where(ok, j, 0)
        dx = x[jj] - x[ii]
        d = jnp.sqrt(jnp.sum(dx * dx, -1) + 1e-300)
        over = jnp.where(ok, jnp.maximum(r[ii] + r[jj] - d, 0.0), 0.0)
        u = 0.5 * jnp.sum(_pair_stiffness(dim, kscale, r0[ii], r0[jj]) * over**2)
        wover = jnp.maximum(r[:, None] - gaps_fn(x), 0.0)
        u = u + 0.5 * jnp.sum(kwall[:, None] * wover**2)
        return u - c * jnp.log(f)

    force = jax.grad(lambda X, *a: -energy(X, *a))

    @jax.jit
    def init(X, mass, dt_max, neighbor, r0, kscale, kwall, c):
        return Fire(X, jnp.zeros_like(X), force(X, neighbor, r0, kscale, kwall, c), mass,
                    0.1 * dt_max, dt_max, jnp.asarray(ALPHA_START, X.dtype),
                    jnp.zeros((), jnp.int32), jnp.zeros((), jnp.int32))

    def fire_step(s, neighbor, r0, kscale, kwall, c):
        """One FIRE 2.0 step (Guénolé et al. 2020, Algorithm 2: semi-implicit Euler, a
        half step back and the velocities zeroed when the power F·v turns negative)."""
        power = jnp.sum(s.force * s.velocity)
        up = power > 0
        n_pos = jnp.where(up, s.n_pos + 1, 0)
        grow = up & (n_pos > N_DELAY)
        dt = jnp.where(grow, jnp.minimum(s.dt * F_INC, s.dt_max), s.dt)
        alpha = jnp.where(grow, s.alpha * F_ALPHA, s.alpha)
        late = s.steps >= N_DELAY
        dt = jnp.where(~up & late, jnp.maximum(dt * F_DEC, DT_MIN_RATIO * s.dt_max), dt)
        alpha = jnp.where(up, alpha, ALPHA_START)
        x = jnp.where(up, s.position, s.position - 0.5 * dt * s.velocity)
        v = jnp.where(up, s.velocity, 0.0)
        v = v + dt * s.force / s.mass
        vnorm = jnp.sqrt(jnp.sum(v * v))
        fnorm = jnp.sqrt(jnp.sum(s.force * s.force))
        v = jnp.where(up, (1.0 - alpha) * v + alpha * vnorm * s.force
                      / jnp.maximum(fnorm, 1e-300), v)
        x = x + dt * v
        return Fire(x, v, force(x, neighbor, r0, kscale, kwall, c), s.mass, dt, s.dt_max,
                    alpha, n_pos, s.steps + 1)

    @jax.jit
    def segment_fn(state, neighbor, r0, kscale, kwall, c):
        n = r0.shape[0]

        def body(_, carry):
            s, nb = carry
            s = fire_step(s, nb, r0, kscale, kwall, c)
            return s, nb.update(s.position[:n])
        return jax.lax.fori_loop(0, segment, body, (state, neighbor))

    @jax.jit
    def measures(X, neighbor, r0, kscale, kwall):
        """Largest particle force residual, f dU/df = Σ F_c l_c, and the wall forces [w]."""
        n = r0.shape[0]
        grad = jax.grad(energy)(X, neighbor, r0, kscale, kwall, 0.0)
        fmag = jnp.sqrt(jnp.sum(grad[:n] ** 2, -1))
        resid = jnp.stack([jnp.max(fmag), jnp.mean(fmag)])
        scale = _factor_scale(n, dim)
        f = 1.0 + X[n, 0] / scale
        wover = jnp.maximum(f * r0[:, None] - gaps_fn(X[:n]), 0.0)
        return resid, grad[n, 0] * scale * f, jnp.sum(kwall[:, None] * wover, 0)

    return allocate, init, segment_fn, measures


def relax(position: np.ndarray, radius: np.ndarray, size: tuple[float, ...], container: str,
          stress: float, kn_pair: float, kn_wall: np.ndarray, factor: float = 1.0,
          length_unit: float | None = None, max_steps: int = 200_000,
          force_tol: float = 1e-3, stress_tol: float = 1e-3, segment: int = 1000,
          progress: bool = False) -> Relaxed:
    """Frictionless static equilibrium at mean stress ``stress`` in a fixed container, all
    radii scaled by one common factor (module docstring).

    Args:
        position: [n, d] starting centres [m], inside the container.
        radius: [n] base radii r⁰ [m]; the answer's radii are f r⁰.
        size: the container's size [m] (``container`` 'box': [0, size]; 'disk': the circle of
            diameter size[0] centred in the square, 3D a cylinder along z of height size[2]).
        container: 'box' or 'disk'.
        stress: the target isotropic (mean) stress σ₀ [Pa].
        kn_pair: the point contacts' K_n [N/m]: 2D the constant; 3D the factor c [N/m²] of
            K_n = c r_A r_B / (r_A + r_B) (two spheres in series).
        kn_wall: [n] each particle's K_n against a wall [N/m].
        factor: the starting radius factor f.
        length_unit: the minimiser's length unit [m] (default the mean base radius); calls
            with equal units, sizes and particle counts share one compiled program.
        max_steps: the most FIRE steps.
        force_tol: equilibrium needs the mean out-of-balance particle force below this × the
            target contact force σ₀ (2R̄)^(d−1) t (t = 1 m in 2D) …
        stress_tol: … and the mean stress within this relative tolerance of σ₀.
        segment: FIRE steps between checks.
        progress: print each check.

    Returns:
        A :class:`Relaxed`.
    """
    import jax.numpy as jnp

    position = np.asarray(position, float)
    dim = position.shape[1]
    if container not in CONTAINERS:
        raise ValueError(f"container must be one of {CONTAINERS}, got {container!r}")
    n = len(radius)
    unit = float(np.mean(radius)) if length_unit is None else float(length_unit)
    force_unit = stress * (2.0 * unit) ** (dim - 1)
    energy_unit = force_unit * unit
    size_nd = tuple(float(s) / unit for s in size)
    r0 = np.asarray(radius, float) / unit
    kscale = float(kn_pair) * (unit if dim == 3 else 1.0) * unit / force_unit
    kwall = np.asarray(kn_wall, float) * unit / force_unit
    vol = container_volume(size, container)
    c = dim * stress * vol / energy_unit
    # masses ∝ r^d; the radius factor's coordinate has a unit mass (see _factor_scale)
    mass = np.concatenate([r0**dim, [1.0]])[:, None]
    k_max = max(float(np.max(kwall)),
                kscale * (0.5 * float(np.max(r0)) if dim == 3 else 1.0))
    dt_max = 1.0 / math.sqrt(2.0 * (dim + 2) * k_max / float(np.min(r0) ** dim))
    skin = 0.3
    cutoff = math.ceil(2.0 * float(np.max(r0)) * 1.1 * 10.0) / 10.0
    allocate, init, segment_fn, measures = _minimiser(dim, container, size_nd, skin,
                                                         cutoff, segment)
    scale = _factor_scale(n, dim)
    X = np.zeros((n + 1, dim))
    X[:n] = position / unit
    X[n, 0] = (factor - 1.0) * scale
    X = jnp.asarray(X)
    args = (jnp.asarray(r0), kscale, jnp.asarray(kwall))
    nbrs = allocate(X[:n])
    state = init(X, jnp.asarray(mass), dt_max, nbrs, *args, c)
    steps, converged, mean = 0, False, math.nan
    while steps < max_steps:
        new, nb = segment_fn(state, nbrs, *args, c)
        if bool(nb.did_buffer_overflow):  # reallocate and redo the segment
            nbrs = allocate(state.position[:n], grow=True)
            continue
        state, nbrs = new, nb
        steps += segment
        f = 1.0 + float(state.position[n, 0]) / scale
        if f * float(np.max(r0)) * 2.0 > cutoff:
            raise RuntimeError(f"genesis: the radii grew by {f:.3g}, past the neighbour "
                               "search's reach; start from a denser packing")
        resid, sum_fl, wforce = measures(state.position, nbrs, *args)
        mean = float(sum_fl) / (dim * vol) * energy_unit
        err = abs(mean - stress) / stress
        if progress:
            print(f"genesis: {steps} FIRE steps at {stress:.3g} Pa: mean stress {mean:.4g} Pa, "
                  f"out-of-balance force mean {float(resid[1]):.2g}, largest "
                  f"{float(resid[0]):.2g} (of the contact force)", flush=True)
        if float(resid[1]) < force_tol and err < stress_tol:
            converged = True
            break
    X = np.asarray(state.position)
    f = 1.0 + float(X[n, 0]) / scale
    return Relaxed(position=X[:n] * unit, radius=f * r0 * unit, factor=f, stress=mean,
                   wall_stress=np.asarray(wforce) * force_unit / wall_faces(size, container),
                   max_force=float(resid[0]), steps=steps, converged=converged)
