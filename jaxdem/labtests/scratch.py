"""The scratch (rock-cutting) test of the thesis' Chapter V (3D, MODEL.md §14.7).

A prism L × W × H (x along the cut, y across, z up; :mod:`jaxdem.specimens.prism`) sits in
frictionless held walls on its bottom, far end and two sides (§5.2: zero normal displacement
there; the top and the entry end x = 0 free). A rigid cutter (:mod:`jaxdem.labtests.cutter`:
rake face at the back-rake angle θ = 15° and bottom, 'L'; or six walls, 'box'), 100× the
particles' stiffness with friction 0.5, enters at x = 0 with its tip at depth d and moves at
constant V_x. Records: the total force on the cutter (F_h, F_v; the rake face's F_c) against
the cutting distance s (the tip's travel past the entry end). Read-outs: the means over the
windows of §5.3 (10–70 mm), §5.5 (λ = 4) and §5.6 (10–80 mm), with E = F_h/(w d) and
S = F_v/(w d) (Eqs. 34, 35) over each (:mod:`jaxdem.analysis.cutting`).

The L-shaped cutter removes debris (§5.5): between the loading's chunks every particle whose
centre has left the prism's box and that has no intact bond left is moved to a slot of a
"graveyard" grid beyond the far end (out of every wall's reach, farther apart than the
contact cutoff) and held there (:func:`remove_debris`). The engine keeps a fixed particle set
(its arrays and compiled programs have one shape), so deleting would mean recompiling;
moving and holding costs one host round trip per chunk. docs/scratch.md says why and what
else is our choice where the thesis is silent.
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

from jaxdem.analysis import cutting, force_signal
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import StopRun
from jaxdem.engine.scene import neighbor_box
from jaxdem.labtests.cutter import (
    CUTTERS,
    FRICTION,
    KN_FACTOR,
    RAKE_ANGLE,
    CutterShape,
    cutter_walls,
    fixed_faces,
)
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.protocol import Stage, loading_of
from jaxdem.labtests.runner import run_test
from jaxdem.labtests.setup import Setup
from jaxdem.physics.materials import Material, Strength
from jaxdem.specimens.layer import Layer

RECORDS = ("step", "wall_force", "wall_position", "bond_counts", "kinetic_energy")
VALLEY_WINDOW = (0.010, 0.070)  # §5.7.2: the window searched for the layer's valley [m]
N_FIXED = 4  # the fixed faces come first among the walls (cutter.fixed_faces)


def scratch_material(name: str) -> tuple[Material, tuple[Strength, Strength]]:
    """The named materials of Chapter V: micro-parameters and bond strength laws.

    * 'S1' (Table 5.7, the baseline of §5.3, §5.4, §5.6): E_c = Ē_c = 5 GPa, σ̄_c = 30 MPa,
      τ̄_c = 300 MPa, std 1 % of the mean (§5.2).
    * 'M1', 'M2' (Table 5.1, §5.5): E_c = Ē_c = 5 GPa; M1 σ̄_c = 10 ± 1, τ̄_c = 100 ± 10 MPa;
      M2 σ̄_c = 100 ± 1, τ̄_c = 1000 ± 10 MPa (the stds as the table prints them).
    * 'hard', 'soft' (Table 5.7, the middle layers of §5.6): 'hard' E_c = Ē_c = 7.2 GPa,
      σ̄_c = 52, τ̄_c = 520 MPa; 'soft' 2.8 GPa, 14 and 140 MPa; std 1 % (§5.2). Table 5.7
      prints these under "M1" and "M2" the other way round, but §5.6.1 gives M1 157 % and
      M2 42 % of S1's compressive strength and Table 5.8 M1 the higher modulus (9.79 against
      6.92 GPa): only with the columns swapped do the micro-parameters fit (7200/5000 = 1.44
      against 9.79/6.92 = 1.41), so the thesis' layer M1 is 'hard' and M2 'soft' here.

    All: k_n/k_s = k̄_n/k̄_s = 1, μ = 0.5, ρ = 2630 kg/m³, λ̄ = 1 (§5.2; Table 5.1's 1.66 is
    read as R_max/R_min, MODEL.md's recommendation), Gaussian strengths.

    Args:
        name: 'S1', 'M1', 'M2', 'hard' or 'soft'.

    Returns:
        (material, (normal, shear) strength laws).
    """
    table = {"S1": (5e9, 30e6, 0.3e6, 300e6, 3e6), "M1": (5e9, 10e6, 1e6, 100e6, 10e6),
             "M2": (5e9, 100e6, 1e6, 1000e6, 10e6),
             "hard": (7.2e9, 52e6, 0.52e6, 520e6, 5.2e6),
             "soft": (2.8e9, 14e6, 0.14e6, 140e6, 1.4e6)}
    if name not in table:
        raise ValueError(f"material must be one of {tuple(table)}, got {name!r}")
    e, sn, dn, ss, ds = table[name]
    mat = Material(contact_modulus=e, contact_stiffness_ratio=1.0, friction=0.5,
                   bond_modulus=e, bond_stiffness_ratio=1.0, radius_multiplier=1.0,
                   density=2630.0)
    return mat, (Strength.gaussian(sn, dn), Strength.gaussian(ss, ds))


def default_loading(velocity: float = 5.0) -> Loading:
    """The scratch test's loading: the cutter at V_x (§5.3 adopts 5 m/s), ramped over 200
    steps from rest before it touches the rock (it starts a fifth of a mean radius off the
    entry end); records every 50 steps, chunks of 10 records (the debris is removed between
    chunks).

    Args:
        velocity: V_x [m/s].

    Returns:
        The :class:`~jaxdem.labtests.loading.Loading`.
    """
    return Loading(velocity=velocity, ramp_steps=200, max_steps=10**7, record_every=50,
                   wall_friction=FRICTION)


@dataclasses.dataclass(frozen=True)
class ScratchGeometry:
    """A scratch test's geometry (SI): the prism's box ``length`` L, ``width`` W, ``height``
    H; the cutter ``shape``; ``tip_x0`` the tip's x at the start; ``distance`` the cutting
    distance the test runs to; ``mean_radius``, ``max_radius`` of the particles; the debris
    ``graveyard`` slots [k, 3]."""

    length: float
    width: float
    height: float
    shape: CutterShape
    tip_x0: float
    distance: float
    mean_radius: float
    max_radius: float
    graveyard: np.ndarray


def graveyard_slots(length: float, origin: np.ndarray, size: np.ndarray, rmax: float,
                    spacing: float) -> np.ndarray:
    """The debris slots beyond the far end: a grid ``spacing`` apart (more than the contact
    cutoff 2 r_max plus the skin) filling the part of the scene's neighbor grid
    (:func:`jaxdem.engine.scene.neighbor_box`) with x ≥ L + 4 r_max, r_max inside its faces:
    out of every wall's reach (the fixed faces end 2 r_max past the far end) and inside the
    grid.

    Args:
        length: the prism's length L [m].
        origin, size: the neighbor grid's box [3] [m].
        rmax: the largest radius [m].
        spacing: the slots' spacing [m].

    Returns:
        [k, 3] slot centres [m].
    """
    lo = np.asarray(origin, float) + rmax
    hi = np.asarray(origin, float) + np.asarray(size, float) - rmax
    lo[0] = max(lo[0], length + 4 * rmax)
    axes = [np.arange(a, b, spacing) for a, b in zip(lo, hi, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


def remove_debris(geo: ScratchGeometry):
    """The L-shaped cutter's debris removal (§5.5), as an ``edit(scene, state)`` between
    chunks (:func:`jaxdem.engine.loop.run`): every particle whose centre lies outside the
    prism's box [0, L] × [0, W] × [0, H] and that has no intact bond is moved to the next free
    graveyard slot (:func:`graveyard_slots`) with zero velocity and held there. Moved by its
    displacement (its reference position, from which the crack catalog places its cracks,
    is kept).

    Raises:
        jaxdem.engine.loop.StopRun: the graveyard has no slot left for this chunk's debris;
            the cut ends there with its records (``stopped_by`` says so and names the step).
    """
    slots = geo.graveyard
    x_dead = geo.length + 3.0 * geo.max_radius

    def edit(scene, st):
        p = st.particles
        x = np.asarray(p.ref) + np.asarray(p.disp)
        dead = x[:, 0] > x_dead
        outside = (np.any(x < 0.0, 1) | (x[:, 0] > geo.length) | (x[:, 1] > geo.width)
                   | (x[:, 2] > geo.height)) & ~dead
        if not outside.any():
            return st
        i = np.asarray(scene.params.bonds.i)
        j = np.asarray(scene.params.bonds.j)
        intact = np.asarray(st.bonds.break_step) < 0
        bonded = np.zeros(len(x), bool)
        bonded[i[intact]] = True
        bonded[j[intact]] = True
        go = np.flatnonzero(outside & ~bonded)
        if go.size == 0:
            return st
        first = int(dead.sum())
        if first + go.size > len(slots):
            raise StopRun(f"the debris graveyard is full at step {int(st.step)} ({len(slots)} "
                          f"slots, {first} taken, {go.size} more debris particles)")
        disp = np.asarray(p.disp).copy()
        disp[go] = slots[first:first + go.size] - np.asarray(p.ref)[go]
        vel, w = np.asarray(p.vel).copy(), np.asarray(p.angvel).copy()
        vel[go] = 0.0
        w[go] = 0.0
        fixed = np.asarray(p.fixed).copy()
        fixed[go] = True
        pv = np.asarray(p.prescribed_vel).copy()
        pv[go] = 0.0
        rot = np.asarray(p.fixed_rot).copy()
        rot[go] = True
        dt = p.disp.dtype
        p = p.set(disp=jnp.asarray(disp, dt), vel=jnp.asarray(vel, dt),
                  angvel=jnp.asarray(w, dt), fixed=jnp.asarray(fixed),
                  fixed_rot=jnp.asarray(rot), prescribed_vel=jnp.asarray(pv, dt))
        return st.set(particles=p)

    return edit


@dataclasses.dataclass(frozen=True)
class Scratch:
    """The scratch test (see the module's docstring).

    Args:
        cutter: 'L' (rake face + bottom, debris removed) or 'box' (six walls, pile-up kept).
        depth: depth of cut d [m].
        width: cutter width w [m] (None: the prism's width W, a slab cut).
        y_centre: the cutter's centre across the cut [m] (None: W/2).
        rake: back-rake angle θ [rad] (§5.2: 15°).
        height: the rake face's vertical extent above the tip [m] (None: 2d, so it reaches d
            above the free surface).
        length: the cutter's bottom length behind the tip [m] (None: d).
        distance: the cutting distance to run [m] (None: 0.8 L, §5.3: s = 80 mm at L =
            100 mm).
        kn_factor: the cutter's stiffness factor (§5.2: 100).
        friction: the cutter's friction μ_w (§5.2: 0.5).
        layer: a slab of ``layer_material`` across the cut (§5.6: the middle layer
            50 − t/2 < x < 50 + t/2 mm); None: a homogeneous prism.
        layer_material: the layer's material (:func:`scratch_material`, 'hard' or 'soft'
            of Table 5.7); it may differ from the prism's in its moduli (E_c/Ē_c the same)
            and bond strengths only (its contact convention is the prism's). Its particles
            take its moduli, the bonds with an end in it its strengths, a contact between a
            layer particle and another the mean of the two moduli
            (:func:`jaxdem.engine.scene.build_scene`'s ``stiffness_factor``).
        valley_cutoff: the low-pass cut-off wavelength of the valley analysis of a layered
            cut (§5.7.2, not stated by the thesis) [m]; None: the depth of cut d.
    """

    cutter: str = "L"
    depth: float = 0.01
    width: float | None = None
    y_centre: float | None = None
    rake: float = RAKE_ANGLE
    height: float | None = None
    length: float | None = None
    distance: float | None = None
    kn_factor: float = KN_FACTOR
    friction: float = FRICTION
    layer: Layer | None = None
    layer_material: str = "soft"
    valley_cutoff: float | None = None
    name = "scratch"
    velocity_attr = "cutter_velocity_m_s"

    def __post_init__(self) -> None:
        if self.cutter not in CUTTERS:
            raise ValueError(f"cutter must be one of {CUTTERS}, got {self.cutter!r}")
        check_range("depth [m]", self.depth, 0.0, 10.0, low_open=True)
        for name in ("width", "height", "length", "distance"):
            v = getattr(self, name)
            if v is not None:
                check_range(f"{name} [m]", v, 0.0, 10.0, low_open=True)
        check_range("rake [rad]", self.rake, 0.0, 0.5 * math.pi, high_open=True)
        check_range("kn_factor", self.kn_factor, 0.0, 1e6, low_open=True)
        check_range("friction", self.friction, 0.0, 10.0)
        if self.layer is not None:
            scratch_material(self.layer_material)
        if self.valley_cutoff is not None:
            check_range("valley_cutoff [m]", self.valley_cutoff, 0.0, 10.0, low_open=True)

    def default_loading(self) -> Loading:
        return default_loading()

    def geometry(self, setup: Setup) -> ScratchGeometry:
        a = setup.specimen
        lo, hi = a.bounds()
        if {"length_m", "width_m", "height_m"} <= set(a.info):  # the genesis box
            box = [a.info["length_m"], a.info["width_m"], a.info["height_m"]]
        else:
            box = hi
        L, W, H = (float(v) for v in box)
        w = W if self.width is None else self.width
        yc = 0.5 * W if self.y_centre is None else self.y_centre
        h = 2.0 * self.depth if self.height is None else self.height
        lb = self.depth if self.length is None else self.length
        shape = CutterShape(self.cutter, self.depth, w, yc, self.rake, h, lb)
        rbar, rmax = float(a.radius.mean()), float(a.radius.max())
        skin = 0.1 * rbar if loading_of(self, setup).skin is None \
            else loading_of(self, setup).skin * rbar
        slots = graveyard_slots(L, *neighbor_box(a.position, a.radius), rmax,
                                2.0 * rmax + 2.0 * skin + 0.1 * rmax)
        return ScratchGeometry(L, W, H, shape, -0.2 * rbar,
                               0.8 * L if self.distance is None else self.distance,
                               rbar, rmax, slots)

    def check(self, setup: Setup) -> None:
        """Refuse a 2D specimen, a cut deeper than the prism, a cutter wider than it or off
        its sides, a box cutter whose bottom is shorter than its rake face's run, a distance
        past the far end."""
        if setup.specimen.dim != 3:
            raise ValueError("specimen: the scratch test is 3D (a prism: x along the cut, z up)")
        g = self.geometry(setup)
        s = g.shape
        if not s.depth < g.height:
            raise ValueError(f"depth = {s.depth * 1e3:.4g} mm: must be < the prism's height "
                             f"{g.height * 1e3:.4g} mm")
        if s.y_centre - 0.5 * s.width < -1e-12 or s.y_centre + 0.5 * s.width > g.width + 1e-12:
            raise ValueError(f"width = {s.width * 1e3:.4g} mm at y = {s.y_centre * 1e3:.4g} mm "
                             f"reaches past the prism's sides (W = {g.width * 1e3:.4g} mm)")
        if s.kind == "box" and not s.length > s.height * math.tan(s.rake):
            raise ValueError("length: a box cutter's bottom must be longer than h tan(rake)")
        if not g.distance < g.length:
            raise ValueError(f"distance = {g.distance * 1e3:.4g} mm: must be < the prism's "
                             f"length {g.length * 1e3:.4g} mm")
        if self.layer is not None:
            lay = self.layer
            if lay.axis != 0 or lay.lo < 0.0 or lay.hi > g.length:
                raise ValueError(f"layer = {lay.lo * 1e3:.4g}–{lay.hi * 1e3:.4g} mm along axis "
                                 f"{lay.axis}: must be a slab across the cut (axis 0) inside "
                                 f"0–{g.length * 1e3:.4g} mm")
            self.layer_factor(setup)

    def stages(self, setup: Setup) -> tuple[str, ...]:
        return ("load",)

    def stage(self, setup: Setup, geo: ScratchGeometry, name: str, dt: float | None) -> Stage:
        """The fixed faces (walls 0–3, frictionless, the particles' stiffness) and the cutter
        (walls 4…, moving at V_x); the L cutter's debris removal between chunks."""
        v = loading_of(self, setup).velocity
        walls = fixed_faces(geo.length, geo.width, geo.height, 2.0 * geo.max_radius,
                            0.45 * geo.height)
        walls += cutter_walls(geo.shape, geo.tip_x0, geo.height, v, self.kn_factor,
                              self.friction)
        edit = remove_debris(geo) if geo.shape.kind == "L" else None
        factor, zones = None, ()
        if self.layer is not None:
            a = setup.specimen
            _, (normal, shear) = scratch_material(self.layer_material)
            factor = np.where(self.layer.particles(a.position), self.layer_factor(setup), 1.0)
            zones = ((self.layer.bonds(a.position, a.bonds), normal, shear),)
        return Stage(name, tuple(walls), RECORDS, chunk_records=10, edit=edit,
                     stiffness_factor=factor, strength_zones=zones)

    def layer_factor(self, setup: Setup) -> float:
        """E_c(layer)/E_c(prism): the layer's stiffness factor; a layer material that differs
        from the prism's in more than its moduli (with one E_c/Ē_c) is refused."""
        base = setup.material
        mat, _ = scratch_material(self.layer_material)
        factor = mat.contact_modulus / base.contact_modulus
        same = dataclasses.replace(mat, contact_modulus=base.contact_modulus,
                                   bond_modulus=base.bond_modulus,
                                   contact_2d=base.contact_2d, contact_3d=base.contact_3d)
        if same != base or not math.isclose(mat.bond_modulus / base.bond_modulus, factor,
                                            rel_tol=1e-12):
            raise ValueError(f"layer_material {self.layer_material!r}: a layer may differ "
                             "from the prism's material in its moduli (one factor on E_c and "
                             "Ē_c) and bond strengths only")
        return factor

    def seated(self, geo: ScratchGeometry, state) -> ScratchGeometry:
        return geo

    def stop(self, setup: Setup, geo: ScratchGeometry):
        def cond(rec: dict) -> bool:
            return bool(self.curves(rec, geo)["distance"][-1] >= geo.distance)

        return cond

    def curves(self, rec: dict, geo: ScratchGeometry) -> dict[str, np.ndarray]:
        """The cutting distance s [m] (the tip's travel past x = 0), the cutter's horizontal
        force F_h (on the rock, +x) and vertical force F_v (of the rock on the cutter, +z) [N],
        the rake face's F_c (x) [N]."""
        f = np.asarray(rec["wall_force"], float)[:, N_FIXED:]
        x = np.asarray(rec["wall_position"], float)[:, N_FIXED, 0]
        return {"distance": x - self._face_offset(geo),
                "force_h": -f[:, :, 0].sum(1), "force_v": f[:, :, 2].sum(1),
                "force_c": -f[:, 0, 0]}

    @staticmethod
    def _face_offset(geo: ScratchGeometry) -> float:
        """The rake face wall's centre minus the tip, along x [m]."""
        return -0.5 * geo.shape.height * math.tan(geo.shape.rake)

    def variables(self, c: dict, geo: ScratchGeometry) -> dict[str, tuple]:
        return {
            "distance": ("record", c["distance"],
                         {"units": "m", "long_name": "cutting distance s (tip past x = 0)"}),
            "force_h": ("record", c["force_h"],
                        {"units": "N", "long_name": "horizontal cutter force F_h^c"}),
            "force_v": ("record", c["force_v"],
                        {"units": "N", "long_name": "vertical cutter force F_v^c"}),
            "force_c": ("record", c["force_c"],
                        {"units": "N", "long_name": "horizontal force on the rake face F_c"}),
        }

    def readouts(self, c: dict, rec: dict, catalog: dict, geo: ScratchGeometry,
                 setup: Setup) -> dict:
        """The peak F_h (``peak_index``); the mean F_h, F_v over the windows of §5.3, §5.5
        (λ = 4) and §5.6, with E and S (Eqs. 34, 35) over each; the cutter and the prism (its
        mean particle diameter d̄, the spectra's cut-off 1/d̄)."""
        s = geo.shape
        k = int(np.argmax(c["force_h"])) if len(c["force_h"]) else 0
        out = dict(peak_index=k, peak_force_h_n=float(c["force_h"][k]), cutter=s.kind,
                   depth_m=s.depth, cutter_width_m=s.width,
                   cutter_y_centre_m=s.y_centre, rake_angle_rad=s.rake,
                   cutter_height_m=s.height, cutter_length_m=s.length,
                   cutter_kn_factor=self.kn_factor, cutter_friction=self.friction,
                   prism_length_m=geo.length, prism_width_m=geo.width,
                   prism_height_m=geo.height, cut_distance_m=float(c["distance"][-1]),
                   mean_diameter_m=2.0 * geo.mean_radius)
        windows = {"5_3": cutting.WINDOW_5_3, "5_5": cutting.lambda_window(geo.length, 4.0),
                   "5_6": cutting.WINDOW_5_6}
        for key, win in windows.items():
            fh = cutting.window_mean(c["distance"], c["force_h"], win)
            fv = cutting.window_mean(c["distance"], c["force_v"], win)
            out.update({f"window_{key}_m": [float(win[0]), float(win[1])],
                        f"mean_force_h_{key}_n": fh, f"mean_force_v_{key}_n": fv,
                        f"specific_energy_{key}_pa": float(
                            cutting.specific_energy(fh, s.width, s.depth)),
                        f"drilling_strength_{key}_pa": float(
                            cutting.drilling_strength(fv, s.width, s.depth))})
        if self.layer is not None:
            out.update(self._layer_readouts(c, geo, setup))
        return out

    def _layer_readouts(self, c: dict, geo: ScratchGeometry, setup: Setup) -> dict:
        """The layer (material, bounds, its particles and bonds) and the valley of F_h over
        §5.7.2's window 10–70 mm, low-passed within the window (where s advances uniformly,
        past the cutter's ramp): dip [N], length [m], bottom [m]; NaN where the cut has no
        valley there."""
        a, lay = setup.specimen, self.layer
        cutoff = geo.shape.depth if self.valley_cutoff is None else self.valley_cutoff
        out = dict(layer_material=self.layer_material, layer_lo_m=lay.lo, layer_hi_m=lay.hi,
                   layer_thickness_m=lay.thickness, layer_stiffness_factor=self.layer_factor(
                       setup), n_layer_particles=int(lay.particles(a.position).sum()),
                   n_layer_bonds=int(lay.bonds(a.position, a.bonds).sum()),
                   valley_cutoff_m=cutoff, valley_window_m=list(VALLEY_WINDOW))
        s = np.asarray(c["distance"], float)
        inside = (s >= VALLEY_WINDOW[0]) & (s <= VALLEY_WINDOW[1])  # uniform in s: no ramp
        try:
            v = force_signal.valley(s[inside], np.asarray(c["force_h"], float)[inside],
                                    VALLEY_WINDOW, cutoff)
            out.update(valley_dip_n=v["dip"], valley_length_m=v["length"],
                       valley_bottom_m=v["points"][1][0])
        except ValueError:  # too short a cut, or no valley inside the window
            out.update(valley_dip_n=math.nan, valley_length_m=math.nan,
                       valley_bottom_m=math.nan)
        return out


def scratch(a, cutter: str = "L", depth: float = 0.01, width: float | None = None,
            velocity: float = 5.0, material: str = "S1", seed: int = 0,
            loading: Loading | None = None, dt: float | None = None, dtype=jnp.float64,
            progress: bool = False, contact_3d: str = "series", **options):
    """A scratch test of prism ``a``: ``run_test(Scratch(...), Setup(...))``.

    Args:
        a: the prism (:func:`jaxdem.specimens.prism.make_prism`).
        cutter: 'L' or 'box'.
        depth: d [m].
        width: w [m] (None: the prism's width).
        velocity: V_x [m/s] (ignored when ``loading`` is given).
        material: 'S1', 'M1' or 'M2' (:func:`scratch_material`).
        seed: seed of the per-bond strength draws.
        loading: default :func:`default_loading` at ``velocity``.
        dt: time step [s].
        dtype: float64 or float32.
        progress: show a progress bar.
        contact_3d: the 3D point-contact convention (:class:`~jaxdem.physics.materials
            .Material`): 'series' (jaxdem's default) or 'literal', Eq. 1's 2E_c(R_A + R_B),
            PFC3D's ball stiffness, with which the thesis set its moduli.
        **options: further fields of :class:`Scratch` (y_centre, height, length, distance,
            layer, layer_material, valley_cutoff).

    Returns:
        The result Dataset (``distance``, ``force_h``, ``force_v``, ``force_c`` over
        ``record``; the window means, E and S as attributes; the crack catalog).
    """
    test = Scratch(cutter, depth, width, **options)
    mat, strengths = scratch_material(material)
    mat = dataclasses.replace(mat, contact_3d=contact_3d)
    setup = Setup(a, beta=math.inf, material=mat, strengths=strengths, seed=seed,
                  loading=default_loading(velocity) if loading is None else loading,
                  dtype=str(jnp.dtype(dtype)), dt=dt)
    ds = run_test(test, setup, progress=progress)
    ds.attrs["material_name"] = material
    return ds
