"""Numerical laboratory tests of the thesis' Chapter II: unconfined compression and direct
tension (UCS, UTS), and their confined versions (servo-controlled lateral stress).

Set-ups follow MODEL.md §14.2–14.4: two frictionless rigid platens load a compression specimen
with a velocity ramped to its terminal value; a tension specimen is pulled by grip layers
(particles whose centres lie within two mean diameters of either end) given the opposite
axial velocities (A17: walls cannot pull); confinement is a servo on the lateral walls (2D) or
a cylindrical sleeve (3D), installed first (stage 1: the specimen is brought to the confining
stress and equilibrium) and held while the specimen is loaded (stage 2).

Read-outs (compression positive, SI):
* axial stress σ = P/A, with P the mean of the two platen loads (or of the two grip
  reactions), A = W·t (2D, t = 1 m) or πD²/4 (3D);
* axial strain = platen approach / H (compression), or the grips' separation change / their
  initial distance (tension; the grips are rigid, so the strain is that of the part between);
* lateral strain = change of the specimen's width (2D: mean x-displacement of the outermost
  particle layer on each side; 3D: mean radial displacement of the outer shell) over its
  initial width, measured on the middle half of the height (MODEL.md §14.2).

Each test returns an xarray Dataset (dimension ``record``; the crack catalog on ``crack``).
"""

from __future__ import annotations

import dataclasses
import math
import time

import jax.numpy as jnp
import numpy as np

from jaxdem import __version__
from jaxdem.analysis.elastic import elastic_constants, peak
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import RunResult, restarted, run
from jaxdem.engine.records import crack_catalog, crack_variables
from jaxdem.engine.scene import build_scene
from jaxdem.physics.materials import Material, Strength, contact_stiffness, scaled_strength
from jaxdem.physics.particles import make_particles, prescribe
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import Assembly

MODES = ("compression", "tension")

# Table 2.2 (2D) and the 3D set of the issue: mean normal bond strength [Pa] per β; other β
# are scaled from 50 MPa by Eq. 10.
THESIS_NORMAL_STRENGTH = {0.015: 6e6, 0.1: 15e6, math.inf: 50e6}


def thesis_strengths(beta: float) -> tuple[Strength, Strength]:
    """Normal and shear bond strength laws of Table 2.2 for ``beta`` (Gaussian, std 10 % of the
    mean; shear 320 ± 32 MPa); β not in the table: Eq. 10 from σ̄_c(∞) = 50 MPa."""
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    mean = THESIS_NORMAL_STRENGTH.get(beta, scaled_strength(50e6, beta))
    return Strength.gaussian(mean, 0.1 * mean), Strength.gaussian(320e6, 32e6)


