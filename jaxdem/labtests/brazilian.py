"""The Brazilian test of the thesis' Chapter III (MODEL.md §14.5).

A disk of diameter D (2D: unit thickness; 3D: a slice of thickness t between frictionless
front and back walls, plane strain as Section 3.4) is compressed along y by two frictionless
flat walls whose velocities are ramped to ±V/2. Read-outs: the wall load P (mean of the two
walls), the walls' approach, N_d and N_b over ``record``; the nominal strength Eq. 13,
σ_BTS = 2P/(πDt); the crack-initiation stress (:func:`jaxdem.analysis.mechanisms.crack_initiation`)
and the failure scenario (:func:`jaxdem.analysis.mechanisms.classify_scenario`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time

import jax.numpy as jnp
import numpy as np

from jaxdem import __version__
from jaxdem.common.validation import check_range
from jaxdem.specimens.assembly import Assembly
from jaxdem.specimens.assembly import porosity as measured_porosity

LOAD_AXIS = 1  # y: the loading axis in 2D and 3D (z is the 3D disk's axis)


PACKINGS = ("genesis", "pack", "round")


def disk_specimen(diameter: float, dim: int = 2, seed: int = 0, thickness: float = 0.01,
                  rmin: float = 0.8e-3, rmax: float = 1.66e-3, packing: str = "genesis",
                  **genesis) -> Assembly:
    """A bonded disk of ``diameter`` [m] (3D: of ``thickness`` [m] along z) with the thesis'
    particles (radii ``rmin``–``rmax``) by default.

    ``packing`` 'pack' carves the disk from a dense random packing of a square
    (:func:`jaxdem.specimens.genesis.pack_box`, geometric overlap relaxation, porosity 0.18 in 2D) and
    bonds every contact, dropping particles with fewer than two bonds until none is left: a
    280 mm disk in 52 s here (10,246 disks), where the genesis below ran at about 70
    steps/s, some two hours for the rounds it needs. A carved rim is as rough as a particle:
    a flat wall then loads one or two rim particles, and in a 280 mm disk (seed 1, β = 0.1)
    these lost their bonds at 3.5 MPa and rolled out between wall and disk, spinning at
    about 1,000 rad/s, and the load fell away with 13 bonds broken. 'round' makes the same
    packing inside the disk's circular rim (``pack_box(container='disk')``), as fast, with a
    rim as smooth as the genesis' (mean depth below the circle 0.45–0.65 mm for a 40 mm disk,
    against 1.65–2.1 mm carved and 0.54 mm from the genesis). 'genesis' (default) is PFC's
    procedure:

    2D: the genesis runs inside a circular wall (:func:`jaxdem.specimens.genesis.make_assembly` with
    ``container='disk'``), so the rim is smooth (a disk carved from a box has a rim as rough
    as a particle, and rocks on flat walls). 3D: inside a cylindrical wall the genesis did
    not reach the isotropic stress (the thin slice's stress swung between 0 and 10 kPa over
    12 rounds), so the disk is carved from a genesis box of side D + 8 r_max and thickness t.
    """
    from jaxdem.specimens.assembly import carve_cylinder
    from jaxdem.specimens.genesis import make_assembly

    check_range("diameter [m]", diameter, 8.0 * rmax, 10.0, low_open=True)
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim!r}")
    if packing not in PACKINGS:
        raise ValueError(f"packing must be one of {PACKINGS}, got {packing!r}")
    if packing in ("pack", "round"):
        return _packed_disk(diameter, dim, seed, thickness, rmin, rmax, packing)
    if dim == 2:
        genesis.setdefault("round_steps", disk_round_steps(diameter))
        disk = make_assembly((diameter, diameter), rmin=rmin, rmax=rmax, seed=seed,
                             container="disk", **genesis)
        disk.info.update(diameter_m=diameter, thickness_m=1.0)
        return disk
    check_range("thickness [m]", thickness, 4.0 * rmax, diameter)
    genesis.setdefault("tolerance", 0.2)
    genesis.setdefault("kinetic_ratio", math.inf)
    genesis.setdefault("round_steps", 2000)
    side = diameter + 8.0 * rmax
    parent = make_assembly((side, side, thickness), rmin=rmin, rmax=rmax, seed=seed,
                           **genesis)
    disk = carve_cylinder(parent, (0.5 * side, 0.5 * side, 0.5 * thickness), 0.5 * diameter,
                          height=2.0 * thickness, diameter_m=diameter, thickness_m=thickness,
                          parent_particles=parent.n_particles)
    disk.info["porosity"] = measured_porosity(disk, region="disk")
    return disk


def _packed_disk(diameter: float, dim: int, seed: int, thickness: float, rmin: float,
                 rmax: float, packing: str = "pack") -> Assembly:
    from jaxdem.specimens.genesis import install_bonds, pack_box

    round_rim = packing == "round"
    side = diameter if round_rim else diameter + 4.0 * rmax
    size = (side, side) if dim == 2 else (side, side, thickness)
    x, r = pack_box(size, rmin=rmin, rmax=rmax, seed=seed,
                    container="disk" if round_rim else "box")
    centre = np.full(2, 0.5 * side)
    keep = np.linalg.norm(x[:, :2] - centre, axis=1) + r <= 0.5 * diameter * (1 + 1e-9)
    x, r = x[keep], r[keep]
    dropped = 0
    while True:
        bonds = install_bonds(x, r)
        deg = np.bincount(bonds.ravel(), minlength=len(r))
        if np.all(deg >= 2):
            break
        dropped += int(np.sum(deg < 2))
        x, r = x[deg >= 2], r[deg >= 2]
    how = "packed inside a circular rim" if round_rim else "disk carved"
    a = Assembly(x, r, bonds, 2630.0, dict(
        procedure=f"pack_box (dense random packing, overlaps relaxed), {how}, bonds at "
                  "every contact, particles with fewer than 2 bonds dropped",
        seed=seed, rmin_m=rmin, rmax_m=rmax, dropped_particles=dropped,
        diameter_m=diameter, thickness_m=1.0 if dim == 2 else thickness, packing=packing))
    a.info["porosity"] = measured_porosity(a, region="disk")
    a.info["coordination"] = a.coordination()
    return a


def disk_round_steps(diameter: float) -> int:
    """Steps of each equilibrium round of a 2D disk's genesis: 125 per mm of diameter, at
    least 3,000 and at most 20,000. A round must outlast the disk's settling, which grows
    with its size; measured: with 3,000-step rounds an 80 mm disk ended its 40 rounds at
    0.077 MPa of the 0.5 MPa isotropic stress (porosity 0.34, 157 floaters removed), and
    with 10,000 it reached 0.51 MPa in 33 rounds (porosity 0.25, 37 floaters)."""
    return int(min(20_000, max(3_000, 125 * diameter * 1e3)))


def specimen_file(directory: str | os.PathLike, dim: int, diameter: float, seed: int,
                  packing: str = "genesis") -> str:
    """Where the sweep keeps the disk of (dim, D, seed, packing)."""
    tail = "" if packing == "genesis" else f"_{packing}"
    return os.path.join(os.fspath(directory),
                        f"disk{dim}d_D{round(diameter * 1e3, 3):g}mm_seed{seed}{tail}.nc")


def cached_disk(directory: str | os.PathLike, dim: int, diameter: float, seed: int,
                packing: str = "genesis", **kw) -> Assembly:
    """The disk of :func:`disk_specimen` from ``directory``, made (and saved atomically) when
    absent."""
    from jaxdem.specimens.assembly import load, save

    path = specimen_file(directory, dim, diameter, seed, packing)
    if os.path.exists(path):
        return load(path)
    os.makedirs(os.fspath(directory), exist_ok=True)
    a = disk_specimen(diameter, dim=dim, seed=seed, packing=packing, **kw)
    save(a, path)
    return a


@dataclasses.dataclass(frozen=True)
class DiskGeometry:
    """``centre`` [d] of the disk, ``diameter`` D [m], ``thickness`` t [m] (1 in 2D), the
    walls' initial positions along y (``lo``, ``hi``) and along z in 3D (``zlo``, ``zhi``)."""

    dim: int
    centre: np.ndarray
    diameter: float
    thickness: float
    lo: float
    hi: float
    zlo: float = 0.0
    zhi: float = 0.0


