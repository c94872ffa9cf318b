"""The Hoek–Brown envelope (Eq. 12), its fit to confined test results and the equivalent
Mohr–Coulomb parameters (MODEL.md §14.4).

Plain numpy, SI units (Pa), compression positive. Only :func:`fit_hoek_brown` uses JAX (optax
Adam), imported lazily on first call.
"""

from __future__ import annotations

import functools

import numpy as np

_MPA = 1e6  # [Pa] internal scale of the Hoek–Brown fit
_BRACKET_SMOOTH = 1e-3  # [-] width of the smooth clip of the Hoek–Brown bracket in the fit


def hoek_brown(sigma3: np.ndarray | float, sigma_c: float, m: float,
               s: float) -> np.ndarray | float:
    """Hoek–Brown criterion, Eq. 12: σ1 = σ3 + σc (m σ3/σc + s)^0.5 (MODEL.md §14.4).

    Compression positive, σ3 the minor principal stress (negative in tension) [Pa]; NaN where
    the bracket m σ3/σc + s is negative (σ3 < −s σc/m, beyond the equal-biaxial tension point
    σ1 = σ3; uniaxial tension σ1 = 0 is reached earlier, at σ3 = −σt).
    """
    s3 = np.asarray(sigma3, dtype=float)
    b = m * s3 / sigma_c + s
    with np.errstate(invalid="ignore"):
        s1 = np.where(b >= 0.0, s3 + sigma_c * np.sqrt(np.maximum(b, 0.0)), np.nan)
    return float(s1) if s1.ndim == 0 else s1


def hb_tensile_strength(sigma_c: float, m: float, s: float) -> float:
    """Hoek–Brown-implied tensile strength (magnitude), σt = σc(√(m²+4s) − m)/2: the root of
    Eq. 12 with σ1 = 0 (MODEL.md §14.4; reproduces the σt of Tables 2.8/2.10)."""
    return float(sigma_c * (np.sqrt(m * m + 4.0 * s) - m) / 2.0)


def hb_strength_ratio(m: float, s: float = 1.0) -> float:
    """Hoek–Brown-implied σc/σt = (√(m²+4s) + m)/(2s), the reciprocal of
    :func:`hb_tensile_strength`/σc; equals (√(m²+4s) + m)/2 for s = 1 (Tables 2.8/2.10,
    MODEL.md §14.4)."""
    return float((np.sqrt(m * m + 4.0 * s) + m) / (2.0 * s))


def _smooth_bracket(b):
    """Smooth clip max(b, 0): ½(b + √(b² + δ²)), δ = 1e-3 (equals b to ~δ²/4b for b ≫ δ)."""
    import jax.numpy as jnp

    return 0.5 * (b + jnp.sqrt(b * b + _BRACKET_SMOOTH**2))


@functools.cache
def _hb_adam(steps: int):
    """Jitted Adam loop (optax) on log(m, s, σc/MPa); ``free`` masks the fitted parameters."""
    import jax
    import jax.numpy as jnp
    import optax

    schedule = optax.cosine_decay_schedule(2e-2, steps, alpha=1e-3)
    opt = optax.adam(schedule)

    def loss(theta, s3, s1):
        m, s, sc = jnp.exp(theta)
        pred = s3 + sc * jnp.sqrt(_smooth_bracket(m * s3 / sc + s))
        return jnp.mean((pred - s1) ** 2)

    grad = jax.grad(loss)

    @jax.jit
    def run(theta0, s3, s1, free):
        def body(carry, _):
            theta, state = carry
            g = grad(theta, s3, s1) * free
            upd, state = opt.update(g, state, theta)
            return (optax.apply_updates(theta, upd), state), None

        (theta, _), _ = jax.lax.scan(body, (theta0, opt.init(theta0)), None, length=steps)
        return theta

    return run


