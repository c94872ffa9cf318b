"""The spectral critical time step: the stability limit of the central differences,
2/ω_max, with ω_max² the largest eigenvalue of M⁻¹K for the scene's own tangent stiffness K.

PFC's per-particle estimate (:func:`jaxdem.physics.integrator.critical_time_step`,
min √(m/Σk)) sums every spring on a particle in every direction and is a lower bound of the
true limit (Gershgorin). Here K is not assembled: its products K·u are the linearisation
(``jax.jvp``) of the scene's own step, so every spring the step computes — bonds, point
contacts, walls, in 2D and 3D — enters exactly as it acts. A perturbation u (displacements and
rotations) is applied as one step's increment, u = v Δt, so the incremental shear springs see
it as the normal ones do; −∂F/∂u is then K. The largest eigenvalue comes from ARPACK
(``scipy.sparse.linalg.eigs``) on the symmetrically scaled operator M^(−½) K M^(−½).

The estimate holds for the springs of the state it is taken at. Contacts that close later (a
platen seating, a crack closing) stiffen the system; the safety factor applied to it must
cover them, as it does for PFC's estimate.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs

from jaxdem.engine.state import Config, Params, State
from jaxdem.engine.step import make_step

DENSE_MAX = 60  # scenes with at most this many unknowns take a dense eigenvalue solve


def stiffness_operator(cfg: Config, prm: Params, st: State):
    """The tangent stiffness of the state as a jitted product ``x ↦ K x``.

    Args:
        cfg: the scene's static configuration.
        prm: its parameters (``dt`` > 0 [s]).
        st: the state the stiffness is taken at.

    Returns:
        (``kx``, ``p``): ``kx`` maps x [n, p] (p = d translations [m] then the rotations
        [rad]: 1 in 2D, 3 in 3D) to K x [n, p] (forces [N] then moments [N·m]); prescribed
        components are not masked here.
    """
    step = make_step(cfg, rebuild=False)
    p0 = st.particles
    n, d = p0.disp.shape
    planar = p0.angvel.ndim == 1
    r = 1 if planar else 3
    dt = prm.dt
    one = jnp.asarray(1, st.step.dtype)

    def loads(x: jax.Array) -> jax.Array:
        du, dth = x[:, :d], x[:, d:]
        w = dth[:, 0] if planar else dth
        p = p0.set(disp=p0.disp + du, vel=du / dt, angvel=w / dt)
        out = step(prm, st.set(particles=p, step=one)).particles
        m = out.moment[:, None] if planar else out.moment
        return jnp.concatenate([out.force, m], axis=1)

    @jax.jit
    def kx(x: jax.Array) -> jax.Array:
        return -jax.jvp(loads, (jnp.zeros_like(x),), (x,))[1]

    return kx, d + r


def max_frequency(cfg: Config, prm: Params, st: State, tol: float = 1e-4) -> float:
    """ω_max [rad/s]: the square root of the largest eigenvalue of M⁻¹K over the free
    components (prescribed translations and rotations excluded).

    Args:
        cfg, prm, st: the scene (``prm.dt`` > 0 [s]).
        tol: ARPACK's relative tolerance on the eigenvalue.

    Returns:
        ω_max [rad/s] (0 for a scene without springs).
    """
    kx, q = stiffness_operator(cfg, prm, st)
    p = st.particles
    n, d = p.disp.shape
    free_t = ~np.asarray(p.fixed, bool)
    free_r = ~np.asarray(p.fixed_rot, bool)
    scale_t = np.where(free_t, 1.0 / np.sqrt(np.asarray(p.mass, np.float64))[:, None], 0.0)
    scale_r = np.where(free_r, 1.0 / np.sqrt(np.asarray(p.inertia, np.float64)), 0.0)
    s = np.concatenate([scale_t, np.repeat(scale_r[:, None], q - d, axis=1)], axis=1).ravel()
    dtype = p.disp.dtype

    def matvec(v: np.ndarray) -> np.ndarray:
        x = jnp.asarray((s * v.ravel()).reshape(n, q), dtype)
        return s * np.asarray(kx(x), np.float64).ravel()

    size = n * q
    if size <= DENSE_MAX:  # ARPACK needs k < size − 1: small scenes take the dense matrix
        a = np.column_stack([matvec(e) for e in np.eye(size)])
        return float(np.sqrt(max(float(np.linalg.eigvals(a).real.max()), 0.0)))
    op = LinearOperator((size, size), matvec=matvec, dtype=np.float64)
    v0 = np.random.default_rng(0).standard_normal(size) * (s > 0)
    try:
        lam = eigs(op, k=1, which="LR", tol=tol, v0=v0, maxiter=max(1000, 10 * size),
                   return_eigenvectors=False)
    except ArpackNoConvergence as e:  # the partial answer, if any, else fail loudly
        if len(e.eigenvalues) == 0:
            raise ValueError("the spectral time step did not converge (ARPACK); use the "
                             "'pfc' time-step rule") from e
        lam = e.eigenvalues
    return float(np.sqrt(max(float(np.max(lam.real)), 0.0)))


def spectral_time_step(cfg: Config, prm: Params, st: State, tol: float = 1e-4) -> float:
    """The central differences' stability limit Δt_crit = 2/ω_max [s] of the state's springs
    (inf without springs).

    Args:
        cfg, prm, st: the scene (``prm.dt`` > 0 [s], any value: K does not depend on it).
        tol: ARPACK's relative tolerance on ω_max².

    Returns:
        Δt_crit [s].
    """
    w = max_frequency(cfg, prm, st, tol)
    return float(2.0 / w) if w > 0 else float("inf")