@dataclasses.dataclass(frozen=True)
class Loading:
    """How a specimen is loaded and when the test stops.

    ``velocity`` [m/s] terminal speed of each platen (or grip), reached over ``ramp_steps``
    steps (the thesis ramps 0.05 m/s in 0.005 m/s increments, MODEL.md §14.1); the test stops
    when the stress has fallen below ``stop_fraction`` of its peak, or after ``max_steps``;
    ``record_every`` steps between records; ``safety`` the time-step safety factor;
    ``confine_steps`` the most steps of a first stage (confinement, or a Brazilian disk's
    seating); ``seating_stress`` [Pa] the nominal stress a Brazilian disk is first seated at
    between servo-held walls (0: no seating stage); ``wall_friction`` μ_w of the Brazilian
    loading walls (the platens of the uniaxial tests are frictionless, A16).

    Accuracy knobs of the time integration and contact search (defaults: none of them
    changes anything; see :mod:`jaxdem.studies.accuracy` for what they cost and save):
    ``density_scale`` s ≥ 1 density scaling (inertial masses raised so that the critical
    step, and with it the time step, is s × the unscaled one; quasi-static only, it slows
    waves s-fold); ``skin`` the neighbor-list skin as a fraction of the mean radius (None:
    the scene's 0.1); ``rebuild_at`` the rebuild test, the fraction of the skin a particle
    may move before the free-contact list is rebuilt (0.5 is exact; unbatched runs only,
    :class:`jaxdem.physics.neighbors.NeighborSpec`).
    """

    velocity: float = 0.05
    ramp_steps: int = 2000
    stop_fraction: float = 0.7
    max_steps: int = 400_000
    record_every: int = 100
    safety: float = 0.8
    confine_steps: int = 40_000
    seating_stress: float = 0.0
    wall_friction: float = 0.0
    density_scale: float = 1.0
    skin: float | None = None
    rebuild_at: float = 0.5

    def __post_init__(self) -> None:
        check_range("velocity [m/s]", self.velocity, 0.0, 50.0, low_open=True)
        check_range("ramp_steps", self.ramp_steps, 0, 10**8)
        check_range("stop_fraction", self.stop_fraction, 0.0, 1.0, high_open=True)
        check_range("max_steps", self.max_steps, 1, 10**10)
        check_range("record_every", self.record_every, 1, 10**6)
        check_range("safety", self.safety, 0.0, 1.0, low_open=True)
        check_range("confine_steps", self.confine_steps, 1, 10**10)
        check_range("seating_stress [Pa]", self.seating_stress, 0.0, 1e8)
        check_range("wall_friction", self.wall_friction, 0.0, 10.0)
        check_range("density_scale", self.density_scale, 1.0, 1e4)
        if self.skin is not None:
            check_range("skin [mean radii]", self.skin, 0.0, 10.0, low_open=True)
        check_range("rebuild_at", self.rebuild_at, 0.0, 1.0, low_open=True)

    def scene_kwargs(self, radius: np.ndarray) -> dict:
        """The keywords of :func:`jaxdem.engine.scene.build_scene` for the accuracy knobs, given the
        particle radii [m] (the skin is a fraction of their mean)."""
        return dict(density_scale=self.density_scale, rebuild_at=self.rebuild_at,
                    skin=None if self.skin is None else self.skin * float(np.mean(radius)))


def check_precision(mode: str, dtype) -> None:
    """Refuse float32 where the time–error front measured it above 2 %: direct tension, whose
    UTS float32 read 1.1–2.0 % high against float64 whenever the loading was slow enough to be
    converged (1.13 % at the reference, 2.00 % at :func:`default_loading`'s setting);
    compression (E, UCS) and the Brazilian BTS stayed within 0.4 %."""
    if mode == "tension" and jnp.dtype(dtype) == jnp.float32:
        raise ValueError("dtype: float32 is refused for tension tests (UTS 1.1-2.0 % off "
                         "float64 at converged loading rates); use float64")