def disk_geometry(a: Assembly) -> DiskGeometry:
    """Geometry of a disk specimen read from its particles."""
    lo, hi = a.bounds()
    c = 0.5 * (lo + hi)
    rho = np.linalg.norm(a.position[:, :2] - c[:2], axis=1) + a.radius
    d = 2.0 * float(rho.max())
    if a.dim == 2:
        return DiskGeometry(2, c, d, 1.0, float(lo[1]), float(hi[1]))
    return DiskGeometry(3, c, d, float(hi[2] - lo[2]), float(lo[1]), float(hi[1]),
                        float(lo[2]), float(hi[2]))


def default_loading():
    """The thesis' Brazilian loading (MODEL.md §14.5): each wall at V/2 = 0.025 m/s (V = 0.05
    m/s), ramped over 2,000 steps, after the disk is seated at 0.02 MPa (see :func:`build`);
    the test stops when the load has fallen to 70 % of its peak.

    The loading walls have the particles' friction, μ_w = 0.5 (Table 2.1's μ; the thesis does
    not state the platens' friction, and MODEL.md A16 recommends frictionless walls). Where we
    depart from A16, and why: between frictionless walls nothing holds a disk's rotation,
    and a disk touching each wall at one rim particle off the axis is in unstable
    equilibrium. Measured on the 40 mm disk (171 particles, β = ∞): its spin grew about 3×
    every 2,000 steps, to 72 rad/s, and the load fell from 3.5 MPa to 0.1 MPa with no bond
    broken, then rose again. With friction the contacts hold the rotation: the contact
    points cannot slip. ``Loading(wall_friction=0)`` restores frictionless walls."""
    from jaxdem.labtests.uniaxial import Loading

    return Loading(velocity=0.025, ramp_steps=2000, stop_fraction=0.7, max_steps=1_000_000,
                   seating_stress=0.02e6, confine_steps=200_000, wall_friction=0.5)


