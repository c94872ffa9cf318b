"""Appendix A's notched three-point bending beam (Sections A.3 and A.4; MODEL.md §14.8). In 2D
(Section A.4) a beam L × H (160 × 60 mm in the thesis) on two supports a span S apart (146.8
mm), an initial crack of no width at the bottom centre (the bonds crossing a vertical segment
removed, :func:`jaxdem.labtests.bending.cut_notches` with ``faces=('bottom',)``), optionally a
refined zone around it (:func:`jaxdem.specimens.refine.refine`, Eqs. 42–43), loaded at the top
centre by a circular rigid wall (``Wall.cylinder``, ``inside=False``) moving down at 0.04 m/s. In 3D
(Section A.3) the centre-notched beam L × H × T (104 × 30 × 25 mm): the notch through the
thickness (width 0: the bonds crossing its plane removed; or a slot of particles removed),
the cylinder's axis and the support stripes along z, Table A.1's material; no refined zone.

Read-outs over ``record``: the load P (the vertical force of the particles on the loading
cylinder, N/m), its travel, the supports' reaction and the CMOD
(:mod:`jaxdem.labtests.cmod`, a scene probe). At the peak: P, CMOD and travel. The
:func:`notched_beam` run adds the AE catalog (:mod:`jaxdem.analysis.acoustic_emission`; the
softening onsets seen at every chunk end) and the FPZ length and width
(:mod:`jaxdem.analysis.fpz`) from the AE events at the peak and at the end. docs/notched_beam.md
lists the choices made where the thesis is silent (support stripes, nose radius, crack depth,
zone size, groups of the CMOD).
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

from jaxdem.analysis import acoustic_emission as ae
from jaxdem.analysis.fpz import attached, crack_tip_along, fpz_size
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import ChunkEnd
from jaxdem.labtests import runner
from jaxdem.labtests.bending import (
    cut_notches,
    default_width,
    face_height,
    layout_problem,
    notch_crossings,
    stop_condition,
)
from jaxdem.labtests.cmod import cmod_probe
from jaxdem.labtests.energy import cumulative_work
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.protocol import Stage, loading_of
from jaxdem.labtests.result import result_dataset
from jaxdem.labtests.setup import Setup
from jaxdem.physics.materials import Material, Strength
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import Assembly
from jaxdem.specimens.refine import refine

RECORDS = ("step", "wall_load", "wall_force", "wall_position", "bond_counts",
           "kinetic_energy", "probe_disp")
SPAN_FRACTION = 146.8 / 160.0  # Section A.4.1: S = 146.8 mm on L = 160 mm
CRACK_FRACTION = 0.1  # a/H of the initial crack when not given (the thesis gives none)
NOSE_FRACTION = 1.0 / 6.0  # the loading cylinder's radius / H when not given (none given)
ZONE_HALF_FRACTION = 0.25  # the refined zone: |x − x_c| ≤ 0.25 H ...
ZONE_HEIGHT_FRACTION = 0.5  # ... and y ≤ y_bottom + 0.5 H (Fig. A.7 is not in the text)
LINK_GRAINS = 2.0  # the notch zone's chain link and the anchors' reach, in zone grain
# diameters (the bucket length of jaxdem.analysis.fpz)
CHUNK_RECORDS = 10  # records per chunk: the AE onsets are dated to a chunk's end


def appendix_a_material() -> Material:
    """Table A.7's micro-parameters: E_c = Ē_c = 50 GPa, K_n/K_s = k̄_n/k̄_s = 4 (the table;
    the text says 1), μ = 0.5, λ̄ = 1, ρ = 2630 kg/m³, α = 1 (Eq. 40's "α = 1")."""
    return Material(contact_modulus=50e9, contact_stiffness_ratio=4.0, friction=0.5,
                    bond_modulus=50e9, bond_stiffness_ratio=4.0, radius_multiplier=1.0,
                    density=2630.0, unload_alpha=1.0)


def appendix_a_strengths() -> tuple[Strength, Strength]:
    """Table A.7's bond strengths: σ̄_c = 5 MPa and τ̄_c = 320 MPa (printed 'GPa', read as
    MPa, MODEL.md's note), both Gaussian with std 1 % of the mean; not scaled by Eq. 10
    (MODEL.md §10's energy check: 1.5–4.5 mJ with unscaled 5 MPa and β = 0.1)."""
    return Strength.gaussian(5e6, 0.05e6), Strength.gaussian(320e6, 3.2e6)


def table_a1_material() -> Material:
    """Table A.1's micro-parameters (3D): E = Ē = 5 GPa, k_n/k_s = 2.5, k̄_n/k̄_s = 1, μ = 0.5,
    ρ = 2630 kg/m³, moment factor 1, α = 1; λ̄ = 1 (the table prints 1.66, MODEL.md A12)."""
    return Material(contact_modulus=5e9, contact_stiffness_ratio=2.5, friction=0.5,
                    bond_modulus=5e9, bond_stiffness_ratio=1.0, radius_multiplier=1.0,
                    density=2630.0, unload_alpha=1.0, moment_factor=1.0)


def table_a1_strengths() -> tuple[Strength, Strength]:
    """Table A.1's bond strengths: σ̄_n = 10 ± 1 MPa, σ̄_s = 100 ± 10 MPa (Gaussian), not
    scaled by Eq. 10 (Section A.3: "the normal bond strength is not scaled")."""
    return Strength.gaussian(10e6, 1e6), Strength.gaussian(100e6, 10e6)


def default_loading() -> Loading:
    """The cylinder at 0.04 m/s (Section A.4.1), ramped over 2,000 steps; stop when the load
    has fallen below 70 % of its peak (as the bending tests; the thesis follows the post-peak
    to 60 %, Fig. A.11); supports and cylinder with μ_w = 0.5 (the particles' μ)."""
    return Loading(velocity=0.04, ramp_steps=2000, stop_fraction=0.7, max_steps=1_000_000,
                   wall_friction=0.5)


@dataclasses.dataclass(frozen=True)
class NotchedBeamGeometry:
    """The beam's geometry (SI): bounding box ``lo``, ``hi``, ``centre``, ``length`` L,
    ``depth`` H, ``thickness`` (1 m in 2D), ``span`` S, ``crack_x`` and ``crack_depth`` a of
    the initial crack, the loading cylinder's ``nose_radius`` and centre (``nose_x``,
    ``nose_y``: touching the beam's top), the supports' centres ``support_x`` [2], faces
    ``support_y`` [2] and ``support_half`` width, ``mean_diameter`` d̄ of the beam and
    ``grain`` the mean diameter in the zone around the crack (the FPZ's event width), the
    zone's ``zone_half`` and ``zone_height``."""

    dim: int
    lo: np.ndarray
    hi: np.ndarray
    centre: np.ndarray
    length: float
    depth: float
    thickness: float
    span: float
    crack_x: float
    crack_depth: float
    nose_radius: float
    nose_x: float
    nose_y: float
    support_x: np.ndarray
    support_y: np.ndarray
    support_half: float
    mean_diameter: float
    grain: float
    zone_half: float
    zone_height: float


def nose_height(a: Assembly, x: float, radius: float) -> float:
    """The height [m] of the centre of a cylinder of ``radius`` above x = ``x`` when it first
    touches the beam from above: max over the particles within reach of
    y_i + √((R + r_i)² − (x_i − x)²).

    Raises:
        ValueError: no particle lies under the cylinder.
    """
    dx = a.position[:, 0] - x
    reach = np.abs(dx) < radius + a.radius
    if not reach.any():
        raise ValueError(f"specimen: no particle under the loading cylinder at "
                         f"x = {x * 1e3:.4g} mm")
    return float(np.max(a.position[reach, 1] + np.sqrt((radius + a.radius[reach]) ** 2
                                                        - dx[reach] ** 2)))


def real_specimen(setup: Setup) -> Assembly:
    """The specimen of ``setup`` without the ghost particles of batch padding (their bonds,
    the padding bonds, go with them)."""
    a = setup.specimen
    if not setup.ghosts:
        return a
    return a.subset(np.arange(a.n_particles) < a.n_particles - setup.ghosts)


def zone_mask(a: Assembly, xc: float, y_bottom: float, half: float, height: float
              ) -> np.ndarray:
    """[n] bool: particles whose centres lie in the zone |x − x_c| ≤ ``half``,
    y ≤ ``y_bottom`` + ``height`` [m]."""
    return (np.abs(a.position[:, 0] - xc) <= half) & (a.position[:, 1] <= y_bottom + height)


@dataclasses.dataclass(frozen=True)
class NotchedBeam:
    """Appendix A's notched three-point bending (2D or 3D; the module's docstring).

    Args:
        span: S [m] (None: 146.8/160 of the beam's length).
        crack_depth: a [m] of the initial crack (None: 0.1 H); the specimen must already be
            cut (:func:`notched_beam` cuts it).
        nose_radius: [m] the loading cylinder's radius (None: H/6).
        support_width: [m] the support stripes' width (None:
            :func:`jaxdem.labtests.bending.default_width`).
        zone_half: [m] half width of the zone around the crack (None: H/4).
        zone_height: [m] its height above the bottom face (None: H/2).
        cmod_reach: [m] the CMOD groups' size (None: two mean diameters).
    """

    span: float | None = None
    crack_depth: float | None = None
    nose_radius: float | None = None
    support_width: float | None = None
    zone_half: float | None = None
    zone_height: float | None = None
    cmod_reach: float | None = None
    force_balance: float | None = None
    velocity_attr = "load_velocity_m_s"
    name = "notched three-point bending"

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            if f.name == "force_balance":
                check_range("force_balance (relative tolerance)", v, 0.0, 1.0, low_open=True)
            else:
                check_range(f"{f.name} [m]", v, 0.0, 100.0, low_open=True)

    def default_loading(self) -> Loading:
        return default_loading()

    def geometry(self, setup: Setup) -> NotchedBeamGeometry:
        a = real_specimen(setup)
        lo, hi = a.bounds()
        c = 0.5 * (lo + hi)
        length, depth = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        thickness = float(hi[2] - lo[2]) if a.dim == 3 else 1.0
        dbar = 2.0 * float(a.radius.mean())
        span = SPAN_FRACTION * length if self.span is None else self.span
        crack_x = float(a.info.get("notch_x_m", c[0]))
        crack = CRACK_FRACTION * depth if self.crack_depth is None else self.crack_depth
        nose = NOSE_FRACTION * depth if self.nose_radius is None else self.nose_radius
        ws = default_width(depth, dbar) if self.support_width is None else self.support_width
        sx = np.array([c[0] - 0.5 * span, c[0] + 0.5 * span])
        sy = np.array([face_height(a, float(x), 0.5 * ws, 1.0, default=float(lo[1]))
                       for x in sx])
        zh = ZONE_HALF_FRACTION * depth if self.zone_half is None else self.zone_half
        zt = ZONE_HEIGHT_FRACTION * depth if self.zone_height is None else self.zone_height
        zone = zone_mask(a, crack_x, float(lo[1]), zh, zt)
        grain = 2.0 * float(a.radius[zone].mean()) if zone.any() else dbar
        return NotchedBeamGeometry(
            a.dim, lo, hi, c, length, depth, thickness, float(span), crack_x, float(crack),
            float(nose),
            float(c[0]), nose_height(a, float(c[0]), float(nose)), sx, sy, 0.5 * float(ws),
            dbar, grain, float(zh), float(zt))

    def check(self, setup: Setup) -> None:
        """Refuse supports that do not fit, a cylinder wider than the span, an initial crack
        with bonds still across it, or a crack as deep as the beam (of the real particles of
        a padded batch member)."""
        a = real_specimen(setup)
        g = self.geometry(setup)
        walls = [(float(x), 1.0, g.support_half) for x in g.support_x]
        why = layout_problem(walls, float(g.lo[0]), float(g.hi[0]))
        if why:
            raise ValueError(f"specimen: {why}")
        if g.nose_radius >= 0.5 * g.span:
            raise ValueError(f"nose_radius: {g.nose_radius * 1e3:.4g} mm must be less than "
                             f"half the span ({0.5 * g.span * 1e3:.4g} mm)")
        if g.crack_depth >= g.depth:
            raise ValueError(f"crack_depth: {g.crack_depth * 1e3:.4g} mm must be less than "
                             f"the beam's depth ({g.depth * 1e3:.4g} mm)")
        left = int(notch_crossings(a, g.crack_x, g.crack_depth, ("bottom",)).sum())
        if left:
            raise ValueError(f"specimen: {left} bonds cross the initial crack of depth "
                             f"{g.crack_depth * 1e3:.4g} mm; cut it first (cut_notches with "
                             f"faces=('bottom',); notched_beam() does)")

    def stages(self, setup: Setup) -> tuple[str, ...]:
        return ("load",)

    def stage(self, setup: Setup, geo: NotchedBeamGeometry, name: str, dt: float | None
              ) -> Stage:
        """Wall 0 the loading cylinder moving down at the loading speed (ramped; with
        ``force_balance`` only while its load matches the supports' reactions within that
        relative tolerance, Section A.5, :func:`jaxdem.physics.walls.move_walls`), walls 1
        and 2 the held support stripes; the CMOD probe; the AE onsets dated every
        :data:`CHUNK_RECORDS` records."""
        loading = loading_of(self, setup)
        mu = loading.wall_friction
        if geo.dim == 2:
            z, axis, down, up, half = (), None, (0.0, -loading.velocity), (0.0, 1.0), \
                geo.support_half
        else:  # the cylinder's axis along z; the stripes through the thickness (their first
            # tangent is z, the second x: walls._tangents of the normal +y)
            z, axis = (float(geo.centre[2]),), (0.0, 0.0, 1.0)
            down, up = (0.0, -loading.velocity, 0.0), (0.0, 1.0, 0.0)
            half = (geo.thickness, geo.support_half)
        balance = {} if self.force_balance is None else dict(
            balance_with=(1, 2), balance_tolerance=self.force_balance)
        walls = [Wall.cylinder((geo.nose_x, geo.nose_y, *z), geo.nose_radius, axis=axis,
                               inside=False, velocity=down, friction=mu, **balance)]
        walls += [Wall.plane((float(x), float(y), *z), up, velocity=(0.0,) * geo.dim,
                             half_extent=half, friction=mu)
                  for x, y in zip(geo.support_x, geo.support_y, strict=True)]
        probe = cmod_probe(real_specimen(setup), geo.crack_x, 0.0, self.cmod_reach,
                           float(geo.lo[1]))
        if setup.ghosts:  # a padded batch member: its ghosts are not read
            probe = np.concatenate([probe, np.zeros((1, setup.ghosts, geo.dim))], 1)
        restrain = ((0,), False) if loading.rigid_restraint else ((), False)
        return Stage(name, tuple(walls), RECORDS, probes=probe, restrain=restrain,
                     chunk_records=CHUNK_RECORDS)

    def seated(self, geo: NotchedBeamGeometry, state) -> NotchedBeamGeometry:
        return geo

    def stop(self, setup: Setup, geo: NotchedBeamGeometry):
        return stop_condition(self, geo, loading_of(self, setup).stop_fraction,
                              setup.specimen.n_bonds - setup.padded_bonds)

    def curves(self, rec: dict, geo: NotchedBeamGeometry) -> dict[str, np.ndarray]:
        """The load P [N/m] (the particles' upward force on the cylinder), its travel down
        ``deflection`` [m], the supports' reaction [N/m] and the CMOD [m]."""
        return {"load": np.asarray(rec["wall_force"][:, 0, 1], float),
                "deflection": geo.nose_y - np.asarray(rec["wall_position"][:, 0, 1], float),
                "reaction": np.asarray(rec["wall_load"][:, 1:], float).sum(1),
                "cmod": np.asarray(rec["probe_disp"][:, 0], float)}

    def peak_curve(self, c: dict) -> np.ndarray:
        return c["load"]

    def work(self, c: dict, geo: NotchedBeamGeometry) -> np.ndarray:
        """∫P d(travel) [J/m]: the cylinder's work (the supports are held)."""
        return cumulative_work(c["load"], c["deflection"])

    def variables(self, c: dict, geo: NotchedBeamGeometry) -> dict[str, tuple]:
        unit = "N/m" if geo.dim == 2 else "N"
        return {
            "load": ("record", c["load"], {"units": unit,
                                           "long_name": "load P on the cylinder"}),
            "deflection": ("record", c["deflection"],
                           {"units": "m", "long_name": "travel of the cylinder"}),
            "reaction": ("record", c["reaction"],
                         {"units": unit, "long_name": "total load on the supports"}),
            "cmod": ("record", c["cmod"], {"units": "m",
                                           "long_name": "crack-mouth opening displacement"}),
        }

    def readouts(self, c: dict, rec: dict, catalog: dict, geo: NotchedBeamGeometry,
                 setup: Setup) -> dict:
        """The peak (load: ``peak_load_n_per_m`` in 2D, ``peak_load_n`` in 3D; CMOD, travel),
        the tensile and shear micro-cracks at the peak and at the end, and the geometry."""
        load = c["load"]
        k = int(np.argmax(load)) if len(load) else 0
        step_k = int(rec["step"][k]) if len(load) else 0
        mode = np.asarray(catalog["mode"])
        at_peak = np.asarray(catalog["step"]) <= step_k
        key = "peak_load_n_per_m" if geo.dim == 2 else "peak_load_n"
        return dict(
            peak_index=k, **{key: float(load[k]) if len(load) else math.nan},
            cmod_at_peak_m=float(c["cmod"][k]) if len(load) else math.nan,
            deflection_at_peak_m=float(c["deflection"][k]) if len(load) else math.nan,
            n_tensile_at_peak=int(np.sum(at_peak & (mode == 1))),
            n_shear_at_peak=int(np.sum(at_peak & (mode == 2))),
            n_tensile=int(np.sum(mode == 1)), n_shear=int(np.sum(mode == 2)),
            length_m=geo.length, depth_m=geo.depth, thickness_m=geo.thickness,
            span_m=geo.span, crack_x_m=geo.crack_x, crack_depth_m=geo.crack_depth,
            mouth_y_m=float(geo.lo[1]),
            nose_radius_m=geo.nose_radius, support_width_m=2.0 * geo.support_half,
            mean_diameter_m=geo.mean_diameter, grain_m=geo.grain,
            zone_half_width_m=geo.zone_half, zone_height_m=geo.zone_height)


class AEWatch:
    """The loading stage's chunk hook of :func:`notched_beam`: the first step each bond is
    seen damaged (:func:`jaxdem.analysis.acoustic_emission.first_softened`) and the AE
    catalog at the end of the chunk holding the peak record (of the ``bonds`` [m] bool that
    may be sources, the real ones of a padded batch member; None: all)."""

    def __init__(self, test: NotchedBeam, geo: NotchedBeamGeometry,
                 bonds: np.ndarray | None = None) -> None:
        self.test, self.geo, self.bonds = test, geo, bonds
        self.onset: np.ndarray | None = None
        self.best = -math.inf
        self.peak_catalog: dict | None = None
        self.peak_step = -1

    def __call__(self, end: ChunkEnd) -> None:
        prm, st = end.scene.params, end.state
        self.onset = ae.first_softened(self.onset, ae.damaged(prm, st), int(st.step))
        load = self.test.curves(end.records, self.geo)["load"]
        if load.size and float(load.max()) > self.best:
            self.best = float(load.max())
            self.peak_catalog = ae.ae_catalog(prm, st, self.onset, self.bonds)
            self.peak_step = int(st.step)
        return None


def notch_zone(position: np.ndarray, broken: np.ndarray, crack_x: float, y_mouth: float,
               crack_depth: float, grain: float) -> dict:
    """The process zone grown from the notch tip: the events within ``LINK_GRAINS`` grain
    diameters of the tip line (x_c, y_mouth + a) in the x-y plane, and every event chained to
    them by links of at most that length (:func:`jaxdem.analysis.fpz.attached`); isolated
    events under the loading cylinder or at the supports are left out.

    Args:
        position: [e, d] event positions [m] (x along the beam, y up; 3D z through it).
        broken: [e] bool, the events whose bond is broken.
        crack_x: x_c of the notch plane [m].
        y_mouth: y of the crack mouth (the beam's bottom) [m].
        crack_depth: a, the notch's depth [m].
        grain: an event's width, the zone's mean particle diameter [m].

    Returns:
        ``zone_n_events``, ``zone_length_m`` and ``zone_width_m`` (Section A.4.2's bucket
        rule along y from the mouth, widths across x) and ``zone_crack_tip_m`` (the zone's
        furthest broken bond above the mouth); NaN with no event attached.
    """
    p = np.asarray(position, float)
    dim = p.shape[1] if p.ndim == 2 and p.size else 2
    p = p.reshape(-1, dim)
    b = np.asarray(broken, bool).reshape(-1)
    link = LINK_GRAINS * grain
    anchors = np.hypot(p[:, 0] - crack_x, p[:, 1] - (y_mouth + crack_depth)) <= link
    keep = attached(p, anchors, link) if len(p) else np.zeros(0, bool)
    if not keep.any():
        return dict(zone_n_events=0, zone_length_m=math.nan, zone_width_m=math.nan,
                    zone_crack_tip_m=math.nan)
    axis, across = np.eye(dim)[1], np.eye(dim)[0]
    origin = np.r_[crack_x, y_mouth, np.zeros(dim - 2)]
    tip = crack_tip_along(p[keep & b], axis, origin)
    r = fpz_size(p[keep], grain, axis=axis, origin=origin, crack_tip=tip, across=across)
    return dict(zone_n_events=int(keep.sum()), zone_length_m=r["length"],
                zone_width_m=r["width"], zone_crack_tip_m=math.nan if tip is None else tip)


def fpz_readouts(cat: dict, geo: NotchedBeamGeometry, prefix: str) -> dict:
    """FPZ length and width of an AE catalog: of all its events, of those with
    E₁ ≤ E ≤ E₂ (Fig. A.16's FPZ), along the crack line from its mouth, and of the zone grown
    from the notch tip (:func:`notch_zone`); the crack's tip (its furthest broken bond) and
    the process zone's length ahead of it.

    Args:
        cat: the catalog: ``position`` [e, d] [m], ``energy`` [e] [J], ``break_step`` [e]
            (−1: not broken).
        geo: the beam's geometry (crack x, mouth, depth, the zone's grain).
        prefix: put before every name (``peak_``, ``end_``).

    Returns:
        ``{prefix}n_events``, ``n_broken``, ``crack_tip_m``, ``fpz_[e1_e2_]length_m``,
        ``fpz_[e1_e2_]width_m``, ``fpz_[e1_e2_]length_ahead_m`` and ``zone_*``.
    """
    axis = np.eye(geo.dim)[1]
    origin = np.r_[geo.crack_x, float(geo.lo[1]), np.zeros(geo.dim - 2)]
    across = np.eye(geo.dim)[0]  # 3D: across the notch plane, not through the thickness
    pos, e = cat["position"], cat["energy"]
    broken = cat["break_step"] >= 0
    tip = crack_tip_along(pos[broken], axis, origin)
    out = {f"{prefix}n_events": int(len(e)), f"{prefix}n_broken": int(broken.sum()),
           f"{prefix}crack_tip_m": math.nan if tip is None else tip}
    for tag, keep in (("", np.ones(len(e), bool)), ("e1_e2_", (e >= ae.E1) & (e <= ae.E2))):
        r = fpz_size(pos[keep], geo.grain, axis=axis, origin=origin, crack_tip=tip,
                     across=across)
        out.update({f"{prefix}fpz_{tag}length_m": r["length"],
                    f"{prefix}fpz_{tag}width_m": r["width"],
                    f"{prefix}fpz_{tag}length_ahead_m": r["fpz_length"]})
    zone = notch_zone(pos, broken, geo.crack_x, float(geo.lo[1]), geo.crack_depth, geo.grain)
    out.update({f"{prefix}{k}": v for k, v in zone.items()})
    return out


def ae_readouts(cat: dict) -> dict:
    """The energy classes (Table A.9's layout) and the b-value of the events with E ≥ E₁
    (Aki; magnitudes of the Gutenberg–Richter energy relation)."""
    out = {}
    for name, c in ae.energy_classes(cat["energy"]).items():
        out.update({f"ae_{name}_count": c["count"], f"ae_{name}_energy_j": c["energy"],
                    f"ae_{name}_energy_fraction": c["energy_fraction"]})
    e = cat["energy"]
    b, err, n = ae.b_value(ae.magnitude(e[e >= ae.E1]), float(ae.magnitude(ae.E1))) \
        if np.any(e >= ae.E1) else (math.nan, math.nan, 0)
    out.update(ae_b_value=b, ae_b_value_error=err, ae_b_value_events=n)
    return out


def prepare(a: Assembly, test: NotchedBeam, refine_level: int = 0, phi: float = 1.0,
            seed: int = 0, notch_width: float = 0.0, notch_offset: float = 0.0) -> Assembly:
    """The beam refined around the crack (``refine_level`` > 0, Eqs. 42–43; 2D) and cut by
    the initial crack (the bonds crossing the segment, 3D the plane, x = x_c,
    y ≤ y_bottom + a removed; with ``notch_width`` [m] > 0 also the particles reaching into
    the slot); x_c is the beam's middle plus ``notch_offset`` [m] (Section A.5's s =
    ζ S/2: an eccentric notch)."""
    lo, hi = a.bounds()
    depth = float(hi[1] - lo[1])
    xc = 0.5 * float(lo[0] + hi[0]) + float(notch_offset)
    if refine_level:
        zh = ZONE_HALF_FRACTION * depth if test.zone_half is None else test.zone_half
        zt = ZONE_HEIGHT_FRACTION * depth if test.zone_height is None else test.zone_height
        a = refine(a, zone_mask(a, xc, float(lo[1]), zh, zt), level=refine_level, phi=phi,
                   seed=seed)
        if a.info["refined_max_overlap_m"] > a.info["refined_overlap_tolerance_m"]:
            raise ValueError(f"refine: the split particles still overlap by "
                             f"{a.info['refined_max_overlap_m']:.3g} m (above "
                             f"{a.info['refined_overlap_tolerance_m']:.3g} m): a smaller zone "
                             f"or refine_level")
        lo, hi = a.bounds()
    crack = CRACK_FRACTION * depth if test.crack_depth is None else test.crack_depth
    return cut_notches(a, crack, x=xc, width=notch_width, faces=("bottom",))


def beam_test(a: Assembly, span: float | None = None, crack_depth: float | None = None,
              nose_radius: float | None = None) -> NotchedBeam:
    """The :class:`NotchedBeam` of the beam ``a`` as given (before refinement: a refined
    zone's faces bulge a little, :mod:`jaxdem.specimens.refine`), every size the thesis gives
    as a fraction taken of it.

    Args:
        a: the beam (x along its length, y up).
        span: S [m] (None: 146.8/160 L).
        crack_depth: a [m] (None: 0.1 H).
        nose_radius: [m] (None: H/6).

    Returns:
        The test, its zone H/4 either side of the crack and H/2 high.
    """
    lo, hi = a.bounds()
    length, depth = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    return NotchedBeam(
        span=SPAN_FRACTION * length if span is None else span,
        crack_depth=CRACK_FRACTION * depth if crack_depth is None else crack_depth,
        nose_radius=NOSE_FRACTION * depth if nose_radius is None else nose_radius,
        zone_half=ZONE_HALF_FRACTION * depth, zone_height=ZONE_HEIGHT_FRACTION * depth)


def default_laws(dim: int) -> tuple[Material, tuple[Strength, Strength]]:
    """The material and (normal, shear) strength laws of a beam of ``dim``: 2D Table A.7
    (:func:`appendix_a_material`, :func:`appendix_a_strengths`), 3D Table A.1."""
    if dim == 2:
        return appendix_a_material(), appendix_a_strengths()
    return table_a1_material(), table_a1_strengths()


def notched_beam(a: Assembly, beta: float = 0.1, span: float | None = None,
                 crack_depth: float | None = None, nose_radius: float | None = None,
                 notch_width: float = 0.0, refine_level: int = 0, phi: float = 1.0,
                 material: Material | None = None,
                 strengths=None, seed: int = 0, loading: Loading | None = None,
                 dt: float | None = None, dtype=jnp.float64, notch_offset: float = 0.0,
                 force_balance: float | None = None, progress: bool = False):
    """Appendix A's notched beam of ``a``: refined (optional, 2D), cut, run, with its AE
    catalog and FPZ read-outs.

    Args:
        a: the beam along x, depth along y (2D, e.g. ``jaxdem genesis --dim 2 --width-mm
            160 --height-mm 60``; 3D the thickness along z).
        beta: softening coefficient β (Section A.2: 0.1 or ∞).
        span: S [m] (None: 146.8/160 L).
        crack_depth: a [m] of the initial crack (None: 0.1 H).
        nose_radius: [m] of the loading cylinder (None: H/6).
        notch_width: [m] of the notch (0: the crossing bonds removed, no particle).
        refine_level: l of Eqs. 42–43 (0: no refined zone).
        phi: φ of Eq. 42.
        material: micro-parameters (None: 2D :func:`appendix_a_material`, 3D
            :func:`table_a1_material`).
        strengths: (normal, shear) laws (None: 2D :func:`appendix_a_strengths`, 3D
            :func:`table_a1_strengths`).
        seed: seed of the strength draws and of the split directions.
        loading: default :func:`default_loading`.
        dt: time step [s].
        dtype: float64 or float32.
        notch_offset: s [m], the notch's distance from mid-span (Section A.5: s = ζ S/2;
            |s| < S/2 − the notch's half-width; 0: centred).
        force_balance: the loading cylinder's relative force-balance tolerance (Section A.5:
            its speed lowered while its load and the supports' reactions differ by more;
            None: constant speed).
        progress: show a progress bar.

    Returns:
        The result Dataset: ``load``, ``deflection``, ``reaction``, ``cmod`` over
        ``record``; the crack catalog over ``crack``; the AE catalog at the end over
        ``event`` (``ae_*``, :func:`jaxdem.analysis.acoustic_emission.ae_variables`);
        attributes: the peak (``peak_load_n_per_m``, ``cmod_at_peak_m``, ...), the FPZ at
        the peak (``peak_fpz_width_m``, ``peak_fpz_length_m``, ``peak_fpz_e1_e2_width_m``,
        ``peak_crack_tip_m``, ...) and at the end (``end_...``), the energy classes and the
        b-value at the end (``ae_*``), ``peak_catalog_step`` and the rest of
        :func:`jaxdem.labtests.result.result_dataset`.
    """
    import time

    check_range("beta", beta, 0.0, math.inf, low_open=True)
    check_range("refine_level", refine_level, 0, 4)
    t0 = time.perf_counter()
    test = beam_test(a, span, crack_depth, nose_radius)
    if force_balance is not None:
        test = dataclasses.replace(test, force_balance=force_balance)
    if not abs(notch_offset) < 0.5 * test.span - 0.5 * notch_width:
        raise ValueError(f"notch_offset: |s| must be below half the span less half the notch "
                         f"width, {(0.5 * test.span - 0.5 * notch_width) * 1e3:.4g} mm; got "
                         f"{notch_offset * 1e3:.4g} mm")
    if refine_level and a.dim != 2:
        raise ValueError("refine_level: the refined zone is 2D (Section A.4); give 0 in 3D")
    b = prepare(a, test, refine_level, phi, seed, notch_width, notch_offset)
    mat, laws = default_laws(a.dim)
    setup = Setup(b, beta=beta, material=mat if material is None else material,
                  strengths=laws if strengths is None else strengths, seed=seed,
                  loading=loading, dtype=str(jnp.dtype(dtype)), dt=dt)
    watch: list[AEWatch] = []

    def on_load(geo):
        watch.append(AEWatch(test, geo))
        return watch[0]

    ((res, geo, stages),) = runner.run_staged(test, [setup], progress=progress,
                                              on_load=on_load)
    ds = result_dataset(test, setup, res, geo, stages, time.perf_counter() - t0,
                        call=runner._call(test, setup))
    ds = with_ae(ds, res, geo, watch[0])
    ds.attrs.update(prepared_attrs(b, refine_level, phi, notch_width),
                    notch_offset_m=float(notch_offset),
                    force_balance_tolerance=math.nan if force_balance is None
                    else float(force_balance))
    return ds


def with_ae(ds, res, geo: NotchedBeamGeometry, watch: AEWatch):
    """A notched beam's result Dataset with its AE catalog at the end over ``event`` and the
    AE and FPZ read-outs at the peak and at the end (what :func:`notched_beam` adds).

    Args:
        ds: the result Dataset of the run (:func:`jaxdem.labtests.result.result_dataset`).
        res: the loading stage's RunResult (its final state).
        geo: the beam's geometry.
        watch: the run's :class:`AEWatch` (the onsets seen, the catalog at the peak).

    Returns:
        ``ds`` with the ``ae_*`` variables and the attributes ``peak_catalog_step``,
        ``peak_*`` and ``end_*`` (:func:`fpz_readouts`) and ``ae_*`` (:func:`ae_readouts`).
    """
    onset = ae.first_softened(watch.onset, ae.damaged(res.scene.params, res.state),
                              int(res.state.step))
    end = ae.ae_catalog(res.scene.params, res.state, onset, watch.bonds)
    ds = ds.assign(ae.ae_variables(end))
    peak = watch.peak_catalog if watch.peak_catalog is not None else end
    ds.attrs.update(peak_catalog_step=watch.peak_step, **fpz_readouts(peak, geo, "peak_"),
                    **fpz_readouts(end, geo, "end_"), **ae_readouts(end))
    return ds


def prepared_attrs(b: Assembly, refine_level: int, phi: float, notch_width: float) -> dict:
    """The attributes of a beam made by :func:`prepare`: ``refine_level``, ``refine_phi``,
    ``notch_width_m`` [m], ``n_refined_children`` and ``refined_max_overlap_m`` [m]."""
    return dict(refine_level=int(refine_level), refine_phi=float(phi),
                notch_width_m=float(notch_width),
                n_refined_children=int(b.info.get("refined_children", 0)),
                refined_max_overlap_m=float(b.info.get("refined_max_overlap_m", 0.0)))