def fit_hoek_brown(
    sigma3: np.ndarray,
    sigma1: np.ndarray,
    sigma_c: float | None = None,
    s: float | None = None,
    steps: int = 3000,
) -> dict[str, float]:
    """Least-squares fit of Eq. 12 to failure points (σ3, σ1) [Pa], on σ1 (MODEL.md §14.4).

    ``sigma_c`` given (Table 2.4 style: σc = simulated UCS): fit m and s. ``s`` given
    (Tables 2.8/2.10 style, s = 1): fit m and σc. Both given: fit m only. Neither given: s = 1
    is fixed (the intact-rock convention of Tables 2.8/2.10), since Eq. 12 depends on (m, s, σc)
    only through m·σc and s·σc².

    Initial guess from the linearised form (σ1 − σ3)² = m σc σ3 + s σc² (a polyfit in σ3),
    then ``steps`` optax Adam iterations (cosine-decayed learning rate) on log-parameters
    (positivity) in MPa units. Points below the tensile cut-off (negative bracket) enter with a
    smoothly clipped bracket (prediction → σ3) instead of NaN. Returns ``m``, ``s``,
    ``sigma_c`` [Pa] and ``rms`` [Pa], the root-mean-square σ1 residual of the fitted Eq. 12
    (bracket clipped at 0).
    """
    import jax.numpy as jnp

    s3 = np.asarray(sigma3, dtype=float).ravel() / _MPA
    s1 = np.asarray(sigma1, dtype=float).ravel() / _MPA
    if s3.size != s1.size:
        raise ValueError(f"sigma3, sigma1: lengths differ ({s3.size}, {s1.size})")
    if sigma_c is None and s is None:
        s = 1.0
    if sigma_c is not None and not sigma_c > 0.0:
        raise ValueError(f"sigma_c: must be positive, got {sigma_c}")
    if s is not None and not s > 0.0:
        raise ValueError(f"s: must be positive, got {s}")
    if steps < 1:
        raise ValueError(f"steps: must be >= 1, got {steps}")
    n_free = 1 + (sigma_c is None) + (s is None)
    if s3.size < n_free + 1:
        raise ValueError(f"sigma3, sigma1: {s3.size} point(s) for {n_free} free parameter(s); "
                         f"need at least {n_free + 1}")
    if not (np.all(np.isfinite(s3)) and np.all(np.isfinite(s1))):
        raise ValueError("sigma3, sigma1: non-finite values")

    # linearised guess: y = (σ1 − σ3)² = A σ3 + B with A = m σc, B = s σc²
    a_lin, b_lin = np.polyfit(s3, (s1 - s3) ** 2, 1)
    if sigma_c is not None:
        sc0 = sigma_c / _MPA
        s0 = s if s is not None else b_lin / sc0**2
    else:
        s0 = s
        sc0 = np.sqrt(b_lin / s0) if b_lin > 0.0 else float(np.max(s1 - s3))
    m0 = a_lin / sc0
    theta0 = np.log(np.maximum([m0, s0, sc0], [1e-3, 1e-6, 1e-6]))
    free = np.array([1.0, float(s is None), float(sigma_c is None)])

    theta = _hb_adam(int(steps))(jnp.asarray(theta0), jnp.asarray(s3), jnp.asarray(s1),
                                 jnp.asarray(free))
    m_f, s_f, sc_f = np.exp(np.asarray(theta, dtype=float))
    if s is not None:
        s_f = float(s)
    if sigma_c is not None:
        sc_f = sigma_c / _MPA
    pred = s3 + sc_f * np.sqrt(np.maximum(m_f * s3 / sc_f + s_f, 0.0))
    rms = float(np.sqrt(np.mean((pred - s1) ** 2))) * _MPA
    return dict(m=float(m_f), s=float(s_f), sigma_c=float(sc_f) * _MPA, rms=rms)


def mohr_coulomb_equivalent(sigma_c: float, m: float, s: float, sigma3_max: float,
                            a: float = 0.5) -> dict[str, float]:
    """Equivalent Mohr–Coulomb friction angle [deg] and cohesion [Pa] of a Hoek–Brown envelope
    over σt < σ3 < σ3max: Hoek, Carranza-Torres & Corkum (2002) closed form, x = σ3max/σc
    (MODEL.md §14.4; reproduces the printed φ of Tables 2.4/2.8/2.10):

    φ = asin{6a m (s + m x)^(a−1) / [2(1+a)(2+a) + 6a m (s + m x)^(a−1)]},
    c = σc[(1+2a)s + (1−a)m x](s + m x)^(a−1) /
        {(1+a)(2+a)√(1 + 6a m (s + m x)^(a−1)/((1+a)(2+a)))}.
    """
    if not sigma_c > 0.0:
        raise ValueError(f"sigma_c: must be positive, got {sigma_c}")
    x = sigma3_max / sigma_c
    base = s + m * x
    if not base > 0.0:
        raise ValueError(f"sigma3_max: s + m*sigma3_max/sigma_c must be positive, got {base}")
    k = (1.0 + a) * (2.0 + a)
    t = 6.0 * a * m * base ** (a - 1.0)
    phi = np.degrees(np.arcsin(t / (2.0 * k + t)))
    c = sigma_c * ((1.0 + 2.0 * a) * s + (1.0 - a) * m * x) * base ** (a - 1.0) / (
        k * np.sqrt(1.0 + t / k))
    return dict(friction_angle_deg=float(phi), cohesion=float(c))