SEAT_SPEED = 4.0  # the seating servo's speed limit, in terminal wall velocities
SEAT_TOLERANCE = 0.25  # seated: both servo walls within ±25 % of the seating load ...
SEAT_PERSIST = 5  # ... for this many records


def seating_load(g: DiskGeometry, stress: float) -> float:
    """The wall load P [N] (2D: per metre) at which the nominal stress 2P/(πDt) is ``stress``."""
    return 0.5 * stress * math.pi * g.diameter * g.thickness


def build(a: Assembly, beta: float, material=None, strengths=None, seed: int = 0,
          loading=None, dt: float | None = None, dtype=jnp.float64,
          softening: bool | None = None, ghosts: int = 0, padded_bonds: int = 0,
          stage: int = 2):
    """The scene of a Brazilian test of disk ``a``; ``ghosts`` > 0 marks the last particles
    of ``a`` and ``padded_bonds`` its last bonds as padding (see :func:`pad`): they are held
    fixed and touch nothing.

    ``stage`` 2 loads the disk (walls at ±V/2). ``stage`` 1 seats it, as a laboratory test
    brings its platens to a small seating load first: both loading walls are servos on the
    load of ``loading.seating_stress`` (speed at most SEAT_SPEED × V/2, gain half of what
    one particle contact absorbs per step). Without it, the first touch of a wall at V/2 on
    a single rim particle (at D = 280 mm the rim is flat to within a particle over ±20 mm of
    the axis) kicked a 282 mm disk into free flight at 0.036 m/s, which local damping does
    not damp: over 300,000 steps the walls closed 1.15 mm and the load stayed near zero."""
    from jaxdem.engine.scene import build_scene
    from jaxdem.labtests.uniaxial import thesis_strengths
    from jaxdem.physics.materials import Material
    from jaxdem.physics.particles import make_particles, prescribe
    from jaxdem.physics.walls import Wall

    material = Material() if material is None else material
    loading = default_loading() if loading is None else loading
    normal, shear = thesis_strengths(beta) if strengths is None else strengths
    g = disk_geometry(a.subset(np.arange(a.n_particles) < a.n_particles - ghosts)
                      if ghosts else a)
    d = a.dim
    p = make_particles(a.position, a.radius, density=a.density, dtype=dtype)
    if ghosts:
        mask = np.arange(a.n_particles) >= a.n_particles - ghosts
        p = prescribe(p, mask, (0.0,) * d)
    ey = np.zeros(d)
    ey[LOAD_AXIS] = 1.0
    v = loading.velocity
    bottom = g.centre.copy()
    bottom[LOAD_AXIS] = g.lo
    top = g.centre.copy()
    top[LOAD_AXIS] = g.hi
    mu = loading.wall_friction
    if stage == 1:
        seat = dict(servo=True, target_load=seating_load(g, loading.seating_stress), gain=1.0,
                    vmax=SEAT_SPEED * v, friction=mu)
        walls = [Wall.plane(tuple(bottom), tuple(ey), **seat),
                 Wall.plane(tuple(top), tuple(-ey), **seat)]
    else:
        walls = [Wall.plane(tuple(bottom), tuple(ey), velocity=tuple(v * ey), friction=mu),
                 Wall.plane(tuple(top), tuple(-ey), velocity=tuple(-v * ey), friction=mu)]
    if d == 3:  # plane strain: frictionless front and back walls, held
        ez = np.array([0.0, 0.0, 1.0])
        walls += [Wall.plane(tuple(g.centre - (g.centre[2] - g.zlo) * ez), tuple(ez)),
                  Wall.plane(tuple(g.centre + (g.zhi - g.centre[2]) * ez), tuple(-ez))]
    records = ("step", "wall_load", "wall_position", "bond_counts", "kinetic_energy")
    sc = build_scene(p, a.bonds, material=material, beta=beta, normal_strength=normal,
                     shear_strength=shear, seed=seed, walls=walls, dt=dt,
                     safety=loading.safety, ramp_steps=loading.ramp_steps, records=records,
                     record_every=loading.record_every,
                     softening=not math.isinf(beta) if softening is None else softening,
                     padded_bonds=padded_bonds, **loading.scene_kwargs(a.radius))
    if stage == 1:  # the servo gain needs the scene's time step and contact stiffness
        prm = sc.params
        gain = 0.5 / (float(jnp.max(prm.kn_self)) * float(prm.dt))
        wp = prm.walls.set(gain=prm.walls.gain.at[:2].set(gain))
        sc = dataclasses.replace(sc, params=prm.set(walls=wp))
    return sc, g