def default_loading(mode: str = "compression") -> Loading:
    """The default loading of the uniaxial tests, picked from the time–error front of issue 5
    (:mod:`jaxdem.studies.accuracy`, ``results/time_error_front.json``; errors against a converged
    reference: float64, safety 0.2, platens at 1/4 speed, 32,000-step ramp):

    * compression: platens at 0.05 m/s, density scaling × 2 — E 0.41 %, UCS 0.66 % off the
      reference in 8,700 steps to the stop, where the former default (no scaling) took
      16,100 (0.39 %, 0.02 %);
    * tension: grips at 0.0125 m/s, time-step safety 1.0, density scaling × 2 — UTS 0.33 %
      off in 5,000 steps; at 0.05 m/s the UTS read 11.5 % high (it rises with the loading
      rate), and only a quarter of that speed brought it under 2 %.

    Both measured on the 25 × 50 mm specimen at β = 0.1; faster settings under 2 % exist for
    compression (density × 8: E 1.58 %) but leave no margin for larger specimens."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if mode == "compression":
        return Loading(density_scale=2.0)
    return Loading(velocity=0.0125, safety=1.0, density_scale=2.0)


@dataclasses.dataclass(frozen=True)
class Specimen:
    """Geometry of a specimen read from its assembly: ``axis`` the loading axis (last), ``lo``,
    ``hi`` bounding box [m], ``height`` H, ``width`` W (2D) or diameter D (3D), ``area`` A,
    ``centre`` of the cross-section."""

    dim: int
    lo: np.ndarray
    hi: np.ndarray
    height: float
    width: float
    area: float
    centre: np.ndarray


def specimen_geometry(a: Assembly) -> Specimen:
    """Height, width (2D) or diameter (3D, a cylinder along z) and loaded area of a specimen."""
    lo, hi = a.bounds()
    d = a.dim
    h = float(hi[-1] - lo[-1])
    centre = 0.5 * (lo + hi)
    if d == 2:
        w = float(hi[0] - lo[0])
        area = w * 1.0
    else:
        rho = np.linalg.norm(a.position[:, :2] - centre[:2], axis=1) + a.radius
        w = 2.0 * float(rho.max())
        area = math.pi * w**2 / 4.0
    return Specimen(d, lo, hi, h, w, area, centre)


def _lateral_probe(a: Assembly, g: Specimen) -> np.ndarray:
    """Weights w [n, d] with Σ w·u = change of the specimen's width (2D) or of its radius (3D),
    over the outermost layer on the middle half of the height."""
    x, r = a.position, a.radius
    layer = float(r.mean())
    mid = np.abs(x[:, -1] - g.centre[-1]) <= 0.25 * g.height
    w = np.zeros_like(x)
    if g.dim == 2:
        left = mid & (x[:, 0] - r <= g.lo[0] + layer)
        right = mid & (x[:, 0] + r >= g.hi[0] - layer)
        w[left, 0] = -1.0 / left.sum()
        w[right, 0] = 1.0 / right.sum()
        return w
    d = x[:, :2] - g.centre[:2]
    rho = np.linalg.norm(d, axis=1)
    shell = mid & (rho + r >= 0.5 * g.width - layer)
    w[shell, :2] = d[shell] / rho[shell, None] / shell.sum()
    return w


def _grips(a: Assembly, g: Specimen) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the bottom and top grip layers: centres within two mean diameters of an end."""
    depth = 4.0 * float(a.radius.mean())
    z = a.position[:, -1]
    return z <= g.lo[-1] + depth, z >= g.hi[-1] - depth


def _servo_gain(kn: float, face: float, rmean: float, dim: int, dt: float) -> float:
    """Servo gain [m/(s·N)]: the wall moves at most half of what its contacts absorb in a step
    (PFC's relaxation factor 0.5)."""
    n_contacts = max(face / (2.0 * rmean) ** (dim - 1), 1.0)
    return 0.5 / (kn * n_contacts * dt)


def _build(a: Assembly, mode: str, beta: float, material: Material, strengths, seed: int,
           loading: Loading, confining: float, stage: int, dt: float | None, dtype,
           softening: bool | None = None):
    """The scene of one stage: 1 brings the specimen to the confining stress, 2 loads it."""
    g = specimen_geometry(a)
    d = a.dim
    p = make_particles(a.position, a.radius, density=a.density, dtype=dtype)
    ax = np.zeros(d)
    ax[-1] = 1.0
    v = loading.velocity if stage == 2 else 0.0
    rmean = float(a.radius.mean())
    kn = float(np.max(contact_stiffness(material, a.radius, a.radius, d)[0]))
    walls: list[Wall] = []
    probes = [_lateral_probe(a, g)]
    dt_guess = dt if dt is not None else 1e-7
    if mode == "compression":
        if stage == 1:
            gain = _servo_gain(kn, g.area, rmean, d, dt_guess)
            kw = dict(servo=True, target_load=confining * g.area, gain=gain, vmax=0.5)
            walls += [Wall.plane(tuple(g.lo), tuple(ax), **kw),
                      Wall.plane(tuple(g.hi), tuple(-ax), **kw)]
        else:
            walls += [Wall.plane(tuple(g.lo), tuple(ax), velocity=tuple(v * ax)),
                      Wall.plane(tuple(g.hi), tuple(-ax), velocity=tuple(-v * ax))]
    else:
        bottom, top = _grips(a, g)
        p = prescribe(p, bottom, tuple(np.where(ax > 0, -v, np.nan)))
        p = prescribe(p, top, tuple(np.where(ax > 0, v, np.nan)))
        grip = np.zeros_like(a.position)
        grip[bottom, -1] = 0.5
        grip[top, -1] = -0.5
        disp = np.zeros_like(a.position)
        disp[top, -1] = 1.0 / top.sum()
        disp[bottom, -1] = -1.0 / bottom.sum()
        probes += [grip, disp]
    if confining > 0:
        if d == 2:
            face = g.height * 1.0
            kw = dict(servo=True, target_load=confining * face,
                      gain=_servo_gain(kn, face, rmean, d, dt_guess), vmax=0.5)
            walls += [Wall.plane((g.lo[0], g.centre[1]), (1.0, 0.0), **kw),
                      Wall.plane((g.hi[0], g.centre[1]), (-1.0, 0.0), **kw)]
        else:
            face = math.pi * g.width * g.height
            walls += [Wall.cylinder(tuple(g.centre), 0.5 * g.width, axis=(0.0, 0.0, 1.0),
                                    inside=True, servo=True, target_load=confining * face,
                                    gain=_servo_gain(kn, face, rmean, d, dt_guess), vmax=0.5)]
    normal, shear = strengths
    records = ("step", "wall_load", "wall_position", "probe_disp", "probe_force",
               "bond_counts", "kinetic_energy")
    return build_scene(p, a.bonds, material=material, beta=beta, normal_strength=normal,
                       shear_strength=shear, seed=seed, walls=walls, dt=dt,
                       safety=loading.safety, ramp_steps=loading.ramp_steps if stage == 2 else 0,
                       records=records if walls else tuple(r for r in records
                                                           if not r.startswith("wall")),
                       record_every=loading.record_every, probes=np.stack(probes),
                       softening=not math.isinf(beta) if softening is None else softening,
                       **loading.scene_kwargs(a.radius)), g


