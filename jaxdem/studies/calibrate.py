"""Calibration of the micro-parameters to macro-property targets (E′, ν′, UCS, UTS), as a
PFC user does it by hand, automated (issue 16, part 2).

Parameters: E_c = Ē_c (tied), r = k_n/k_s = k̄_n/k̄_s (tied), the mean bond strengths σ̄_c
and τ̄_c (Gaussian, std 10 % of the mean) and β (given, or found from UCS/UTS).

Method:
* elastic constants: the static solve of :mod:`jaxdem.analysis.stiffness` (closed contacts,
  sliding contacts and platen contacts found at the middle of the read-out window) is the
  predictor; an optax (Adam) fit of (log E_c, log r) through its implicit gradient meets the
  targets. It does not reproduce the dynamic test exactly, so each round's simulations
  measure the correction (E_dyn/E_static, ν_dyn − ν_static) and the fit is redone with it.
* strengths: with σ̄_c = s and τ̄_c = q s, UTS ≈ s a(q) and UCS/UTS ≈ g(q) (the response is
  nearly homogeneous of degree one in the strengths; β sets g's plateau). Each round runs a
  few candidates (s, q) as one batched compression call and one batched tension call
  (:func:`jaxdem.labtests.runner.run_tests`); a log–log secant on the measured ratio gives q
  (or β when β is to be found), and the measured UTS and UCS scale s
  (:func:`_next_strengths`). When a round's candidates, differing in q only, give one ratio
  (the UCS does not respond to τ̄_c, as at β = ∞), q is left as it is and later rounds run
  one candidate.
* final check: the best candidate over the bond-strength seeds, mean and spread.

Every simulation is recorded (parameters, read-outs, wall time) in the result's history.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.setup import Setup
from jaxdem.physics.materials import Material, Strength
from jaxdem.specimens.assembly import Assembly

KEYS = ("young_modulus", "poisson_ratio", "ucs", "uts")
UNITS = {"young_modulus": "Pa", "poisson_ratio": "1", "ucs": "Pa", "uts": "Pa"}


@dataclasses.dataclass(frozen=True)
class Targets:
    """Macro-property targets: ``young_modulus`` E′ [Pa], ``poisson_ratio`` ν′ [-] (None: not
    a target, k_n/k_s is kept at the start's), ``ucs`` and ``uts`` [Pa] (magnitudes)."""

    young_modulus: float
    poisson_ratio: float | None
    ucs: float
    uts: float

    def __post_init__(self) -> None:
        check_range("young_modulus [Pa]", self.young_modulus, 1e6, 1e13, low_open=True)
        if self.poisson_ratio is not None:
            check_range("poisson_ratio", self.poisson_ratio, 0.0, 1.0, low_open=True,
                        high_open=True)
        check_range("ucs [Pa]", self.ucs, 0.0, 1e10, low_open=True)
        check_range("uts [Pa]", self.uts, 0.0, 1e10, low_open=True)
        if self.uts >= self.ucs:
            raise ValueError(f"uts must be below ucs, got {self.uts:g} Pa >= {self.ucs:g} Pa")

    @property
    def keys(self) -> tuple[str, ...]:
        """The read-outs that are targets."""
        return tuple(k for k in KEYS if getattr(self, k) is not None)

    def errors(self, macro: dict) -> dict:
        """Relative error of each targeted read-out against its target."""
        return {k: macro[k] / getattr(self, k) - 1.0 for k in self.keys}


@dataclasses.dataclass(frozen=True)
class Micro:
    """Micro-parameters: ``e_c`` E_c = Ē_c [Pa], ``ratio`` k_n/k_s = k̄_n/k̄_s [-],
    ``sigma_c`` σ̄_c and ``tau_c`` τ̄_c mean bond strengths [Pa] (std 10 %), ``beta`` β."""

    e_c: float = 50e9
    ratio: float = 4.0
    sigma_c: float = 20e6
    tau_c: float = 100e6
    beta: float = math.inf

    def material(self, base: Material = Material()) -> Material:
        """``base`` with the tied moduli and ratios."""
        return dataclasses.replace(base, contact_modulus=self.e_c, bond_modulus=self.e_c,
                                   contact_stiffness_ratio=self.ratio,
                                   bond_stiffness_ratio=self.ratio)

    def strengths(self) -> tuple[Strength, Strength]:
        """(normal, shear) Gaussian laws, std 10 % of the mean."""
        return (Strength.gaussian(self.sigma_c, 0.1 * self.sigma_c),
                Strength.gaussian(self.tau_c, 0.1 * self.tau_c))


class Runner:
    """Runs candidates as batched compression and tension calls and keeps the history.

    Args:
        a: the specimen.
        loading: one loading for both modes (None: each mode's default).
        base: the material the micro-parameters are put into (friction, λ̄, density, ...).
        method: the name written in each history row.
        batch_size: members per batched call, sharded over the local devices where they
            divide it; None: one per CPU device, 64 on an accelerator
            (:func:`jaxdem.studies.maps.default_batch_size`).
    """

    def __init__(self, a: Assembly, loading: Loading | None = None,
                 base: Material = Material(), method: str = "calibrate",
                 batch_size: int | None = None) -> None:
        from jaxdem.labtests.runner import batch_length
        from jaxdem.studies.maps import default_batch_size

        self.a, self.loading, self.base, self.method = a, loading, base, method
        self.batch_size = default_batch_size() if batch_size is None else batch_size
        # checked here, not only by run_tests: calibrate's static solve comes first
        batch_length(1, self.batch_size)
        self.history: list[dict] = []
        self.t0 = time.perf_counter()

    @property
    def simulations(self) -> int:
        return len(self.history)

    def run(self, micros: list[Micro], seeds: list[int] | None = None, stage: str = "") -> list:
        """Compression and tension of every candidate (and seed), in batched calls of
        ``batch_size`` members.

        Returns:
            Per candidate × seed (candidate-major): the macro dict (E′, ν′ from the
            compression test, UCS, UTS).
        """
        import jax

        from jaxdem.labtests.runner import run_tests, time_step
        from jaxdem.labtests.uniaxial import Uniaxial

        seeds = [0] if seeds is None else list(seeds)
        members = [(m, s) for m in micros for s in seeds]
        soft = any(not math.isinf(m.beta) for m in micros)
        out = [dict() for _ in members]
        for mode in ("compression", "tension"):
            test = Uniaxial(mode)
            setups = [Setup(self.a, beta=m.beta, material=m.material(self.base),
                            strengths=m.strengths(), seed=s, loading=self.loading,
                            softening=soft) for m, s in members]
            # one time step for the batch: the stiffest member's
            dt = min(time_step(test, s)[0] for s in _distinct(setups))
            t = time.perf_counter()
            results = run_tests(test, [s.replace(dt=dt) for s in setups],
                                batch_size=self.batch_size, devices=jax.local_device_count())
            wall = (time.perf_counter() - t) / len(setups)
            for k, ds in enumerate(results):
                at = ds.attrs
                if mode == "compression":
                    out[k].update(young_modulus=float(at["young_modulus_pa"]),
                                  poisson_ratio=float(at["poisson_ratio"]),
                                  ucs=float(at["peak_stress_pa"]))
                else:
                    out[k]["uts"] = float(at["peak_stress_pa"])
                m, s = members[k]
                self.history.append(dict(
                    method=self.method, stage=stage, mode=mode, seed=s, e_c=m.e_c,
                    ratio=m.ratio, sigma_c=m.sigma_c, tau_c=m.tau_c, beta=m.beta,
                    peak_stress=float(at["peak_stress_pa"]),
                    young_modulus=float(at["young_modulus_pa"]),
                    poisson_ratio=float(at["poisson_ratio"]), wall_time=wall,
                    elapsed=time.perf_counter() - self.t0))
        return out


def _distinct(setups: list[Setup]) -> list[Setup]:
    """One set-up per distinct material (the time step depends on the material only)."""
    seen, out = set(), []
    for s in setups:
        if s.material not in seen:
            seen.add(s.material)
            out.append(s)
    return out


class ElasticFit:
    """The static solve as predictor of (E′, ν′), with a measured correction, fitted by
    optax (Adam) through its implicit gradient.

    Args:
        a: the specimen.
        targets: the targets (E′, ν′, and UCS for the read-out strain 0.3 UCS/E′).
        start: start of the fit (E_c, r).
        base: the material (friction μ of the contacts).
    """

    def __init__(self, a: Assembly, targets: Targets, start: Micro,
                 base: Material = Material()) -> None:
        from jaxdem.analysis.stiffness import closed_set, static_model

        t = time.perf_counter()
        self.targets = targets
        self.model = static_model(Setup(a, material=start.material(base)))
        strain = 0.3 * targets.ucs / targets.young_modulus
        self.active = closed_set(self.model, strain, ratio=start.ratio)
        self.e_factor, self.nu_shift = 1.0, 0.0
        self.solves = 0
        self.history: list[dict] = []
        self.build_s = time.perf_counter() - t

    def predict(self, e_c: float, ratio: float) -> tuple[float, float]:
        """Static (E′ [Pa], ν′), uncorrected."""
        from jaxdem.analysis.stiffness import tangent_moduli

        e, nu = tangent_moduli(self.model, self.active, e_c, ratio)
        self.solves += 1
        return float(e), float(nu)

    def correct(self, e_c: float, ratio: float, measured: dict) -> None:
        """Set the correction from a simulation's (E′, ν′) at (E_c, r)."""
        e, nu = self.predict(e_c, ratio)
        self.e_factor = measured["young_modulus"] / e
        self.nu_shift = measured["poisson_ratio"] - nu

    def fit(self, e_c: float, ratio: float, steps: int = 60, lr: float = 0.08
            ) -> tuple[float, float]:
        """Adam on θ = (log E_c, log r) of the squared relative errors of the corrected
        static prediction; without a ν′ target r is kept and E_c is scaled (E′ ∝ E_c).

        Returns:
            (E_c [Pa], r).
        """
        import jax
        import jax.numpy as jnp
        import optax

        from jaxdem.analysis.stiffness import tangent_moduli

        tg = self.targets
        e_scale = tg.young_modulus

        if tg.poisson_ratio is None:
            # r is kept; E′ ∝ E_c at a fixed r (the static solve is linear): one solve
            e, _ = self.predict(e_c, ratio)
            self.history.append(dict(steps=1, loss=0.0, e_factor=self.e_factor,
                                     nu_shift=self.nu_shift, wall_time=0.0))
            return e_c * tg.young_modulus / (self.e_factor * e), ratio

        def loss(theta):
            e, nu = tangent_moduli(self.model, self.active, e_scale * jnp.exp(theta[0]),
                                   jnp.exp(theta[1]))
            return ((self.e_factor * e / tg.young_modulus - 1.0) ** 2
                    + ((nu + self.nu_shift - tg.poisson_ratio) / tg.poisson_ratio) ** 2)

        grad = jax.jit(jax.value_and_grad(loss))
        opt = optax.adam(lr)
        theta = jnp.array([math.log(e_c / e_scale), math.log(ratio)])
        state = opt.init(theta)
        t = time.perf_counter()
        done = 0
        for _ in range(steps):
            value, g = grad(theta)
            done += 1
            self.solves += 1
            updates, state = opt.update(g, state)
            theta = optax.apply_updates(theta, updates)
            theta = theta.at[1].set(jnp.clip(theta[1], math.log(0.2), math.log(50.0)))
            if float(value) < 1e-8:
                break
        self.history.append(dict(steps=done, loss=float(value), e_factor=self.e_factor,
                                 nu_shift=self.nu_shift, wall_time=time.perf_counter() - t))
        return float(e_scale * jnp.exp(theta[0])), float(jnp.exp(theta[1]))


def _within(targets: Targets, macro: dict, tolerance: float) -> bool:
    return all(abs(v) <= tolerance for v in targets.errors(macro).values())


def _worst(targets: Targets, macro: dict) -> float:
    return max(abs(v) for v in targets.errors(macro).values())


def _secant(xs: np.ndarray, ys: np.ndarray, target: float, lo: float, hi: float) -> float:
    """x where the least-squares line of log y against log x reaches ``target``, clipped to
    [lo, hi]; the nearest point's x when y does not vary."""
    lx, ly = np.log(xs), np.log(ys)
    if len(np.unique(lx)) < 2 or abs(np.polyfit(lx, ly, 1)[0]) < 1e-3:
        return float(xs[np.argmin(np.abs(ly - math.log(target)))])
    slope, icpt = np.polyfit(lx, ly, 1)
    return float(np.clip(math.exp((math.log(target) - icpt) / slope), lo, hi))


def _flat(ratios, tol: float = 1e-3) -> bool:
    """Whether a round's UCS/UTS ratios agree within ``tol`` (relative)."""
    r = np.asarray(ratios, float)
    return bool(r.max() <= (1.0 + tol) * r.min())


def _next_strengths(near: list[tuple[float, float, float, dict]], targets: Targets,
                    find_beta: bool, at: float | None = None) -> tuple[float, float]:
    """The next round's (q = τ̄_c/σ̄_c, or β when ``find_beta``) and σ̄_c [Pa] from the last
    round's points (σ̄_c, q, β, macro-properties of seed 0); ``at``: hold q (or β) there
    instead of moving it along the secant.

    q (or β) is the least-squares secant of log(UCS/UTS) against its log that reaches the
    target ratio (:func:`_secant`). UTS/σ̄_c and the ratio ρ are read there (interpolated; ρ
    from the secant's line), and σ̄_c is set so that UCS and UTS miss their targets by equal
    and opposite relative errors (the errors the tolerance is on): with ρ* the target ratio,
    σ̄_c = (UTS_target / (UTS/σ̄_c)) · 2ρ*/(ρ* + ρ), so that UTS/UTS_target = 2ρ*/(ρ* + ρ)
    and UCS/UCS_target = 2ρ/(ρ* + ρ). Where the ratio reaches its target this is the σ̄_c
    that gives the target UTS; where it cannot (at β = ∞ the UCS of these packings does not
    respond to τ̄_c, docs/calibration.md), it is the σ̄_c with the smallest worse error of the
    two, not the one that puts the whole miss on the UCS.
    """
    target = targets.ucs / targets.uts
    ratios = np.array([p[3]["ucs"] / p[3]["uts"] for p in near])
    xs = np.array([p[2] if find_beta else p[1] for p in near])
    x = _secant(xs, ratios, target, xs.min() / 4, xs.max() * 4) if at is None else float(at)
    order = np.argsort(xs)
    lx = np.log(xs[order])
    per_s = float(np.exp(np.interp(math.log(x), lx,
                                   np.log([near[k][3]["uts"] / near[k][0] for k in order]))))
    if len(np.unique(lx)) > 1:
        slope, icpt = np.polyfit(np.log(xs), np.log(ratios), 1)
        there = float(np.exp(icpt + slope * math.log(x)))
    else:
        there = float(ratios.mean())
    return x, targets.uts / per_s * 2.0 * target / (target + there)


def calibrate(a: Assembly, targets: Targets, beta: float | None = 0.1,
              seeds: list[int] = (0, 1, 2), tolerance: float = 0.05,
              max_simulations: int = 30, start: Micro | None = None,
              loading: Loading | None = None, base: Material = Material(),
              candidates: int = 3, static_correction: tuple[float, float] = (1.0, 0.0),
              spread: float = 2.0, progress: bool = False, batch_size: int | None = None):
    """Calibrate E_c = Ē_c, r, σ̄_c, τ̄_c (and β when ``beta`` is None) to ``targets``.

    Args:
        a: the specimen (2D or 3D).
        targets: E′ [Pa], ν′ (or None), UCS [Pa], UTS [Pa].
        beta: the softening coefficient β (> 0, inf); None: found from UCS/UTS with
            τ̄_c = 10 σ̄_c (tensile bond failure, as the thesis' calibrations).
        seeds: bond-strength seeds of the final check (mean and spread).
        tolerance: relative tolerance on each of the four read-outs (0, 1).
        max_simulations: the most simulations in all (a compression or a tension run of one
            member is one).
        start: the first guess (default :class:`Micro` with E_c = 50 GPa, r = 4,
            σ̄_c = 2 UTS, τ̄_c = 10 σ̄_c).
        loading: one loading for both modes (None: each mode's default).
        base: the other micro-parameters (friction, λ̄, density).
        candidates: candidates per batched round (≥ 2).
        static_correction: the static solve's correction (E_dyn/E_static, ν_dyn − ν_static)
            at the start, as an earlier calibration on the same specimen measured it (a warm
            start); (1, 0) uncorrected.
        spread: the first round's spread of the candidates around the estimate: factors
            1/spread … spread on β (or τ̄_c/σ̄_c), (1, 16].
        progress: print a line per round.
        batch_size: members per batched call; None: one per CPU device (a batch on one
            CPU core is slower per member than its members alone, docs/engine_notes.md),
            64 on an accelerator.

    Returns:
        An xarray Dataset: the calibrated micro-parameters (attributes ``e_c_pa``, ``ratio``,
        ``sigma_c_pa``, ``tau_c_pa``, ``beta``), the macro-properties over ``seed``
        (``young_modulus``, ``poisson_ratio``, ``ucs``, ``uts``, with ``*_mean``,
        ``*_std`` and ``*_error`` attributes), the history over ``run`` (every simulation:
        its stage, mode, seed, parameters, read-outs and wall time), ``converged``,
        ``simulations``, ``static_solves``, ``wall_time_s`` and provenance.
    """
    check_range("tolerance", tolerance, 0.0, 1.0, low_open=True, high_open=True)
    check_range("max_simulations", max_simulations, 2, 10**6)
    check_range("candidates", candidates, 2, 64)
    check_range("spread", spread, 1.0, 16.0, low_open=True)
    check_range("static_correction[0] (E_dyn/E_static)", static_correction[0], 0.0, 100.0,
                low_open=True)
    check_range("static_correction[1] (ν_dyn − ν_static)", static_correction[1], -1.0, 1.0)
    seeds = list(dict.fromkeys(int(s) for s in seeds))
    if not seeds:
        raise ValueError("seeds: give at least one seed")
    find_beta = beta is None
    if not find_beta:
        check_range("beta", beta, 0.0, math.inf, low_open=True)
    t0 = time.perf_counter()
    if start is None:
        start = Micro(sigma_c=2.0 * targets.uts, tau_c=20.0 * targets.uts,
                      beta=0.1 if find_beta else beta)
    runner = Runner(a, loading, base, batch_size=batch_size)
    fit = ElasticFit(a, targets, start, base)
    fit.e_factor, fit.nu_shift = float(static_correction[0]), float(static_correction[1])
    e_c, ratio = fit.fit(start.e_c, start.ratio)
    s, q, b = start.sigma_c, start.tau_c / start.sigma_c, start.beta
    points: list[tuple[float, float, float, dict]] = []  # (s, q, beta, macro) of seed 0
    best: tuple[Micro, dict] | None = None
    rounds = 0
    log = print if progress else (lambda *_: None)
    # the spread of the round's candidates around the estimate, narrowed as it converges
    n_cand = candidates  # 1 once the ratio is found not to respond to q
    while runner.simulations + 2 * n_cand <= max_simulations - 2 * len(seeds):
        rounds += 1
        factors = np.geomspace(1.0 / spread, spread, n_cand) if n_cand > 1 else np.ones(1)
        if find_beta:
            micros = [Micro(e_c, ratio, s, q * s, float(b * f)) for f in factors]
        else:
            micros = [Micro(e_c, ratio, s, q * s, b) for f in factors]
            micros = [dataclasses.replace(m, tau_c=float(m.sigma_c * q * f))
                      for m, f in zip(micros, factors, strict=True)]
        macros = runner.run(micros, stage=f"round {rounds}")
        for m, mac in zip(micros, macros, strict=True):
            points.append((m.sigma_c, m.tau_c / m.sigma_c, m.beta, mac))
            if best is None or _worst(targets, mac) < _worst(targets, best[1]):
                best = (m, mac)
        log(f"round {rounds}: " + "; ".join(
            f"q={mm.tau_c / mm.sigma_c:.3g} b={mm.beta:.3g} E={mc['young_modulus'] / 1e9:.2f} "
            f"nu={mc['poisson_ratio']:.3f} UCS={mc['ucs'] / 1e6:.2f} UTS={mc['uts'] / 1e6:.2f}"
            for mm, mc in zip(micros, macros, strict=True)))
        if _within(targets, best[1], tolerance):
            break
        # elastic: the correction measured by this round's compression runs, then the fit
        mean = {k: float(np.mean([mc[k] for mc in macros])) for k in KEYS}
        fit.correct(e_c, ratio, mean)
        e_c, ratio = fit.fit(e_c, ratio, steps=40)
        # strengths: the ratio's secant in q (or β), then s from UTS and UCS together
        near = points[-n_cand:]
        # no response to q: it stays, and later rounds run one candidate
        hold = not find_beta and n_cand > 1 and _flat([p[3]["ucs"] / p[3]["uts"]
                                                        for p in near])
        x, s = _next_strengths(near, targets, find_beta, at=q if hold else None)
        if hold:
            n_cand = 1
        if find_beta:
            b = x
        else:
            q = x
        spread = max(1.0 + 0.5 * (spread - 1.0), 1.1)
        best_err = _worst(targets, best[1])
        spread = min(spread, 1.0 + max(best_err, 0.5 * tolerance))
    # final check: the best candidate (or the last estimate) over the seeds
    final = best[0] if best is not None and _within(targets, best[1], tolerance) else \
        Micro(e_c, ratio, s, q * s, b)
    checks = runner.run([final], seeds=seeds, stage="final check")
    stats = {k: np.array([c[k] for c in checks]) for k in KEYS}
    means = {k: float(v.mean()) for k, v in stats.items()}
    errors = targets.errors(means)
    converged = all(abs(v) <= tolerance for v in errors.values())
    return _dataset(a, targets, final, seeds, stats, errors, converged, runner, fit, rounds,
                    tolerance, max_simulations, find_beta, time.perf_counter() - t0)


def history_variables(history: list[dict]) -> dict:
    """The history rows as variables over ``run``."""
    cols = ("method", "stage", "mode", "seed", "e_c", "ratio", "sigma_c", "tau_c", "beta",
            "peak_stress", "young_modulus", "poisson_ratio", "wall_time", "elapsed")
    units = dict(e_c="Pa", sigma_c="Pa", tau_c="Pa", peak_stress="Pa", young_modulus="Pa",
                 wall_time="s", elapsed="s")
    out = {}
    for c in cols:
        v = np.array([h[c] for h in history])
        if v.dtype.kind in "U":
            v = v.astype(str)
        out[f"history_{c}"] = ("run", v, {"units": units[c]} if c in units else {})
    return out


def _dataset(a, targets, final, seeds, stats, errors, converged, runner, fit, rounds,
             tolerance, max_simulations, find_beta, wall):
    import xarray as xr

    data = {k: ("seed", v, {"units": UNITS[k]}) for k, v in stats.items()}
    data.update(history_variables(runner.history))
    attrs = dict(e_c_pa=final.e_c, bond_modulus_pa=final.e_c, ratio=final.ratio,
                 sigma_c_pa=final.sigma_c, sigma_c_std_pa=0.1 * final.sigma_c,
                 tau_c_pa=final.tau_c, tau_c_std_pa=0.1 * final.tau_c, beta=final.beta,
                 beta_found=int(find_beta), converged=int(converged), tolerance=tolerance,
                 max_simulations=max_simulations, simulations=runner.simulations,
                 rounds=rounds, static_solves=fit.solves, static_build_s=fit.build_s,
                 static_e_factor=fit.e_factor, static_nu_shift=fit.nu_shift,
                 wall_time_s=wall, n_particles=a.n_particles, n_bonds=a.n_bonds, dim=a.dim,
                 **{f"target_{k}": getattr(targets, k) for k in targets.keys},
                 **{f"{k}_mean": float(np.mean(v)) for k, v in stats.items()},
                 **{f"{k}_std": float(np.std(v)) for k, v in stats.items()},
                 **{f"{k}_error": float(errors[k]) for k in targets.keys},
                 **provenance(f"jaxdem.studies.calibrate.calibrate(targets={targets!r}, "
                              f"seeds={seeds})"))
    return xr.Dataset(data, coords={"seed": seeds}, attrs=attrs)