def seated(seat, load_scene, g: DiskGeometry):
    """The loading stage's start from a seating run (a :class:`jaxdem.engine.loop.RunResult`) for the
    loading scene ``load_scene`` (:func:`jaxdem.engine.loop.restarted`: seated particles, bonds,
    free contacts and walls, the step counter and the velocity ramp restarted), and the
    geometry with the seated wall positions (the approach is measured from there). Returns
    (state, geometry)."""
    from jaxdem.engine.loop import restarted

    st = seat.state
    y = np.asarray(st.walls.origin[:2, LOAD_AXIS] + st.walls.disp[:2, LOAD_AXIS])
    return restarted(st, load_scene), dataclasses.replace(g, lo=float(y[0]), hi=float(y[1]))


def run_tests(seats: list, loads: list, geos: list[DiskGeometry], n_bonds: list[int], loading,
              states: list | None = None, progress: bool = False, devices: int = 1):
    """Seat (when ``loading.seating_stress`` > 0) and load disks as batched calls
    (:func:`jaxdem.engine.loop.run_batch`; one member takes the plain path). ``seats``/``loads`` the
    stage-1/stage-2 scenes of each member, ``geos`` their geometries. Returns a list of
    (RunResult, geometry from the seated walls, seating steps)."""
    from jaxdem.engine.loop import run_batch
    from jaxdem.labtests.uniaxial import servo_settled

    steps = [0] * len(loads)
    if loading.seating_stress > 0:
        # seated: both loading walls (the servos) within ±SEAT_TOLERANCE of the seating
        # load for SEAT_PERSIST records
        stops = [servo_settled(sc.params.walls, SEAT_TOLERANCE, SEAT_PERSIST) for sc in seats]
        res1 = run_batch(seats, loading.confine_steps, stops=stops, states=states,
                         progress=progress, devices=devices)
        for b, r in enumerate(res1):
            if r.stopped_by != "stop condition":
                raise RuntimeError(f"member {b}: the disk was not seated within "
                                   f"{loading.confine_steps} steps (confine_steps)")
        pairs = [seated(r, sc, g) for r, sc, g in zip(res1, loads, geos, strict=True)]
        states = [p[0] for p in pairs]
        geos = [p[1] for p in pairs]
        steps = [r.steps for r in res1]
        loads = [dataclasses.replace(sc, config=dataclasses.replace(
            sc.config, neighbors=r.scene.config.neighbors)) for sc, r in
            zip(loads, res1, strict=True)]
    stops = [stop_condition(g, loading.stop_fraction, m) for g, m in zip(geos, n_bonds,
                                                                        strict=True)]
    res2 = run_batch(loads, loading.max_steps, stops=stops, states=states, progress=progress,
                     devices=devices)
    return list(zip(res2, geos, steps, strict=True))