def _curves(rec: dict, mode: str, g: Specimen, confining: float, gauge0: float
            ) -> dict[str, np.ndarray]:
    """Axial stress and strains (compression positive; lateral expansion positive) and the
    lateral stress measured on the confining walls; ``gauge0`` the initial grip distance of
    a tension test (:func:`_gauge`)."""
    d = g.dim
    out = {}
    if mode == "compression":
        load = 0.5 * (rec["wall_load"][:, 0] + rec["wall_load"][:, 1])
        approach = rec["wall_position"][:, 1, d - 1] - rec["wall_position"][:, 0, d - 1]
        out["axial_stress"] = load / g.area
        out["axial_strain"] = (g.height - approach) / g.height
        lateral_walls = slice(2, None)
    else:
        out["axial_stress"] = -rec["probe_force"][:, 1] / g.area
        out["axial_strain"] = -rec["probe_disp"][:, 2] / gauge0
        lateral_walls = slice(0, None)
    width0 = g.width if d == 2 else 0.5 * g.width
    out["lateral_strain"] = rec["probe_disp"][:, 0] / width0
    if confining > 0:
        face = g.height if d == 2 else math.pi * g.width * g.height
        out["lateral_stress"] = rec["wall_load"][:, lateral_walls].mean(1) / face
    return out


def _stop(mode: str, g: Specimen, fraction: float, gauge0: float):
    """Past the peak: the stress in the loading sense (tension positive in a tension test)
    has fallen below ``fraction`` of its positive peak. A confined tension test starts in axial
    compression (the lateral stress squeezes the held grips), so its stress first rises
    through zero."""
    sign = 1.0 if mode == "compression" else -1.0

    def cond(rec: dict) -> bool:
        s = sign * _curves(rec, mode, g, 0.0, gauge0)["axial_stress"]
        top = s.max(initial=0.0)
        k = int(np.argmax(s)) if s.size else 0
        return bool(top > 0 and k < len(s) - 1 and s[-1] < fraction * top)

    return cond


def servo_settled(walls, tol: float = 0.01, persist: int = 1):
    """Stop condition of a first stage: every servo wall of the wall parameters ``walls``
    (gain > 0) within ``tol`` of its target load for the last ``persist`` records."""
    servo = np.asarray(walls.gain) > 0
    targets = np.asarray(walls.target)[servo]

    def cond(rec: dict) -> bool:
        load = rec["wall_load"][-persist:][:, servo]
        return bool(len(load) == persist and np.all(np.abs(load - targets) <= tol * targets))

    return cond


