"""Batched size series of the bending tests (Chapter IV), kind × D × β × seed, as one xarray
Dataset: the Brazilian map's machinery (:mod:`jaxdem.studies.maps`) on the bending tests.

A member is (kind, D, β, seed). Members of one kind and depth, and one material (Table 4.1
for β = ∞, Table 2.1 for a finite β: :func:`jaxdem.labtests.bending.chapter4_material`),
form a bucket: their beams (one genesis per seed, :func:`jaxdem.specimens.beams.cached_beam`,
L from :func:`jaxdem.labtests.bending.default_length`) are padded to the bucket's largest
particle and bond counts (:func:`jaxdem.specimens.disks.pad`) and run as batched ``vmap``
calls (:func:`jaxdem.labtests.runner.run_tests`) sharded over the local devices; members
differing in β, seed, packing and bond strengths share one compiled program. Every finished
member is written at once (atomically) to ``OUT.parts/`` with the settings it was run with;
a sweep started again skips the members found there (:func:`jaxdem.studies.maps
.saved_members`), refuses to mix in members of other settings, reruns unreadable ones, and
Ctrl-C or SIGTERM stop it with :class:`jaxdem.studies.maps.SweepInterrupted`
(:func:`jaxdem.studies.maps.interruptible`). Members run in this process (the Brazilian
map's Dask path is not offered here).

The geometry scales with D as the thesis' series do: 3PB S = 2λD (λ = S/(2D), Section 4.4),
intact 4PB D/S = 1 with a fixed inner stripe width w (Section 4.5.2), notched 4PB
S = 0.375 D and a = D/6 (:mod:`jaxdem.labtests.bending`'s choices where the thesis is
silent).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Iterable

import numpy as np

from jaxdem.analysis.crack_orientation import BINS, orientation_histogram
from jaxdem.common.compiled import release_compiled_programs
from jaxdem.common.netcdf import write_netcdf
from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import union_spec
from jaxdem.labtests.bending import (
    KINDS,
    NOTCH_FRACTION,
    SPAN_4PB,
    SPAN_4PB_NOTCHED,
    WIDTH_4PB,
    Bending,
    chapter4_material,
    chapter4_strengths,
    cut_notches,
    default_length,
    default_width,
    layout_problem,
    shared_default_loading,
    wall_layout,
)
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.runner import run_tests, stage_scene
from jaxdem.labtests.setup import Setup
from jaxdem.specimens.beams import cached_beam
from jaxdem.specimens.disks import pad
from jaxdem.studies.maps import (
    _load,
    _part,
    _readable,
    default_batch_size,
    interruptible,
    padded_records,
    saved_members,
    scalar_records,
    settings,
)

MADE_MEAN_DIAMETER = 2.46e-3  # [m] the genesis' default radii 0.8-1.66 mm, for a made length


@dataclasses.dataclass(frozen=True)
class BendingMember:
    """One run of a bending sweep: ``kind``, ``depth`` D [m], ``beta``, ``seed`` (packing and
    bond strengths)."""

    kind: str
    depth: float
    beta: float
    seed: int

    @property
    def key(self) -> str:
        b = "inf" if math.isinf(self.beta) else f"{self.beta:g}"
        return f"{self.kind}_D{round(self.depth * 1e3, 3):g}mm_beta{b}_seed{self.seed}"


@dataclasses.dataclass(frozen=True)
class Layout:
    """The geometry knobs of a sweep, the same at every size: ``lam`` λ = S/(2D) of
    three-point bending, ``load_width`` w [m] of the 4PB kinds' inner stripes (None: intact
    4PB 20 mm, notched D/10 and two mean diameters), ``outer_supports`` of the 4PB kinds and
    ``outer_overhang`` o [m] of beam beyond each (None: one mean diameter)."""

    lam: float = 0.8
    load_width: float | None = None
    outer_supports: bool = True
    outer_overhang: float | None = None

    def __post_init__(self) -> None:
        check_range("lambda", self.lam, 0.0, 100.0, low_open=True)
        if self.load_width is not None:
            check_range("load_width [m]", self.load_width, 0.0, 100.0, low_open=True)
        if self.outer_overhang is not None:
            check_range("outer_overhang [m]", self.outer_overhang, 0.0, 100.0, low_open=True)
            if not self.outer_supports:
                raise ValueError("outer_overhang applies only with the outer supports")


def plan(kinds: Iterable[str], depths: Iterable[float], betas: Iterable[float],
         seeds: Iterable[int]) -> list[BendingMember]:
    """The members of a sweep, every value checked before any compute.

    Args:
        kinds: among '3pb-rebar', '4pb-notched', '4pb'.
        depths: D [m], each in [0.01, 10].
        betas: β (> 0; ``inf`` brittle).
        seeds: packing and bond-strength seeds.

    Returns:
        The members, kind by kind, D by D, β by β, seed by seed.
    """
    kinds = [str(k) for k in kinds]
    depths = [float(d) for d in depths]
    betas = [float(b) for b in betas]
    seeds = [int(s) for s in seeds]
    for k in kinds:
        if k not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {k!r}")
    for d in depths:
        check_range("depth [m]", d, 0.01, 10.0)
    for b in betas:
        check_range("beta", b, 0.0, math.inf, low_open=True)
    for s in seeds:
        check_range("seed", s, 0, 2**31 - 1)
    if not (kinds and depths and betas and seeds):
        raise ValueError("a sweep needs at least one kind, one depth, one beta and one seed")
    return [BendingMember(k, d, b, s) for k in kinds for d in depths for b in betas
            for s in seeds]


def bucket_test(kind: str, depth: float, layout: Layout) -> Bending:
    """The :class:`~jaxdem.labtests.bending.Bending` test of one (kind, D) bucket: 3PB
    λ = ``layout.lam``; 4PB kinds their inner stripe width and outer supports; notched 4PB
    a = D/6 of the nominal depth (the beams of a bucket share one test)."""
    if kind == "3pb-rebar":
        return Bending(kind, lam=layout.lam)
    notch = NOTCH_FRACTION * depth if kind == "4pb-notched" else None
    return Bending(kind, load_width=layout.load_width, notch_depth=notch,
                   outer_supports=layout.outer_supports,
                   outer_overhang=layout.outer_overhang if kind.startswith("4pb") else None)


def made_sizes(kind: str, depth: float, layout: Layout,
               mean_diameter: float = MADE_MEAN_DIAMETER) -> tuple[float, float, float]:
    """The span S, load stripe width w and support width w_s [m] of a member's test at D,
    as :class:`~jaxdem.labtests.bending.Bending` sets them when none is given but the
    layout's (3PB S = 2λD; intact 4PB S = D and w = 20 mm; notched S = 0.375 D; narrow
    stripes D/10, at least two mean diameters, :func:`jaxdem.labtests.bending
    .default_width`).

    Args:
        kind: the test kind.
        depth: D [m].
        layout: the sweep's geometry knobs.
        mean_diameter: d̄ [m] the narrow stripes are floored at (the genesis' default).

    Returns:
        (S, w, w_s) [m].
    """
    if kind == "3pb-rebar":
        span = 2.0 * layout.lam * depth
    else:
        span = (SPAN_4PB if kind == "4pb" else SPAN_4PB_NOTCHED) * depth
    narrow = default_width(depth, mean_diameter)
    w = layout.load_width if layout.load_width is not None and kind != "3pb-rebar" else \
        (WIDTH_4PB if kind == "4pb" else narrow)
    return span, w, narrow


def beam_length(kind: str, depth: float, layout: Layout,
                mean_diameter: float = MADE_MEAN_DIAMETER) -> float:
    """The length L [m] of the beam made for a member: :func:`jaxdem.labtests.bending
    .default_length` of :func:`made_sizes` at D."""
    span, w, ws = made_sizes(kind, depth, layout, mean_diameter)
    return default_length(kind, depth, span, w, ws, mean_diameter, layout.outer_overhang)


def layout_problem_at(kind: str, depth: float, layout: Layout,
                      mean_diameter: float = MADE_MEAN_DIAMETER) -> str | None:
    """Why the stripes of a member's test would not fit its made beam
    (:func:`jaxdem.labtests.bending.layout_problem`), or None."""
    walls, length = member_walls(kind, depth, layout, mean_diameter)
    return layout_problem(walls, 0.0, length)


def member_walls(kind: str, depth: float, layout: Layout,
                 mean_diameter: float = MADE_MEAN_DIAMETER
                 ) -> tuple[list[tuple[float, float, float]], float]:
    """The stripes of a member's test on its made beam (x from 0 to L) and L [m]
    (:func:`jaxdem.labtests.bending.wall_layout`)."""
    span, w, ws = made_sizes(kind, depth, layout, mean_diameter)
    length = default_length(kind, depth, span, w, ws, mean_diameter, layout.outer_overhang)
    return wall_layout(kind, 0.5 * length, length, span, w, ws, mean_diameter,
                       layout.outer_supports, layout.outer_overhang), length


def sweep_settings(loading: Loading, layout: Layout) -> dict:
    """Every setting that defines a member's run besides its key: the Brazilian map's
    (:func:`jaxdem.studies.maps.settings`: dim 2, the genesis, every loading knob), the test
    ('bending') and the layout's knobs.

    Returns:
        A JSON-able dict.
    """
    out = settings(2, loading, "genesis")
    out.update(test="bending", lam=float(layout.lam),
               load_width_m=None if layout.load_width is None else float(layout.load_width),
               outer_supports=bool(layout.outer_supports))
    if layout.outer_overhang is not None:  # absent at the default: older parts still resume
        out.update(outer_overhang_m=float(layout.outer_overhang))
    return out


SETTINGS_ATTR = "sweep_settings"


def run_members(members: list[BendingMember], assembly_dir: str, loading: Loading,
                layout: Layout, batch_size: int, progress: bool = False, devices: int = 1,
                on_done=None, bucket_seeds: dict | None = None) -> list:
    """Run members bucket by bucket as padded batches of at most ``batch_size``.

    Padding and neighbor setting (the union) are those of every seed of the bucket in
    ``bucket_seeds`` (default the members' own); each member runs at its own beam's time
    step, the one it takes alone (the batch's ghosts left out), in the bucket's one
    compiled program.

    Args:
        members: the members to run.
        assembly_dir: folder of made beams (made there when missing).
        loading: the loading (:func:`jaxdem.labtests.bending.default_loading`).
        layout: the geometry knobs.
        batch_size: members per batched call.
        progress: show the genesis' and the runs' progress.
        devices: shard each batch over this many local devices.
        on_done: ``on_done(member, dataset)`` as each batch finishes.
        bucket_seeds: {(kind, D, finite β): seeds} of the whole sweep.

    Returns:
        The members' result Datasets, in order, each with its settings as the JSON attribute
        ``sweep_settings``.
    """
    stamp = json.dumps(sweep_settings(loading, layout))
    out: dict[BendingMember, object] = {}
    buckets: dict[tuple, list[BendingMember]] = {}
    for m in members:
        buckets.setdefault(_bucket(m), []).append(m)
    for (kind, depth, finite), group in buckets.items():
        release_compiled_programs()  # the last bucket's programs (other shapes) are not needed
        test = bucket_test(kind, depth, layout)
        length = beam_length(kind, depth, layout)
        seeds = set(bucket_seeds.get((kind, depth, finite), ())) if bucket_seeds else set()
        beams = {}
        for s in sorted(seeds | {m.seed for m in group}):
            a = cached_beam(assembly_dir, length, depth, s, progress=progress)
            beams[s] = cut_notches(a, test.notch_depth) if kind == "4pb-notched" else a
        n_max = max(a.n_particles for a in beams.values())
        m_max = max(a.n_bonds for a in beams.values())
        ragged = len({(a.n_particles, a.n_bonds) for a in beams.values()}) > 1
        n_pad = n_max + (2 if ragged else 0)
        padded = {s: pad(a, n_pad, m_max) if ragged else (a, 0, 0) for s, a in beams.items()}
        beta0 = group[0].beta
        material = chapter4_material(beta0)
        probes = {s: stage_scene(test, Setup(p, beta=beta0, material=material,
                                             strengths=chapter4_strengths(beta0),
                                             loading=loading, ghosts=gh, padded_bonds=ex),
                                 "load")[0] for s, (p, gh, ex) in padded.items()}
        # each beam's own time step (the ghosts left out: that of the beam alone)
        dts = {s: float(sc.params.dt) for s, sc in probes.items()}
        first = next(iter(probes.values()))
        spec = None if first.config.neighbors is None else union_spec(
            [sc.config.neighbors for sc in probes.values()])
        setups = [Setup(padded[m.seed][0], beta=m.beta, material=chapter4_material(m.beta),
                        strengths=chapter4_strengths(m.beta), seed=m.seed, loading=loading,
                        dt=dts[m.seed], softening=finite, ghosts=padded[m.seed][1],
                        padded_bonds=padded[m.seed][2]) for m in group]

        def done(k: int, ds, group=group, n_pad=n_pad, m_max=m_max) -> None:
            ds.attrs.update(padded_particles=n_pad, padded_bonds=m_max)
            ds.attrs[SETTINGS_ATTR] = stamp
            out[group[k]] = ds
            if on_done is not None:
                on_done(group[k], ds)

        run_tests(test, setups, progress=progress, devices=devices, neighbors=spec,
                  batch_size=batch_size, on_done=done)
    return [out[m] for m in members]


def _bucket(m: BendingMember) -> tuple:
    return (m.kind, m.depth, not math.isinf(m.beta))


VARIABLES = ("step", "load", "deflection", "nominal_stress", "n_broken", "crack_step",
             "crack_mode", "crack_normal", "crack_position")
ATTRIBUTES = ("kind", "nominal_strength_pa", "peak_load_n_per_m", "stopped_by")


def _member_readable(path: str) -> tuple[bool, object]:
    return _readable(path, VARIABLES, ATTRIBUTES)


def sweep(members: list[BendingMember], out: str, assembly_dir: str,
          layout: Layout | None = None, loading: Loading | None = None,
          batch_size: int | None = None, progress: bool = False,
          devices: int | None = None):
    """Run a bending sweep and write it to ``out`` (netCDF); returns its Dataset
    (:func:`combine`).

    Buckets run smallest depth first, each in batches of ``batch_size`` (default
    :func:`jaxdem.studies.maps.default_batch_size`) sharded over ``devices`` local devices
    (default all). Resume, refusal of parts of other settings (:func:`sweep_settings`),
    reruns of unreadable parts and interruption are the Brazilian map's
    (:func:`jaxdem.studies.maps.sweep`).

    Args:
        members: :func:`plan`'s members.
        out: the dataset file.
        assembly_dir: folder of made beams.
        layout: the geometry knobs (default :class:`Layout`).
        loading: default :func:`jaxdem.labtests.bending.shared_default_loading` of the
            members' kinds (refused for kinds whose defaults differ).
        batch_size: members per batched call.
        progress: show progress.
        devices: local devices a batch is sharded over.

    Returns:
        The sweep's Dataset.

    Raises:
        ValueError: bad arguments, or saved members of other settings (before any compute).
        jaxdem.studies.maps.SweepInterrupted: on Ctrl-C or SIGTERM.
    """
    if batch_size is not None:
        check_range("batch_size", batch_size, 1, 100_000)
    if not members:
        raise ValueError("sweep: give at least one member (plan)")
    layout = Layout() if layout is None else layout
    if loading is None:
        try:
            loading = shared_default_loading(sorted({m.kind for m in members}))
        except ValueError as e:
            raise ValueError(f"loading: give one: {e}") from None
    want = json.loads(json.dumps(sweep_settings(loading, layout)))  # as saved
    parts = out + ".parts"
    return interruptible(lambda: _sweep(members, out, parts, want, assembly_dir, layout,
                                        loading, batch_size, progress, devices),
                         members, out, parts)


def _sweep(members, out, parts, want, assembly_dir, layout, loading, batch_size, progress,
           devices):
    import jax

    done = saved_members(members, out, parts, want, readable=_member_readable)
    todo = [m for m in members if m not in done]
    t0 = time.perf_counter()
    seeds = {}
    for m in members:
        seeds.setdefault(_bucket(m), set()).add(m.seed)
    # smallest depth first: the quick members are kept first should the sweep be stopped
    for key in sorted({_bucket(m) for m in todo}, key=lambda b: (b[1], b[0], b[2])):
        run_members([m for m in todo if _bucket(m) == key], assembly_dir, loading, layout,
                    default_batch_size() if batch_size is None else batch_size, progress,
                    jax.local_device_count() if devices is None else devices,
                    on_done=lambda m, ds: write_netcdf(ds, _part(parts, m)),
                    bucket_seeds=seeds)
    ds = combine([_load(_part(parts, m)) for m in members], members)
    ds.attrs.update(wall_time_s=time.perf_counter() - t0, members_run=len(todo),
                    members_resumed=len(done), layout_lambda=layout.lam,
                    layout_outer_supports=int(layout.outer_supports),
                    **{SETTINGS_ATTR: json.dumps(want)})
    if layout.load_width is not None:
        ds.attrs["layout_load_width_m"] = layout.load_width
    if layout.outer_overhang is not None:
        ds.attrs["layout_outer_overhang_m"] = layout.outer_overhang
    write_netcdf(ds, out)
    return ds


# member attribute -> (variable, units, long name)
SCALARS = {
    "nominal_strength_pa": ("nominal_strength", "Pa", "nominal strength at the peak load: "
                                                      "3PB P_u/(2BD) Eq. 31, 4PB P/(D - 2a) "
                                                      "Eq. 32"),
    "peak_load_n_per_m": ("peak_load", "N/m", "peak load P on the moving stripe"),
    "deflection_at_peak_m": ("deflection_at_peak", "m", "travel of the load stripe at the "
                                                        "peak"),
    "n_broken_at_peak": ("n_broken_at_peak", "1", "N_b at the peak"),
    "n_tensile_at_peak": ("n_tensile_at_peak", "1", "tensile micro-cracks at the peak"),
    "n_shear_at_peak": ("n_shear_at_peak", "1", "shear micro-cracks at the peak"),
    "n_tensile": ("n_tensile", "1", "tensile micro-cracks at the end"),
    "n_shear": ("n_shear", "1", "shear micro-cracks at the end"),
    "load_lost_without_fracture": ("load_lost_without_fracture", "1",
                                   "1: the load fell away with fewer bonds broken than half "
                                   "a crack across the ligament (the beam gave way on its "
                                   "stripes)"),
    "n_particles": ("n_particles", "1", "particles of the beam"),
    "n_bonds": ("n_bonds", "1", "bonds of the beam"),
    "n_unbreakable_bonds": ("n_unbreakable_bonds", "1", "rebar or elastic-zone bonds"),
    "rebar_spans_supports": ("rebar_spans_supports", "1", "3PB: the rebar joins the supports "
                                                          "(1), NaN for 4PB"),
    "length_m": ("length", "m", "beam length L"),
    "depth_m": ("measured_depth", "m", "beam depth of its particles' bounding box"),
    "span_m": ("span", "m", "span S"),
    "load_width_m": ("load_width", "m", "width of the load stripe"),
    "notch_depth_m": ("notch_depth", "m", "notch depth a (0 intact)"),
    "kinetic_energy_fraction_at_peak": ("kinetic_fraction_at_peak", "1", "kinetic energy / "
                                                                         "work at the peak"),
    "steps": ("steps", "1", "steps run"),
    "dt_s": ("dt", "s", "the member's own time step"),
    "stepping_time_s": ("stepping_time", "s", "stepping time of the member's batch"),
}
HISTORIES = ("load", "deflection", "nominal_stress", "n_broken", "time")
CRACKS = ("crack_step", "crack_mode", "crack_position", "crack_normal")


def _histograms(ds) -> dict[str, np.ndarray]:
    """Section 4.6's orientation histograms of one member (20 bins over 0-180°, crack lines):
    tensile and shear at the peak and at the end."""
    normal = np.asarray(ds["crack_normal"].values, float).reshape(-1, 2)
    mode = np.asarray(ds["crack_mode"].values)
    step = np.asarray(ds["crack_step"].values)
    k = int(ds.attrs.get("peak_index", 0))
    peak_step = int(ds["step"].values[k]) if ds.sizes.get("record", 0) else 0
    at_peak = orientation_histogram(normal, mode, select=step <= peak_step)
    at_end = orientation_histogram(normal, mode)
    return {"tensile_at_peak": at_peak["tensile"], "shear_at_peak": at_peak["shear"],
            "tensile": at_end["tensile"], "shear": at_end["shear"],
            "centres": at_end["centres_deg"]}


def combine(datasets: list, members: list[BendingMember]):
    """One Dataset for the sweep: dimensions ``kind``, ``depth``, ``beta``, ``seed`` (and
    ``record`` for the histories, ``crack`` for the crack catalogs, padded with NaN / −1,
    ``angle`` for the orientation histograms).

    Args:
        datasets: the members' result Datasets.
        members: the members, in the same order.

    Returns:
        The Dataset: the read-outs of :data:`SCALARS` (``nominal_strength`` [Pa] the one a
        size-effect figure draws), ``stopped_by``, the orientation histograms at the peak and
        at the end (``orientation_tensile_at_peak``, ``orientation_shear_at_peak``,
        ``orientation_tensile``, ``orientation_shear`` over ``angle`` [deg], the bins'
        centres), the histories and the crack catalogs.
    """
    import xarray as xr

    kinds = [k for k in KINDS if k in {m.kind for m in members}]
    depths = sorted({m.depth for m in members})
    betas = sorted({m.beta for m in members})
    seeds = sorted({m.seed for m in members})
    dims = ("kind", "depth", "beta", "seed")
    shape = (len(kinds), len(depths), len(betas), len(seeds))
    ix = {m: (kinds.index(m.kind), depths.index(m.depth), betas.index(m.beta),
              seeds.index(m.seed)) for m in members}
    data = scalar_records(members, datasets, ix, shape, dims, SCALARS)
    stopped = np.full(shape, "", dtype=object)
    hist = {h: np.zeros(shape + (BINS,), np.int64)
            for h in ("tensile_at_peak", "shear_at_peak", "tensile", "shear")}
    centres = None
    for m, ds in zip(members, datasets, strict=True):
        stopped[ix[m]] = ds.attrs["stopped_by"]
        h = _histograms(ds)
        centres = h.pop("centres")
        for name, v in h.items():
            hist[name][ix[m]] = v
    data["stopped_by"] = (dims, stopped, {"long_name": "what ended the member's run"})
    for name, v in hist.items():
        when = "at the peak" if name.endswith("at_peak") else "at the end"
        mode = "tensile" if name.startswith("tensile") else "shear"
        data["orientation_" + name] = (dims + ("angle",), v, {
            "long_name": f"{mode} micro-cracks {when} by crack-line direction (Section 4.6, "
                         f"20 bins over 0-180 deg)"})
    data.update(padded_records(members, datasets, ix, shape, dims, HISTORIES, CRACKS,
                               {"crack_position": 2, "crack_normal": 2}))
    first = datasets[0].attrs
    attrs = {k: first[k] for k in ("dim", "record_every", "max_steps", "stop_fraction",
                                   "wall_friction", "ramp_steps", "load_velocity_m_s",
                                   "dtype", "safety") if k in first}
    attrs.update(provenance(), n_members=len(members), test="bending",
                 size_effect_strength="nominal_strength")
    coords = {"kind": ("kind", np.array(kinds, dtype=object)),
              "depth": ("depth", np.array(depths), {"units": "m", "long_name": "nominal "
                                                                              "depth D"}),
              "beta": ("beta", np.array(betas), {"long_name": "softening coefficient"}),
              "seed": ("seed", np.array(seeds)),
              "angle": ("angle", np.asarray(centres), {"units": "deg", "long_name": "bin "
                                                                                  "centre"}),
              "axis": ["x", "y"]}
    return xr.Dataset(data, coords=coords, attrs=attrs)