def curves(rec: dict, g: DiskGeometry) -> dict[str, np.ndarray]:
    """Load P [N] (mean of the two walls; 2D: per metre of thickness), the walls' approach
    [m] and the nominal stress 2P/(πDt) [Pa] (Eq. 13)."""
    load = 0.5 * (rec["wall_load"][:, 0] + rec["wall_load"][:, 1])
    gap = rec["wall_position"][:, 1, LOAD_AXIS] - rec["wall_position"][:, 0, LOAD_AXIS]
    return {"load": load, "displacement": (g.hi - g.lo) - gap,
            "nominal_stress": 2.0 * load / (math.pi * g.diameter * g.thickness)}


def stop_condition(g: DiskGeometry, fraction: float, n_bonds: int, persist: int = 3):
    """Past the peak: the load has stayed below ``fraction`` of its peak for ``persist``
    records, with at least 1 % of the bonds and 20 broken (enough cracks for
    :func:`jaxdem.analysis.mechanisms.classify_scenario`, and the load's early oscillations while
    the disk seats do not end a test); or, whatever broke, below half of ``fraction`` (a
    softening disk whose bonds soften long before they break is then well past its peak)."""
    least = max(20, int(0.01 * n_bonds))

    def cond(rec: dict) -> bool:
        s = curves(rec, g)["load"]
        if len(s) <= persist:
            return False
        top = s.max()
        low = s[-persist:]
        if top <= 0:
            return False
        if np.all(low < 0.5 * fraction * top):
            return True
        return bool(rec["bond_counts"][-1, 2] >= least and np.all(low < fraction * top))

    return cond