def uniaxial(a: Assembly, mode: str = "compression", beta: float = math.inf,
             material: Material = Material(), strengths: tuple[Strength, Strength] | None = None,
             seed: int = 0, loading: Loading | None = None, confining: float = 0.0,
             dt: float | None = None, dtype=jnp.float64, progress: bool = False,
             softening: bool | None = None):
    """Unconfined (``confining = 0``) or confined compression/tension test of a specimen.

    ``mode`` 'compression' (platens) or 'tension' (grips); ``beta`` the softening coefficient;
    ``strengths`` the (normal, shear) bond strength laws (default :func:`thesis_strengths`),
    drawn per bond from ``seed``; ``loading`` default :func:`default_loading` of the mode;
    ``confining`` [Pa] the lateral stress held by servo walls; ``softening`` compiles the
    softening branch even for β = ∞ (as a batch does). float32 is refused for tension
    (:func:`check_precision`).
    Returns an xarray Dataset: ``axial_strain``, ``lateral_strain``, ``axial_stress`` (Pa,
    compression positive), ``n_softening`` (bonds softening now), ``n_damaged`` (N_d),
    ``n_broken`` (N_b) over ``record``; the crack catalog over ``crack``; attributes
    ``peak_stress_pa`` (strength, a magnitude), ``young_modulus_pa``, ``poisson_ratio``
    (pre-peak fit over 10–50 % of the peak, :func:`jaxdem.analysis.elastic.elastic_constants`), the
    counts, ``steps``, ``wall_time_s``, every micro-parameter and the package version.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    check_range("confining [Pa]", confining, 0.0, 1e9)
    loading = default_loading(mode) if loading is None else loading
    check_precision(mode, dtype)
    if a.n_bonds == 0:
        raise ValueError("the assembly has no bonds")
    strengths = thesis_strengths(beta) if strengths is None else strengths
    t0 = time.perf_counter()
    sc, g = _build(a, mode, beta, material, strengths, seed, loading, confining, 2, dt, dtype,
                   softening)
    if confining > 0 and dt is None:  # servo gains are set for the scene's time step
        dt = float(sc.params.dt)
        sc, g = _build(a, mode, beta, material, strengths, seed, loading, confining, 2, dt,
                       dtype, softening)
    dt = float(sc.params.dt)
    state = None
    confine_steps = 0
    if confining > 0:
        sc1, _ = _build(a, mode, beta, material, strengths, seed, loading, confining, 1, dt,
                        dtype, softening)
        r1 = run(sc1, loading.confine_steps, stop=servo_settled(sc1.params.walls),
                 chunk_records=20, progress=progress)
        confine_steps = r1.steps
        # stage 2 starts from stage 1's state: wall positions kept, loading ramp restarted
        state = restarted(r1.state, sc)
    gauge0 = _gauge(a, g, mode)
    res: RunResult = run(sc, loading.max_steps, stop=_stop(mode, g, loading.stop_fraction,
                                                           gauge0),
                         state=state, progress=progress)
    return _result(a, res, mode, beta, material, strengths, seed, loading, confining, g,
                   gauge0, confine_steps, time.perf_counter() - t0)


def _gauge(a: Assembly, g: Specimen, mode: str) -> float:
    """Initial distance over which the axial strain is measured: H (platens) or the distance
    between the grips' centroids (tension)."""
    if mode != "tension":
        return g.height
    bottom, top = _grips(a, g)
    return float(a.position[top, -1].mean() - a.position[bottom, -1].mean())


def _result(a, res, mode, beta, material, strengths, seed, loading, confining, g, gauge0,
            confine_steps, wall_time):
    curves = _curves(res.records, mode, g, confining, gauge0)
    return _dataset(a, res, curves, mode, beta, material, strengths, seed, loading, confining,
                    g, confine_steps, wall_time)


