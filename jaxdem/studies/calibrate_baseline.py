"""The derivative-free baseline a user would otherwise run for :mod:`jaxdem.studies.calibrate`:
scipy's Nelder–Mead over (log E_c, log r, log σ̄_c, log τ̄_c) on the same simulations (one
compression and one tension run per evaluation), stopped when all four read-outs are within
the tolerance or the simulations are spent."""

from __future__ import annotations

import math
import time

import numpy as np

from jaxdem.labtests.loading import Loading
from jaxdem.physics.materials import Material
from jaxdem.specimens.assembly import Assembly
from jaxdem.studies.calibrate import KEYS, Micro, Runner, Targets


class _Done(Exception):
    pass


def nelder_mead(a: Assembly, targets: Targets, beta: float = 0.1, start: Micro | None = None,
                tolerance: float = 0.05, max_simulations: int = 200,
                loading: Loading | None = None, base: Material = Material()) -> dict:
    """Nelder–Mead on the sum of squared relative errors of E′, ν′, UCS and UTS (seed 0).

    Args:
        a: the specimen.
        targets: the four targets.
        beta: β (fixed).
        start: the first guess (default as :func:`jaxdem.studies.calibrate.calibrate`'s).
        tolerance: stop once every relative error is at most this.
        max_simulations: the most simulations (two per evaluation).
        loading: one loading for both modes (None: each mode's default).
        base: the other micro-parameters.

    Returns:
        A dict: ``converged``, ``simulations``, ``wall_time_s``, the best ``micro``
        (:class:`Micro`), its ``macro`` read-outs and ``errors``, and the ``history`` rows
        (as :class:`jaxdem.studies.calibrate.Runner` keeps them, method 'nelder-mead').
    """
    from scipy.optimize import minimize

    if start is None:
        start = Micro(sigma_c=2.0 * targets.uts, tau_c=20.0 * targets.uts, beta=beta)
    runner = Runner(a, loading, base, method="nelder-mead")
    t0 = time.perf_counter()
    best: list = [None, None, math.inf]

    def micro(theta) -> Micro:
        return Micro(*(float(math.exp(t)) for t in theta), beta=beta)

    def f(theta) -> float:
        if runner.simulations + 2 > max_simulations:
            raise _Done
        m = micro(theta)
        (mac,) = runner.run([m], stage=f"evaluation {runner.simulations // 2 + 1}")
        err = targets.errors(mac)
        worst = max(abs(v) for v in err.values())
        if worst < best[2]:
            best[:] = [m, mac, worst]
        if worst <= tolerance:
            raise _Done
        return float(sum(v * v for v in err.values()))

    x0 = np.log([start.e_c, start.ratio, start.sigma_c, start.tau_c])
    try:
        minimize(f, x0, method="Nelder-Mead",
                 options=dict(maxfev=max_simulations // 2, xatol=1e-4, fatol=1e-8,
                              initial_simplex=x0 + np.vstack([np.zeros(4),
                                                              0.2 * np.eye(4)])))
    except _Done:
        pass
    m, mac, worst = best
    return dict(converged=bool(worst <= tolerance), simulations=runner.simulations,
                wall_time_s=time.perf_counter() - t0, micro=m, macro=mac,
                errors=targets.errors(mac) if mac else {k: math.nan for k in KEYS},
                history=runner.history)
