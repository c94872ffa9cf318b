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

from jaxdem.analysis.elastic import elastic_constants, peak
from jaxdem.common.validation import check_range
from jaxdem.labtests.energy import cumulative_work
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.protocol import Stage, loading_of
from jaxdem.labtests.runner import run_test
from jaxdem.labtests.setup import Setup
from jaxdem.physics.materials import Material, Strength, contact_stiffness
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import Assembly

MODES = ("compression", "tension")
RECORDS = ("step", "wall_load", "wall_position", "probe_disp", "probe_force", "bond_counts",
           "kinetic_energy")


def check_precision(mode: str, dtype) -> None:
    """Refuse float32 for direct tension: the time–error front of issue 5 found its UTS up to
    2 % off float64 at converged loading rates, where compression (E, UCS) and the Brazilian
    BTS stay well within that (docs/design_notes.md).

    Args:
        mode: 'compression' or 'tension'.
        dtype: the floating-point type of the run.

    Raises:
        ValueError: float32 in tension.
    """
    if mode == "tension" and jnp.dtype(dtype) == jnp.float32:
        raise ValueError("dtype: float32 is refused for tension tests (UTS 1.1-2.0 % off "
                         "float64 at converged loading rates); use float64")


def default_loading(mode: str = "compression") -> Loading:
    """The default loading of the uniaxial tests (MODEL.md §14.2, §14.3).

    * compression: platens at 0.05 m/s (MODEL.md A18), density scaling × 2;
    * tension: grips at 0.0125 m/s, time-step safety 1.0, density scaling × 2.

    Both picked from the time–error front of issue 5 (:mod:`jaxdem.studies.accuracy`,
    ``results/time_error_front.json``): errors under 2 % against a converged reference, with
    a margin for larger specimens. Tension departs from A18's 0.05 m/s, because the UTS rises
    with the loading rate and only a quarter of that speed brought it under 2 %, and from
    §14.1's time-step factor 0.8, which the slower grips did not need (docs/design_notes.md).

    Args:
        mode: 'compression' or 'tension'.

    Returns:
        The :class:`~jaxdem.labtests.loading.Loading`.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if mode == "compression":
        return Loading(density_scale=2.0)
    return Loading(velocity=0.0125, safety=1.0, density_scale=2.0)


@dataclasses.dataclass(frozen=True)
class Specimen:
    """Geometry of a specimen read from its assembly: ``axis`` the loading axis (last), ``lo``,
    ``hi`` bounding box [m], ``height`` H, ``width`` W (2D) or diameter D (3D), ``area`` A,
    ``centre`` of the cross-section, ``gauge`` the initial length over which the axial strain
    is measured (H; a tension test's distance between its grips' centroids)."""

    dim: int
    lo: np.ndarray
    hi: np.ndarray
    height: float
    width: float
    area: float
    centre: np.ndarray
    gauge: float = 0.0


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


def _real(setup: Setup) -> Assembly:
    """The specimen without its batch padding (:func:`jaxdem.specimens.disks.pad`'s ghosts,
    the last ``setup.ghosts`` particles): the geometry, grips and probes are its own."""
    a = setup.specimen
    if setup.ghosts:
        a = a.subset(np.arange(a.n_particles) < a.n_particles - setup.ghosts)
    return a


def _padded(v: np.ndarray, ghosts: int) -> np.ndarray:
    """A per-particle mask or weight array [n, ...] extended by zeros for ``ghosts`` ghosts."""
    if not ghosts:
        return v
    return np.concatenate([v, np.zeros((ghosts,) + v.shape[1:], v.dtype)])


def _servo_gain(kn: float, face: float, rmean: float, dim: int, dt: float) -> float:
    """Servo gain [m/(s·N)]: the wall moves at most half of what its contacts absorb in a step
    (PFC's relaxation factor 0.5)."""
    n_contacts = max(face / (2.0 * rmean) ** (dim - 1), 1.0)
    return 0.5 / (kn * n_contacts * dt)


@dataclasses.dataclass(frozen=True)
class Uniaxial:
    """Unconfined (``confining`` = 0) or confined compression (platens) or direct tension
    (grips) of a specimen, MODEL.md §14.2–14.4.

    Args:
        mode: 'compression' or 'tension'.
        confining: lateral stress [Pa] held by servo walls (2D) or a sleeve (3D); 0: none.
        hold_grips: confined tension: the grips are held axially while the lateral stress is
            brought up (the default; the specimen then starts the pull under an axial
            compression, about 2ν σ_1 in 3D), or, False, left free axially (it starts the
            pull at zero axial stress).
    """

    mode: str = "compression"
    confining: float = 0.0
    hold_grips: bool = True
    velocity_attr = "platen_velocity_m_s"

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        check_range("confining [Pa]", self.confining, 0.0, 1e9)

    @property
    def name(self) -> str:
        return f"{'confined' if self.confining > 0 else 'unconfined'} {self.mode}"

    def default_loading(self) -> Loading:
        return default_loading(self.mode)

    def check(self, setup: Setup) -> None:
        check_precision(self.mode, setup.dtype)

    def geometry(self, setup: Setup) -> Specimen:
        a = _real(setup)
        g = specimen_geometry(a)
        if self.mode != "tension":
            return dataclasses.replace(g, gauge=g.height)
        bottom, top = _grips(a, g)
        return dataclasses.replace(g, gauge=float(a.position[top, -1].mean()
                                                  - a.position[bottom, -1].mean()))

    def stages(self, setup: Setup) -> tuple[str, ...]:
        return ("confinement", "load") if self.confining > 0 else ("load",)

    def stage(self, setup: Setup, geo: Specimen, name: str, dt: float | None) -> Stage:
        """Stage 'confinement' brings the specimen to the confining stress (platens or held
        grips and the lateral servos); 'load' moves the platens or grips at the loading
        speed while the lateral servos hold the confining stress. A padded batch member's
        ghosts are in no grip and no probe."""
        a = _real(setup)
        gh = setup.ghosts
        loading = loading_of(self, setup)
        d = a.dim
        load = name == "load"
        ax = np.zeros(d)
        ax[-1] = 1.0
        v = loading.velocity if load else 0.0
        rmean = float(a.radius.mean())
        kn = float(np.max(contact_stiffness(setup.material, a.radius, a.radius, d)[0]))
        walls: list[Wall] = []
        probes = [_padded(_lateral_probe(a, geo), gh)]
        prescribed = []
        dt_guess = dt if dt is not None else 1e-7
        if self.mode == "compression":
            if not load:
                gain = _servo_gain(kn, geo.area, rmean, d, dt_guess)
                kw = dict(servo=True, target_load=self.confining * geo.area, gain=gain,
                          vmax=0.5)
                walls += [Wall.plane(tuple(geo.lo), tuple(ax), **kw),
                          Wall.plane(tuple(geo.hi), tuple(-ax), **kw)]
            else:
                walls += [Wall.plane(tuple(geo.lo), tuple(ax), velocity=tuple(v * ax)),
                          Wall.plane(tuple(geo.hi), tuple(-ax), velocity=tuple(-v * ax))]
        else:
            bottom, top = _grips(a, geo)
            grip = np.zeros_like(a.position)
            grip[bottom, -1] = 0.5
            grip[top, -1] = -0.5
            disp = np.zeros_like(a.position)
            disp[top, -1] = 1.0 / top.sum()
            disp[bottom, -1] = -1.0 / bottom.sum()
            bottom, top = _padded(bottom, gh), _padded(top, gh)
            if load or self.hold_grips:
                prescribed = [(bottom, tuple(np.where(ax > 0, -v, np.nan))),
                              (top, tuple(np.where(ax > 0, v, np.nan)))]
            probes += [_padded(grip, gh), _padded(disp, gh)]
        if self.confining > 0:
            if d == 2:
                face = geo.height * 1.0
                kw = dict(servo=True, target_load=self.confining * face,
                          gain=_servo_gain(kn, face, rmean, d, dt_guess), vmax=0.5)
                walls += [Wall.plane((geo.lo[0], geo.centre[1]), (1.0, 0.0), **kw),
                          Wall.plane((geo.hi[0], geo.centre[1]), (-1.0, 0.0), **kw)]
            else:
                face = math.pi * geo.width * geo.height
                walls += [Wall.cylinder(tuple(geo.centre), 0.5 * geo.width,
                                        axis=(0.0, 0.0, 1.0), inside=True, servo=True,
                                        target_load=self.confining * face,
                                        gain=_servo_gain(kn, face, rmean, d, dt_guess),
                                        vmax=0.5)]
        records = RECORDS if walls else tuple(r for r in RECORDS if not r.startswith("wall"))
        return Stage(name, tuple(walls), records, probes=np.stack(probes),
                     prescribed=tuple(prescribed), ramp=load,
                     uses_dt=any(w.servo for w in walls),
                     chunk_records=50 if load else 20)

    def seated(self, geo: Specimen, state) -> Specimen:
        return geo

    def stop(self, setup: Setup, geo: Specimen):
        """Past the peak: the stress in the loading sense (tension positive in a tension
        test) has fallen below ``stop_fraction`` of its positive peak. A confined tension
        test starts in axial compression (the lateral stress squeezes the held grips), so
        its stress first rises through zero."""
        loading = loading_of(self, setup)
        sign = 1.0 if self.mode == "compression" else -1.0
        fraction = loading.stop_fraction
        bare = dataclasses.replace(self, confining=0.0)

        def cond(rec: dict) -> bool:
            s = sign * bare.curves(rec, geo)["axial_stress"]
            top = s.max(initial=0.0)
            k = int(np.argmax(s)) if s.size else 0
            return bool(top > 0 and k < len(s) - 1 and s[-1] < fraction * top)

        return cond

    def peak_curve(self, curves: dict) -> np.ndarray:
        """The stress in the loading sense (tension positive in a tension test) [Pa], whose
        largest record is the peak (``peak_index``)."""
        return (1.0 if self.mode == "compression" else -1.0) * curves["axial_stress"]

    def curves(self, rec: dict, geo: Specimen) -> dict[str, np.ndarray]:
        """Axial stress and strains (compression positive; lateral expansion positive) and
        the lateral stress measured on the confining walls."""
        d = geo.dim
        out = {}
        if self.mode == "compression":
            load = 0.5 * (rec["wall_load"][:, 0] + rec["wall_load"][:, 1])
            approach = rec["wall_position"][:, 1, d - 1] - rec["wall_position"][:, 0, d - 1]
            out["axial_stress"] = load / geo.area
            out["axial_strain"] = (geo.height - approach) / geo.height
            lateral_walls = slice(2, None)
        else:
            out["axial_stress"] = -rec["probe_force"][:, 1] / geo.area
            out["axial_strain"] = -rec["probe_disp"][:, 2] / geo.gauge
            lateral_walls = slice(0, None)
        width0 = geo.width if d == 2 else 0.5 * geo.width
        out["lateral_strain"] = rec["probe_disp"][:, 0] / width0
        if self.confining > 0:
            face = geo.height if d == 2 else math.pi * geo.width * geo.height
            out["lateral_stress"] = rec["wall_load"][:, lateral_walls].mean(1) / face
        return out

    def work(self, c: dict, geo: Specimen) -> np.ndarray:
        """∫F du [J; 2D J/m] of the axial loading: F = σ A and u = ε H (compression,
        platens) or ε × the gauge length (tension: a lower bound of the grips' work). The
        confining walls' work is left out (negative while the specimen expands)."""
        length = geo.height if self.mode == "compression" else geo.gauge
        return cumulative_work(c["axial_stress"] * geo.area, c["axial_strain"] * length)

    def variables(self, curves: dict, geo: Specimen) -> dict[str, tuple]:
        out = {
            "axial_strain": ("record", curves["axial_strain"],
                             {"units": "1", "long_name": "axial strain, compression positive"}),
            "lateral_strain": ("record", curves["lateral_strain"],
                               {"units": "1", "long_name": "lateral strain, expansion positive"}),
            "axial_stress": ("record", curves["axial_stress"],
                             {"units": "Pa", "long_name": "axial stress, compression positive"}),
        }
        if "lateral_stress" in curves:
            out["lateral_stress"] = ("record", curves["lateral_stress"],
                                     {"units": "Pa", "long_name": "measured confining stress"})
        return out

    def readouts(self, curves: dict, rec: dict, catalog: dict, geo: Specimen,
                 setup: Setup) -> dict:
        """Peak strength (a magnitude), the strain at the peak, E and ν from the pre-peak
        curve (:func:`jaxdem.analysis.elastic.elastic_constants`) and the geometry."""
        sign = 1.0 if self.mode == "compression" else -1.0
        load_s = sign * curves["axial_stress"]
        k, top = peak(load_s)
        out = dict(mode=self.mode, confining_stress_pa=self.confining, peak_stress_pa=top,
                   peak_index=k, strain_at_peak=float(sign * curves["axial_strain"][k]),
                   height_m=geo.height, width_m=geo.width, area_m2=geo.area,
                   centre_m=[float(v) for v in geo.centre], thickness_2d_m=1.0)
        try:
            el = elastic_constants(sign * curves["axial_strain"], curves["lateral_strain"],
                                   load_s, mode=self.mode)
            out.update(young_modulus_pa=el["young_modulus"], poisson_ratio=el["poisson_ratio"],
                       elastic_method=el["method"])
        except ValueError as e:  # too few pre-peak records to fit
            out.update(young_modulus_pa=math.nan, poisson_ratio=math.nan,
                       elastic_method=str(e))
        return out


def uniaxial(a: Assembly, mode: str = "compression", beta: float = math.inf,
             material: Material = Material(), strengths: tuple[Strength, Strength] | None = None,
             seed: int = 0, loading: Loading | None = None, confining: float = 0.0,
             dt: float | None = None, dtype=jnp.float64, progress: bool = False,
             softening: bool | None = None, save_state=None,
             from_state=None, watch=None):
    """Unconfined or confined compression/tension test of a specimen:
    ``run_test(Uniaxial(mode, confining), Setup(a, ...))``.

    Args:
        a: the specimen.
        mode: 'compression' (platens) or 'tension' (grips).
        beta: softening coefficient β.
        material: micro-parameters (Table 2.1).
        strengths: (normal, shear) bond strength laws (default Table 2.2 for β).
        seed: seed of the per-bond strength draws.
        loading: default :func:`default_loading` of the mode.
        confining: lateral stress [Pa] (0: unconfined).
        dt: time step [s] (default: safety × critical).
        dtype: float64, or float32 (refused for tension, :func:`check_precision`).
        progress: show a progress bar.
        softening: compile the softening branch even for β = ∞.
        save_state: write the final state to this checkpoint file (:func:`run_test`).
        from_state: continue the loading stage from this checkpoint (:func:`run_test`).
        watch: checkpoints during the loading, run-time estimate and time limit
            (:class:`jaxdem.labtests.watch.Watch`, :func:`run_test`).

    Returns:
        The result Dataset: ``axial_strain``, ``lateral_strain``, ``axial_stress`` [Pa,
        compression positive], the bond counts over ``record``; attributes
        ``peak_stress_pa``, ``young_modulus_pa``, ``poisson_ratio`` and the rest of
        :func:`jaxdem.labtests.result.result_dataset`.
    """
    setup = Setup(a, beta=beta, material=material, strengths=strengths, seed=seed,
                  loading=loading, dtype=str(jnp.dtype(dtype)), dt=dt, softening=softening)
    return run_test(Uniaxial(mode, confining), setup, progress=progress, save_state=save_state,
                    from_state=from_state, watch=watch)


def macro_properties(a: Assembly, beta: float = math.inf, material: Material = Material(),
                     strengths: tuple[Strength, Strength] | None = None, seed: int = 0
                     ) -> dict:
    """Unconfined compression and direct tension of one specimen (:func:`uniaxial`, each
    mode's default loading): its macro-properties.

    Args:
        a: the specimen.
        beta: softening coefficient β.
        material: micro-parameters.
        strengths: (normal, shear) bond strength laws (default Table 2.2 for β).
        seed: seed of the per-bond strength draws.

    Returns:
        ``ucs_mpa``, ``uts_mpa`` (positive), ``e_gpa`` and ``nu`` (the compression test's
        E′ and ν′), and per mode ``<mode>_stopped_by`` and ``<mode>_wall_s`` [s].
    """
    out = {}
    for mode in ("compression", "tension"):
        t = time.perf_counter()
        ds = uniaxial(a, mode=mode, beta=beta, material=material, strengths=strengths,
                      seed=seed)
        peak = float(ds.attrs["peak_stress_pa"])
        if mode == "compression":
            out.update(ucs_mpa=peak / 1e6, e_gpa=float(ds.attrs["young_modulus_pa"]) / 1e9,
                       nu=float(ds.attrs["poisson_ratio"]))
        else:
            out.update(uts_mpa=abs(peak) / 1e6)
        out[f"{mode}_stopped_by"] = str(ds.attrs.get("stopped_by", ""))
        out[f"{mode}_wall_s"] = time.perf_counter() - t
    return out


def triaxial(a: Assembly, confining: float, mode: str = "compression", **kw):
    """Confined compression (σ_3 = ``confining`` [Pa]) or confined tension (lateral
    compression σ_1 = ``confining``, axial tension by grips): :func:`uniaxial` with a
    servo-held lateral stress."""
    check_range("confining [Pa]", confining, 0.0, 1e9, low_open=True)
    return uniaxial(a, mode=mode, confining=confining, **kw)