def beta_sweep(a: Assembly, betas: list[float], seeds: list[int] = (0,),
               modes: tuple[str, ...] = MODES, material: Material = Material(),
               loading: Loading | None = None, dtype=jnp.float64, progress: bool = False):
    """UCS and UTS of one specimen for every β × bond-strength seed, each mode as one batched
    call (:func:`jaxdem.engine.loop.run_batch`: one compiled program for all members; the softening
    branch is compiled for all when any β is finite, and β = ∞ members run it with 1/β = 0).

    Returns ``(summary, runs)``: an xarray Dataset over (``mode``, ``beta``, ``seed``) with
    ``peak_stress``, ``young_modulus``, ``poisson_ratio``, ``n_broken_at_peak`` and
    ``strength_ratio`` = UCS/UTS over (``beta``, ``seed``) when both modes ran; and the
    per-member datasets of :func:`uniaxial`, keyed by ``(mode, beta, seed)``.
    """
    import xarray as xr

    from jaxdem.engine.loop import run_batch

    betas = [float(b) for b in betas]
    for b in betas:
        check_range("beta", b, 0.0, math.inf, low_open=True)
    for m in modes:
        if m not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {m!r}")
    soft = any(not math.isinf(b) for b in betas)
    members = [(b, s) for b in betas for s in seeds]
    runs = {}
    given = loading
    for mode in modes:
        loading = default_loading(mode) if given is None else given
        check_precision(mode, dtype)
        t0 = time.perf_counter()
        # the time step depends on geometry and stiffness only (not on β or strengths): the
        # first member's serves them all
        (b0, s0), rest = members[0], members[1:]
        first, g = _build(a, mode, b0, material, thesis_strengths(b0), s0, loading, 0.0, 2,
                          None, dtype, softening=soft)
        dt = float(first.params.dt)
        scenes = [first] + [_build(a, mode, b, material, thesis_strengths(b), s, loading, 0.0,
                                   2, dt, dtype, softening=soft)[0] for b, s in rest]
        gauge0 = _gauge(a, g, mode)
        stop = _stop(mode, g, loading.stop_fraction, gauge0)
        results = run_batch(scenes, loading.max_steps, stops=[stop] * len(scenes),
                            progress=progress)
        wall = time.perf_counter() - t0
        for (b, s), res in zip(members, results, strict=True):
            runs[(mode, b, s)] = _result(a, res, mode, b, material, thesis_strengths(b), s,
                                         loading, 0.0, g, gauge0, 0, wall)
    shape = (len(modes), len(betas), len(seeds))
    fields = {k: np.full(shape, np.nan) for k in ("peak_stress", "young_modulus",
                                                  "poisson_ratio", "n_broken_at_peak")}
    for (mode, b, s), ds in runs.items():
        ix = (list(modes).index(mode), betas.index(b), list(seeds).index(s))
        fields["peak_stress"][ix] = ds.attrs["peak_stress_pa"]
        fields["young_modulus"][ix] = ds.attrs["young_modulus_pa"]
        fields["poisson_ratio"][ix] = ds.attrs["poisson_ratio"]
        fields["n_broken_at_peak"][ix] = ds.attrs["n_broken_at_peak"]
    dims = ("mode", "beta", "seed")
    units = {"peak_stress": "Pa", "young_modulus": "Pa", "poisson_ratio": "1",
             "n_broken_at_peak": "1"}
    summary = xr.Dataset({k: (dims, v, {"units": units[k]}) for k, v in fields.items()},
                         coords={"mode": list(modes), "beta": betas, "seed": list(seeds)},
                         attrs={"n_particles": a.n_particles, "n_bonds": a.n_bonds,
                                "jaxdem_version": __version__,
                                "batched": int(len(members) > 1)})
    if set(modes) == set(MODES):
        summary["strength_ratio"] = (summary.peak_stress.sel(mode="compression")
                                     / summary.peak_stress.sel(mode="tension"))
    return summary, runs


def triaxial(a: Assembly, confining: float, mode: str = "compression", **kw):
    """Confined compression (σ_3 = ``confining``) or confined tension (lateral compression
    σ_1 = ``confining`` [Pa], axial tension by grips): :func:`uniaxial` with a servo-held
    lateral stress."""
    check_range("confining [Pa]", confining, 0.0, 1e9, low_open=True)
    return uniaxial(a, mode=mode, confining=confining, **kw)