def pad(a: Assembly, n_particles: int, n_bonds: int) -> tuple[Assembly, int, int]:
    """``a`` padded to ``n_particles`` particles and ``n_bonds`` bonds, so that disks of
    different packings batch together: ghost particles (mean radius, held fixed by
    :func:`build`) on a grid beside the disk, 3 r_max apart (beyond the neighbor cutoff) and
    within ±0.3 D of the centre along y (out of the walls' reach), joined by unstretched ghost
    bonds that never load. Returns (padded assembly, ghost particles, ghost bonds); at least
    two ghosts are added whenever bonds need padding."""
    ghosts = n_particles - a.n_particles
    extra_bonds = n_bonds - a.n_bonds
    if ghosts < 0 or extra_bonds < 0:
        raise ValueError(f"cannot pad {a.n_particles} particles / {a.n_bonds} bonds down to "
                         f"{n_particles} / {n_bonds}")
    if extra_bonds and ghosts < 2:
        raise ValueError("padding bonds needs at least two ghost particles")
    if ghosts == 0:
        return a, 0, 0
    g = disk_geometry(a)
    rmax = float(a.radius.max())
    space = 3.0 * rmax
    rows = max(1, int(0.6 * g.diameter // space))
    k = np.arange(ghosts)
    x = np.zeros((ghosts, a.dim))
    x[:, 0] = g.centre[0] + 0.5 * g.diameter + 4.0 * rmax + space * (k // rows)
    x[:, 1] = g.centre[1] - 0.3 * g.diameter + space * (k % rows)
    if a.dim == 3:
        x[:, 2] = g.centre[2]
    first = a.n_particles
    pairs = np.array([(first + b % ghosts, first + (b + 1) % ghosts)
                      for b in range(extra_bonds)], np.int64).reshape(-1, 2)
    pairs = np.sort(pairs, axis=1)
    padded = Assembly(np.vstack([a.position, x]),
                      np.append(a.radius, np.full(ghosts, float(a.radius.mean()))),
                      np.vstack([a.bonds, pairs]), a.density, dict(a.info))
    return padded, ghosts, extra_bonds


def brazilian(a: Assembly, beta: float = math.inf, material=None, strengths=None,
              seed: int = 0, loading=None, dt: float | None = None, dtype=jnp.float64,
              progress: bool = False, softening: bool | None = None):
    """The Brazilian test of disk ``a`` (:func:`disk_specimen`) with softening coefficient
    ``beta``; bond strengths (default Table 2.2 for β, :func:`jaxdem.labtests.uniaxial.thesis_strengths`)
    drawn from ``seed``; ``loading`` default :func:`default_loading`.

    Returns an xarray Dataset over ``record``: ``displacement`` (walls' approach, m), ``force``
    P (N; 2D per metre of thickness), ``nominal_stress`` 2P/(πDt) (Pa, Eq. 13),
    ``n_softening``, ``n_damaged`` (N_d), ``n_broken`` (N_b), ``nb_over_nd``; the crack
    catalog over ``crack``; attributes ``bts_peak_pa``, ``bts_initiation_pa`` (Section 3.6.1,
    :func:`jaxdem.analysis.mechanisms.crack_initiation`), ``scenario`` ('I', 'II', 'transition' or
    'undetermined', :func:`jaxdem.analysis.mechanisms.classify_scenario`) and the micro-parameters.
    """
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    if a.n_bonds == 0:
        raise ValueError("the assembly has no bonds")
    loading = default_loading() if loading is None else loading
    t0 = time.perf_counter()
    sc, g = build(a, beta, material, strengths, seed, loading, dt, dtype, softening)
    seat = None
    if loading.seating_stress > 0:
        seat, _ = build(a, beta, material, strengths, seed, loading, float(sc.params.dt),
                        dtype, softening, stage=1)
    ((res, g, seat_steps),) = run_tests([seat], [sc], [g], [a.n_bonds], loading,
                                         progress=progress)
    return result(a, res, g, beta, material, strengths, seed, loading,
                  time.perf_counter() - t0, seat_steps)


def result(a: Assembly, res, g: DiskGeometry, beta: float, material, strengths, seed: int,
           loading, wall_time: float, seating_steps: int = 0):
    """The Dataset of one Brazilian run of disk ``a`` (see :func:`brazilian`); a padded run's
    ghosts carry no load and never break, so its records and catalog are the disk's."""
    import xarray as xr

    from jaxdem.analysis.mechanisms import classify_scenario, crack_initiation
    from jaxdem.engine.records import crack_catalog, crack_variables
    from jaxdem.labtests.uniaxial import knob_attrs, provenance_attrs, thesis_strengths
    from jaxdem.physics.materials import Material

    material = Material() if material is None else material
    strengths = thesis_strengths(beta) if strengths is None else strengths
    rec = res.records
    c = curves(rec, g)
    counts = rec["bond_counts"]
    nd, nb = counts[:, 1], counts[:, 2]
    cat = crack_catalog(res.scene.params, res.state)
    ini = crack_initiation(rec["step"], nb, nd, c["nominal_stress"])
    scen = classify_scenario(cat["position"], cat["step"], g.centre, g.diameter, LOAD_AXIS)
    k = int(np.argmax(c["load"]))
    axes = "xyz"[: a.dim]
    data = {
        "step": ("record", rec["step"].astype(np.int64)),
        "time": ("record", rec["step"] * float(res.scene.params.dt), {"units": "s"}),
        "displacement": ("record", c["displacement"],
                         {"units": "m", "long_name": "approach of the two walls"}),
        "force": ("record", c["load"], {"units": "N" if a.dim == 3 else "N/m",
                                       "long_name": "wall load P (mean of the two walls)"}),
        "nominal_stress": ("record", c["nominal_stress"],
                           {"units": "Pa", "long_name": "2P/(pi D t), Eq. 13"}),
        "n_softening": ("record", counts[:, 0], {"long_name": "bonds softening now"}),
        "n_damaged": ("record", nd, {"long_name": "bonds ever softened, N_d"}),
        "n_broken": ("record", nb, {"long_name": "broken bonds, N_b"}),
        "nb_over_nd": ("record", nb / np.maximum(nd, 1), {"long_name": "N_b/N_d"}),
        "kinetic_energy": ("record", rec["kinetic_energy"], {"units": "J"}),
    }
    data.update(crack_variables(cat))
    attrs = dict(
        test="brazilian", dim=a.dim, beta=beta, seed=seed, diameter_m=g.diameter,
        thickness_m=g.thickness, centre_m=[float(v) for v in g.centre],
        bts_peak_pa=float(c["nominal_stress"][k]), peak_index=k,
        displacement_at_peak_m=float(c["displacement"][k]),
        bts_initiation_pa=ini["stress"], initiation_step=ini["step"],
        initiation_index=ini["index"], initiation_quantity=ini["quantity"],
        initiation_segments=ini["segments"], scenario=scen["scenario"],
        scenario_f_centre=scen["f_centre"], scenario_f_wall=scen["f_wall"],
        scenario_cracks_used=scen["n_used"],
        n_particles=a.n_particles, n_bonds=a.n_bonds, n_broken_at_peak=int(nb[k]),
        n_damaged_at_peak=int(nd[k]), steps=res.steps, wall_time_s=wall_time,
        stepping_time_s=res.wall_time_s, compile_s=res.compile_s, stopped_by=res.stopped_by,
        dt_s=float(res.scene.params.dt), dt_crit_s=res.scene.dt_crit,
        damping=float(res.scene.params.damping), wall_velocity_m_s=loading.velocity,
        ramp_steps=loading.ramp_steps, stop_fraction=loading.stop_fraction,
        record_every=loading.record_every, seating_stress_pa=loading.seating_stress,
        **knob_attrs(loading),
        seating_steps=seating_steps,
        normal_strength=repr(dataclasses.asdict(strengths[0])),
        shear_strength=repr(dataclasses.asdict(strengths[1])), jaxdem_version=__version__,
        **provenance_attrs(material, a))
    return xr.Dataset(data, coords={"axis": list(axes)}, attrs=attrs)
