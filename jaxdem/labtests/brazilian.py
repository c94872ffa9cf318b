"""The Brazilian test of the thesis' Chapter III (MODEL.md §14.5).

A disk of diameter D (2D: unit thickness; 3D: a slice of thickness t between frictionless
front and back walls, plane strain as Section 3.4) is compressed along y by two flat walls
whose velocities are ramped to ±V/2 (friction 0.5 by default, not MODEL.md A16's
frictionless walls: :func:`default_loading` says why). Read-outs: the wall load P (mean of
the two walls), the walls' approach, N_d and N_b over ``record``; the nominal strength Eq. 13,
σ_BTS = 2P/(πDt); Section 3.6.1's three stresses, crack initiation (D_3), nominal peak (A_3)
and apparent peak (:func:`jaxdem.analysis.mechanisms.brazilian_stages`); and the failure
scenario (:func:`jaxdem.analysis.mechanisms.classify_scenario`).
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

from jaxdem.analysis.mechanisms import brazilian_stages, classify_scenario
from jaxdem.common.validation import check_range
from jaxdem.engine.scene import Scene
from jaxdem.labtests.energy import cumulative_work
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.post_peak import POST_PEAK_WINDOW, post_peak
from jaxdem.labtests.protocol import Stage, loading_of
from jaxdem.labtests.runner import run_test
from jaxdem.labtests.setup import Setup
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import Assembly
from jaxdem.specimens.disks import DiskGeometry, disk_geometry

LOAD_AXIS = 1  # y: the loading axis in 2D and 3D (z is the 3D disk's axis)
RECORDS = ("step", "wall_load", "wall_position", "bond_counts", "kinetic_energy")


def default_loading():
    """The thesis' Brazilian loading (MODEL.md §14.5): each wall at V/2 = 0.025 m/s (V = 0.05
    m/s), ramped over 2,000 steps, after the disk is seated at 0.02 MPa (see
    :meth:`Brazilian.stage`); the test stops when the load has fallen to 70 % of its peak.

    The loading walls have the particles' friction, μ_w = 0.5 (Table 2.1's μ; the thesis does
    not state the platens' friction), departing from MODEL.md A16's frictionless walls
    because between frictionless walls nothing holds a disk's rotation: a disk touching each
    wall at one rim particle off the axis is in unstable equilibrium and spins, losing its
    load with no bond broken, whereas frictional contact points cannot slip
    (docs/design_notes.md). ``Loading(wall_friction=0)`` restores frictionless walls.

    Returns:
        The :class:`~jaxdem.labtests.loading.Loading`.
    """
    return Loading(velocity=0.025, ramp_steps=2000, stop_fraction=0.7, max_steps=1_000_000,
                   seating_stress=0.02e6, confine_steps=200_000, wall_friction=0.5)


# The thesis' loading, from what it states (docs/brazilian.md, "The loading"): Chapter V calls
# a cutter at V = 0.5 m/s quasi-static against V_P = 2120.8 m/s (V/V_P = 2.36e-4); the P-wave
# speed V_P = sqrt(E(1 − ν)/(ρ(1 + ν)(1 − 2ν))) of the 2D material of Table 2.2 (E′ = 49.38
# GPa and ν′ = 0.297, the means over its three β; ρ = 2630 kg/m³ × (1 − 0.16), the porosity
# of MODEL.md §14.1) is 5,463 m/s, so the walls approach at V = 1.29 m/s, each at V/2.
THESIS_RATE_V_OVER_VP = 0.5 / 2120.8
THESIS_2D_E, THESIS_2D_NU, THESIS_2D_RHO = 49.38e9, 0.297, 2630.0 * (1 - 0.16)
THESIS_REFERENCE_D = 0.28  # [m] the disk of Section 3.6.1, where the strain rate is matched


def p_wave_speed(e: float, nu: float, rho: float) -> float:
    """V_P = √(E(1 − ν)/(ρ(1 + ν)(1 − 2ν))) [m/s] (Section 5.2's formula) of Young's modulus
    ``e`` [Pa], Poisson's ratio ``nu`` and density ``rho`` [kg/m³]."""
    return math.sqrt(e * (1 - nu) / (rho * (1 + nu) * (1 - 2 * nu)))


def thesis_loading(constant_strain_rate: bool = False) -> Loading:
    """The thesis' loading as a named protocol: :func:`default_loading` with each wall at
    V/2, V = 2.36×10⁻⁴ V_P (Chapter V's quasi-static cutter, V_x/V_P) of the 2D material of
    Table 2.2 (V_P = 5,463 m/s: each wall at 0.644 m/s). With ``constant_strain_rate`` a disk
    of diameter D is loaded at that speed × D/0.28 m: the strain rate V/D of the 280 mm disk
    of Section 3.6.1 at every size (at a constant speed a small disk is loaded at a higher
    strain rate than a large one).

    Returns:
        The :class:`~jaxdem.labtests.loading.Loading`.
    """
    v = THESIS_RATE_V_OVER_VP * p_wave_speed(THESIS_2D_E, THESIS_2D_NU, THESIS_2D_RHO)
    return dataclasses.replace(default_loading(), velocity=0.5 * v,
                               strain_rate_reference=THESIS_REFERENCE_D
                               if constant_strain_rate else 0.0)


def wall_speed(loading: Loading, diameter: float) -> float:
    """Each wall's terminal speed [m/s] for a disk of ``diameter`` [m]: ``loading.velocity``,
    scaled by D/``strain_rate_reference`` when that is set."""
    ref = loading.strain_rate_reference
    return loading.velocity * (diameter / ref if ref > 0 else 1.0)


SEAT_SPEED = 4.0  # the seating servo's speed limit, in terminal wall velocities
SEAT_TOLERANCE = 0.25  # seated: both servo walls within ±25 % of the seating load ...
SEAT_PERSIST = 5  # ... for this many records


def seating_load(g: DiskGeometry, stress: float) -> float:
    """The wall load P [N] (2D: per metre) at which the nominal stress 2P/(πDt) is ``stress``."""
    return 0.5 * stress * math.pi * g.diameter * g.thickness


RIM_SECTOR_ARC = 4.0  # [largest radii] arc length of a sector of the rim check (two diameters)
RIM_TOLERANCE = 3.0  # [largest radii] how far a sector's outermost particle may fall inside


def rim_gap(a: Assembly) -> tuple[float, float]:
    """How far the rim of a disk specimen falls inside its circle.

    Args:
        a: the specimen (2D disk or 3D slice along z).

    Returns:
        (gap [m], angle [deg]): the largest distance, over sectors around the centre of
        :data:`RIM_SECTOR_ARC` largest radii of arc each, between the circle through the
        outermost particle and the outermost particle surface of a sector, and the
        sector's mid angle.
    """
    g = disk_geometry(a)
    sectors = max(12, int(math.pi * g.diameter / (RIM_SECTOR_ARC * float(a.radius.max()))))
    x = a.position[:, :2] - g.centre[:2]
    rho = np.linalg.norm(x, axis=1) + a.radius
    sector = ((np.arctan2(x[:, 1], x[:, 0]) + np.pi) / (2 * np.pi) * sectors).astype(int)
    sector %= sectors
    outer = np.zeros(sectors)
    np.maximum.at(outer, sector, rho)
    k = int(np.argmin(outer))
    return 0.5 * g.diameter - float(outer[k]), (k + 0.5) * 360.0 / sectors - 180.0


def not_a_disk(a: Assembly) -> str | None:
    """Why ``a`` is not a disk for the Brazilian test (its rim falls more than
    :data:`RIM_TOLERANCE` largest radii inside its circle somewhere), or None.

    Args:
        a: the specimen (without batch padding).

    Returns:
        The reason as a phrase (mm, deg), or None for a disk.
    """
    gap, angle = rim_gap(a)
    limit = RIM_TOLERANCE * float(a.radius.max())
    if gap <= limit:
        return None
    return (f"its rim falls {gap * 1e3:.3g} mm inside its circle at {angle:.0f} deg; at most "
            f"{RIM_TOLERANCE:g} largest radii = {limit * 1e3:.3g} mm")


def _seat_gain(sc: Scene) -> Scene:
    """The seating servos' gain: half of what one particle contact absorbs per step (the
    scene's largest contact stiffness and its time step)."""
    prm = sc.params
    gain = 0.5 / (float(jnp.max(prm.kn_self)) * float(prm.dt))
    wp = prm.walls.set(gain=prm.walls.gain.at[:2].set(gain))
    return dataclasses.replace(sc, params=prm.set(walls=wp))


@dataclasses.dataclass(frozen=True)
class Brazilian:
    """The Brazilian test (MODEL.md §14.5): a disk between two flat walls moving at ±V/2
    along y, after a seating stage when ``Loading.seating_stress`` > 0."""

    name = "brazilian"
    velocity_attr = "wall_velocity_m_s"

    def default_loading(self) -> Loading:
        return default_loading()

    def check(self, setup: Setup) -> None:
        """Refuse a specimen that is not a disk: a failed genesis (``equilibrium_reached``
        0), or a rim that falls short of the circle through its outermost particle by more
        than :data:`RIM_TOLERANCE` largest radii in any sector of the rim two particle
        diameters long (a rectangle, an ellipse, a notched disk)."""
        a = setup.specimen
        if a.info.get("equilibrium_reached", 1) in (0, False):
            raise ValueError("specimen: its genesis did not reach equilibrium "
                             "(equilibrium_reached = 0); make the disk again")
        if setup.ghosts:
            a = a.subset(np.arange(a.n_particles) < a.n_particles - setup.ghosts)
        why = not_a_disk(a)
        if why:
            raise ValueError(f"specimen: not a disk ({why})")

    def geometry(self, setup: Setup) -> DiskGeometry:
        a = setup.specimen
        if setup.ghosts:
            a = a.subset(np.arange(a.n_particles) < a.n_particles - setup.ghosts)
        return disk_geometry(a)

    def stages(self, setup: Setup) -> tuple[str, ...]:
        loading = loading_of(self, setup)
        return ("seating", "load") if loading.seating_stress > 0 else ("load",)

    def stage(self, setup: Setup, geo: DiskGeometry, name: str, dt: float | None) -> Stage:
        """'load' moves the walls at ±V/2. 'seating' first brings the disk to a small
        seating load, as a laboratory test does: both loading walls are servos on the load of
        ``seating_stress`` (speed at most SEAT_SPEED × V/2, gain half of what one particle
        contact absorbs per step). In 3D frictionless front and back walls hold the slice
        (plane strain). With ``Loading.rigid_restraint`` the disk's rigid motion across the
        loading axis and its rigid rotation in its plane are removed after every step."""
        loading = loading_of(self, setup)
        d = setup.specimen.dim
        ey = np.zeros(d)
        ey[LOAD_AXIS] = 1.0
        v = wall_speed(loading, geo.diameter)
        bottom = geo.centre.copy()
        bottom[LOAD_AXIS] = geo.lo
        top = geo.centre.copy()
        top[LOAD_AXIS] = geo.hi
        mu = loading.wall_friction
        seating = name == "seating"
        if seating:
            seat = dict(servo=True, target_load=seating_load(geo, loading.seating_stress),
                        gain=1.0, vmax=SEAT_SPEED * v, friction=mu)
            walls = [Wall.plane(tuple(bottom), tuple(ey), **seat),
                     Wall.plane(tuple(top), tuple(-ey), **seat)]
        else:
            walls = [Wall.plane(tuple(bottom), tuple(ey), velocity=tuple(v * ey), friction=mu),
                     Wall.plane(tuple(top), tuple(-ey), velocity=tuple(-v * ey), friction=mu)]
        if d == 3:  # plane strain: frictionless front and back walls, held
            ez = np.array([0.0, 0.0, 1.0])
            walls += [Wall.plane(tuple(geo.centre - (geo.centre[2] - geo.zlo) * ez), tuple(ez)),
                      Wall.plane(tuple(geo.centre + (geo.zhi - geo.centre[2]) * ez), tuple(-ez))]
        restrain = ((1 - LOAD_AXIS,), True) if loading.rigid_restraint else ((), False)
        return Stage(name, tuple(walls), RECORDS, tune=_seat_gain if seating else None,
                     settle=(SEAT_TOLERANCE, SEAT_PERSIST), must_settle=True,
                     restrain=restrain)

    def seated(self, geo: DiskGeometry, state) -> DiskGeometry:
        """The geometry with the seated walls' positions (the approach is measured from
        there)."""
        y = np.asarray(state.walls.origin[:2, LOAD_AXIS] + state.walls.disp[:2, LOAD_AXIS])
        return dataclasses.replace(geo, lo=float(y[0]), hi=float(y[1]))

    def stop(self, setup: Setup, geo: DiskGeometry):
        loading = loading_of(self, setup)
        return stop_condition(geo, loading.stop_fraction,
                              setup.specimen.n_bonds - setup.padded_bonds)

    def peak_curve(self, c: dict) -> np.ndarray:
        """The load P [N; 2D N/m], whose largest record is the peak (``peak_index``)."""
        return c["load"]

    def curves(self, rec: dict, geo: DiskGeometry) -> dict[str, np.ndarray]:
        return curves(rec, geo)

    def work(self, c: dict, geo: DiskGeometry) -> np.ndarray:
        """∫P d(approach) [J; 2D J/m]: the two walls' work on the disk."""
        return cumulative_work(c["load"], c["displacement"])

    def variables(self, c: dict, geo: DiskGeometry) -> dict[str, tuple]:
        return {
            "displacement": ("record", c["displacement"],
                             {"units": "m", "long_name": "approach of the two walls"}),
            "force": ("record", c["load"], {"units": "N" if geo.dim == 3 else "N/m",
                                           "long_name": "wall load P (mean of the two walls)"}),
            "nominal_stress": ("record", c["nominal_stress"],
                               {"units": "Pa", "long_name": "2P/(pi D t), Eq. 13"}),
            "nb_over_nd": ("record", c["nb_over_nd"], {"long_name": "N_b/N_d"}),
        }

    def readouts(self, c: dict, rec: dict, catalog: dict, geo: DiskGeometry,
                 setup: Setup) -> dict:
        """Section 3.6.1's three stresses (:func:`jaxdem.analysis.mechanisms.brazilian_stages`):
        BTS at the peak load (``bts_peak_pa``, the apparent peak), the nominal peak
        (``bts_nominal_pa``, A_3: the end of the crack-growth segment of N_b/N_d, N_b at β =
        ∞; the peak unless a shallower column segment follows) and the crack-initiation
        stress (``bts_initiation_pa``, D_3 / B_2 / C_1); and the failure scenario
        (:func:`jaxdem.analysis.mechanisms.classify_scenario`)."""
        counts = rec["bond_counts"]
        st = brazilian_stages(rec["step"], counts[:, 2], counts[:, 1], c["nominal_stress"])
        scen = classify_scenario(catalog["position"], catalog["step"], geo.centre,
                                 geo.diameter, LOAD_AXIS)
        k = int(np.argmax(c["load"]))
        w = self.work(c, geo)
        ke = np.asarray(rec["kinetic_energy"], float)
        v = wall_speed(loading_of(self, setup), geo.diameter)
        return dict(
            loading_wall_speed_m_s=v, strain_rate_per_s=2.0 * v / geo.diameter,
            kinetic_energy_fraction_at_peak=float(ke[k] / w[k]) if w[k] > 0 else math.nan,
            diameter_m=geo.diameter, thickness_m=geo.thickness,
            centre_m=[float(v) for v in geo.centre],
            bts_peak_pa=float(c["nominal_stress"][k]), peak_index=k,
            displacement_at_peak_m=float(c["displacement"][k]),
            bts_initiation_pa=st["initiation_pa"], initiation_step=st["initiation_step"],
            initiation_index=st["initiation_index"], initiation_quantity=st["quantity"],
            initiation_segments=st["segments"], bts_nominal_pa=st["nominal_pa"],
            nominal_step=st["nominal_step"], nominal_index=st["nominal_index"],
            nominal_knee=int(st["nominal_knee"]), scenario=scen["scenario"],
            scenario_f_centre=scen["f_centre"], scenario_f_wall=scen["f_wall"],
            scenario_cracks_used=scen["n_used"])


def curves(rec: dict, g: DiskGeometry) -> dict[str, np.ndarray]:
    """Load P [N] (mean of the two walls; 2D: per metre of thickness), the walls' approach
    [m], the nominal stress 2P/(πDt) [Pa] (Eq. 13) and N_b/N_d."""
    load = 0.5 * (rec["wall_load"][:, 0] + rec["wall_load"][:, 1])
    gap = rec["wall_position"][:, 1, LOAD_AXIS] - rec["wall_position"][:, 0, LOAD_AXIS]
    counts = rec["bond_counts"]
    return {"load": load, "displacement": (g.hi - g.lo) - gap,
            "nominal_stress": 2.0 * load / (math.pi * g.diameter * g.thickness),
            "nb_over_nd": counts[:, 2] / np.maximum(counts[:, 1], 1)}


def stop_condition(g: DiskGeometry, fraction: float, n_bonds: int, persist: int = 3,
                   window: float = POST_PEAK_WINDOW):
    """Past the peak: the load has stayed below ``fraction`` of its peak for ``persist``
    records and over a further wall approach of at least ``window`` × the approach at the
    peak, with at least 1 % of the bonds and 20 broken (enough cracks for
    :func:`jaxdem.analysis.mechanisms.classify_scenario`, and the load's early oscillations while
    the disk seats do not end a test); or, whatever broke, below half of ``fraction`` over the
    same records and approach (a softening disk whose bonds soften long before they break is
    then well past its peak).

    The approach window makes the rule the same at every wall speed and record interval
    (a count of records alone spans 25 times more approach at 0.6 m/s with records every 25
    steps than at 0.025 m/s every 100), and lets a load that falls when the centre crack
    splits the disk (A_3) rise again while the two halves are crushed (to B_3, Section
    3.6.1) before the test is ended."""
    least = max(20, int(0.01 * n_bonds))

    def cond(rec: dict) -> bool:
        c = curves(rec, g)
        return post_peak(c["load"], c["displacement"], int(rec["bond_counts"][-1, 2]), least,
                         fraction, persist, window)

    return cond


def brazilian(a: Assembly, beta: float = math.inf, material=None, strengths=None,
              seed: int = 0, loading=None, dt: float | None = None, dtype=jnp.float64,
              progress: bool = False, softening: bool | None = None,
              save_state=None, from_state=None, watch=None):
    """The Brazilian test of disk ``a`` (:func:`jaxdem.specimens.disks.disk_specimen`):
    ``run_test(Brazilian(), Setup(a, ...))``.

    Args:
        a: the disk.
        beta: softening coefficient β.
        material: micro-parameters (default Table 2.1).
        strengths: (normal, shear) bond strength laws (default Table 2.2 for β).
        seed: seed of the per-bond strength draws.
        loading: default :func:`default_loading`.
        dt: time step [s].
        dtype: float64 or float32.
        progress: show a progress bar.
        softening: compile the softening branch even for β = ∞.
        save_state: write the final state to this checkpoint file (:func:`run_test`).
        from_state: continue the loading stage from this checkpoint (:func:`run_test`).
        watch: checkpoints during the loading, run-time estimate and time limit
            (:class:`jaxdem.labtests.watch.Watch`, :func:`run_test`).

    Returns:
        The result Dataset: ``displacement`` (walls' approach, m), ``force`` P (N; 2D per
        metre), ``nominal_stress`` 2P/(πDt) (Pa, Eq. 13), the bond counts and ``nb_over_nd``
        over ``record``; attributes ``bts_peak_pa`` (apparent peak), ``bts_nominal_pa`` (nominal
        peak A_3), ``bts_initiation_pa`` (crack initiation), ``scenario`` ('I',
        'II', 'transition' or 'undetermined') and the rest of
        :func:`jaxdem.labtests.result.result_dataset`.
    """
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    kw = {} if material is None else {"material": material}
    setup = Setup(a, beta=beta, strengths=strengths, seed=seed, loading=loading,
                  dtype=str(jnp.dtype(dtype)), dt=dt, softening=softening, **kw)
    return run_test(Brazilian(), setup, progress=progress, save_state=save_state,
                    from_state=from_state, watch=watch)