def knob_attrs(loading: Loading) -> dict:
    """Result attributes of the accuracy knobs of ``loading`` (the skin in mean radii; the
    scene's default 0.1 when None)."""
    return dict(density_scale=loading.density_scale,
                neighbor_skin_radii=0.1 if loading.skin is None else loading.skin,
                rebuild_at=loading.rebuild_at)


def provenance_attrs(material: Material, a: Assembly) -> dict:
    """Result attributes naming every micro-parameter (``material_*``) and how the assembly
    was made (``assembly_*``), in types netCDF stores."""
    return {**{f"material_{key}": val for key, val in dataclasses.asdict(material).items()},
            **{f"assembly_{key}": (repr(val) if isinstance(val, (list, dict, tuple))
                                   else int(val) if isinstance(val, bool) else val)
               for key, val in a.info.items()}}


def _dataset(a: Assembly, res: RunResult, curves: dict, mode: str, beta: float,
             material: Material, strengths, seed: int, loading: Loading, confining: float,
             g: Specimen, confine_steps: int, wall_time: float):
    import xarray as xr

    sign = 1.0 if mode == "compression" else -1.0
    stress = curves["axial_stress"]
    counts = res.records["bond_counts"]
    data = {
        "step": ("record", res.records["step"].astype(np.int64)),
        "time": ("record", res.records["step"] * float(res.scene.params.dt), {"units": "s"}),
        "axial_strain": ("record", curves["axial_strain"],
                         {"units": "1", "long_name": "axial strain, compression positive"}),
        "lateral_strain": ("record", curves["lateral_strain"],
                           {"units": "1", "long_name": "lateral strain, expansion positive"}),
        "axial_stress": ("record", stress,
                         {"units": "Pa", "long_name": "axial stress, compression positive"}),
        "n_softening": ("record", counts[:, 0], {"long_name": "bonds softening now"}),
        "n_damaged": ("record", counts[:, 1], {"long_name": "bonds ever softened, N_d"}),
        "n_broken": ("record", counts[:, 2], {"long_name": "broken bonds, N_b"}),
        "kinetic_energy": ("record", res.records["kinetic_energy"], {"units": "J"}),
    }
    if "lateral_stress" in curves:
        data["lateral_stress"] = ("record", curves["lateral_stress"],
                                  {"units": "Pa", "long_name": "measured confining stress"})
    cat = crack_catalog(res.scene.params, res.state)
    axes = "xyz"[: a.dim]
    data.update(crack_variables(cat))
    load_s = sign * stress
    k, top = peak(load_s)
    attrs = dict(test=f"{'confined' if confining > 0 else 'unconfined'} {mode}", mode=mode,
                 dim=a.dim, beta=beta, seed=seed, confining_stress_pa=confining,
                 peak_stress_pa=top, peak_index=k, strain_at_peak=float(sign *
                                                                         curves["axial_strain"][k]),
                 n_particles=a.n_particles, n_bonds=a.n_bonds, n_broken_at_peak=int(counts[k, 2]),
                 n_damaged_at_peak=int(counts[k, 1]), steps=res.steps,
                 confine_steps=confine_steps, wall_time_s=wall_time,
                 stepping_time_s=res.wall_time_s, compile_s=res.compile_s,
                 stopped_by=res.stopped_by, height_m=g.height,
                 width_m=g.width, area_m2=g.area, dt_s=float(res.scene.params.dt),
                 dt_crit_s=res.scene.dt_crit, damping=float(res.scene.params.damping),
                 platen_velocity_m_s=loading.velocity, ramp_steps=loading.ramp_steps,
                 stop_fraction=loading.stop_fraction, record_every=loading.record_every,
                 **knob_attrs(loading),
                 normal_strength=repr(dataclasses.asdict(strengths[0])),
                 shear_strength=repr(dataclasses.asdict(strengths[1])),
                 jaxdem_version=__version__, thickness_2d_m=1.0,
                 **provenance_attrs(material, a))
    try:
        el = elastic_constants(sign * curves["axial_strain"], curves["lateral_strain"], load_s,
                               mode=mode)
        attrs.update(young_modulus_pa=el["young_modulus"], poisson_ratio=el["poisson_ratio"],
                     elastic_method=el["method"])
    except ValueError as e:  # too few pre-peak records to fit
        attrs.update(young_modulus_pa=math.nan, poisson_ratio=math.nan, elastic_method=str(e))
    return xr.Dataset(data, coords={"axis": list(axes)}, attrs=attrs)


def failure_envelope(a: Assembly, beta: float = 0.1,
                     compression_confining: tuple[float, ...] = (0.0, 10e6, 20e6, 40e6, 60e6),
                     tension_confining: tuple[float, ...] = (0.0, 10e6, 30e6, 60e6),
                     seed: int = 0, material: Material = Material(),
                     loading: Loading = Loading(stop_fraction=0.85, max_steps=200_000),
                     progress: bool = False):
    """The complete failure envelope of Section 2.3.3 and its Hoek–Brown fit (Table 2.4).

    Confined compression at each σ_3 in ``compression_confining`` [Pa] gives the point
    (σ_3, σ_1 = peak axial stress); confined tension at each lateral compression σ_1 in
    ``tension_confining`` gives (σ_3 = −peak tensile stress, σ_1). The Hoek–Brown envelope
    (Eq. 12) is fitted with σ_c fixed to the simulated UCS (Table 2.4's protocol, MODEL.md
    §14.4) over all points; the equivalent Mohr–Coulomb friction angle matches areas over
    σ_3 ∈ [0, max σ_3] (Hoek et al. 2002, a = 0.5); σ_t is the simulated UTS.
    Returns ``(summary, runs)``: an xarray Dataset with the points over ``test`` and the fit
    in its attributes, and the datasets of every run keyed by ``(mode, confining)``.
    """
    import xarray as xr

    from jaxdem.analysis.elastic import fit_hoek_brown, hb_strength_ratio, mohr_coulomb_equivalent

    if 0.0 not in compression_confining or 0.0 not in tension_confining:
        raise ValueError("compression_confining and tension_confining must include 0 (the "
                         "UCS fixes σ_c and the UTS is σ_t)")
    runs = {}
    s3, s1, modes, conf = [], [], [], []
    for mode, levels in (("compression", compression_confining),
                         ("tension", tension_confining)):
        for c in levels:
            ds = uniaxial(a, mode=mode, beta=beta, material=material, seed=seed,
                          loading=loading, confining=c, progress=progress)
            runs[(mode, c)] = ds
            p = ds.attrs["peak_stress_pa"]
            s3.append(c if mode == "compression" else -p)
            s1.append(p if mode == "compression" else c)
            modes.append(mode)
            conf.append(c)
    ucs = runs[("compression", 0.0)].attrs["peak_stress_pa"]
    uts = runs[("tension", 0.0)].attrs["peak_stress_pa"]
    fit = fit_hoek_brown(np.array(s3), np.array(s1), sigma_c=ucs)
    s3max = max(compression_confining)
    mc = mohr_coulomb_equivalent(ucs, fit["m"], fit["s"], s3max)
    summary = xr.Dataset(
        {"sigma3": ("test", np.array(s3), {"units": "Pa", "long_name": "minor principal"}),
         "sigma1": ("test", np.array(s1), {"units": "Pa", "long_name": "major principal"}),
         "mode": ("test", np.array(modes)),
         "confining": ("test", np.array(conf), {"units": "Pa"})},
        attrs=dict(beta=beta, seed=seed, hb_m=fit["m"], hb_s=fit["s"], hb_sigma_c_pa=ucs,
                   hb_rms_pa=fit["rms"], friction_angle_deg=mc["friction_angle_deg"],
                   cohesion_pa=mc["cohesion"], sigma3_max_pa=s3max, sigma_t_pa=uts,
                   strength_ratio=ucs / uts, hb_strength_ratio=hb_strength_ratio(fit["m"],
                                                                                 fit["s"]),
                   n_particles=a.n_particles, n_bonds=a.n_bonds, jaxdem_version=__version__))
    return summary, runs
