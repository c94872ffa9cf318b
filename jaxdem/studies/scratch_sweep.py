"""Batched scratch tests (Chapter V), depth × width × sample × seed, as one xarray Dataset:
the Brazilian map's machinery (:mod:`jaxdem.studies.maps`) on the scratch test
(:mod:`jaxdem.labtests.scratch`).

A member is (d, w, material, seed); its material is a sample (:class:`Sample`): a prism
material, 'S1', 'M1' or 'M2', alone or with a middle layer of §5.6 ('S1+soft:20', a 20 mm
'soft' layer centred on the prism's length). What the compiled program holds fixed and what it
traces:
the cutter's walls are the same *walls* at every depth and width (the same count, kinds and
controls, :class:`jaxdem.physics.walls.WallSpec`); the depth and width move and size them
(their normals, half-extents and starting points are traced wall parameters), and a
material's stiffnesses and bond strengths (a layer's too: per-particle stiffness factors and
per-bond strengths) are traced arrays of the scene. So members on one
prism differ only in traced values and share one compiled program: a bucket is one prism
(one packing). With a given prism (``prism``) every member is one bucket and the seeds draw
the bond strengths on it; without one, each seed's prism is made by the genesis
(:func:`jaxdem.specimens.prism.cached_prism`, packing and bond strengths) and each seed is
its own bucket. Prisms of different packings are not padded into one batch: the padding's
ghost particles (:func:`jaxdem.specimens.disks.pad`) sit beyond the far end, where the L
cutter's debris graveyard is.

A bucket runs as batched ``vmap`` calls of at most ``batch_size`` members
(:func:`jaxdem.labtests.runner.run_tests`), sharded over the local devices, with one
neighbor setting (the union); each member runs at its own time step (that of its cut
alone). The L cutter's debris removal edits each member's state between chunks
(:func:`jaxdem.engine.loop.run_batch` applies it member by member and re-stacks the batch
when it moved a particle), so L-cutter members can batch and shard as box-cutter ones do;
by default they run one at a time (:func:`default_size`). Every
finished member is written at once (atomically) to ``OUT.parts/``
with the settings it was run with; a sweep started again skips the members found there
(:func:`jaxdem.studies.maps.saved_members`), refuses to mix in members of other settings,
reruns unreadable ones, and Ctrl-C or SIGTERM stop it with
:class:`jaxdem.studies.maps.SweepInterrupted` (:func:`jaxdem.studies.maps.interruptible`).

The dataset's read-outs are taken over one averaging window of the cutting distance (§5.3's
10–70 mm by default): the mean forces, E = F_h/(w d) and S = F_v/(w d) (Eqs. 34, 35), the
force signal's scatter, 50-bin histogram and spectral exponent (§5.3.2, §5.7.1,
:mod:`jaxdem.analysis.force_signal`); the E–S diagram of each material (one friction line per
depth over its widths and seeds, their cutting point, :func:`jaxdem.analysis.cutting
.es_diagram`) is in the attributes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Iterable

import numpy as np

from jaxdem.analysis import cutting, force_signal
from jaxdem.common.compiled import release_compiled_programs
from jaxdem.common.netcdf import write_netcdf
from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import union_spec
from jaxdem.labtests.cutter import CUTTERS
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.runner import run_tests, stage_scene
from jaxdem.labtests.scratch import Scratch, default_loading, scratch_material
from jaxdem.labtests.setup import Setup
from jaxdem.specimens.layer import Layer
from jaxdem.specimens.prism import cached_prism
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
from jaxdem.studies.scratch_samples import Sample

#: §5.2: the prism L × W × H [m] of the thesis (W = 25 mm).
PRISM_SIZE = (0.1, 0.025, 0.05)
BINS = 50  # §5.3.2: the force histograms' bins
SETTINGS_ATTR = "sweep_settings"


@dataclasses.dataclass(frozen=True)
class ScratchMember:
    """One cut of a scratch sweep: depth of cut ``depth`` d [m], cutter ``width`` w [m],
    ``material`` (a :class:`Sample`'s name: 'S1', 'M1', 'M2', or one with a layer,
    'S1+soft:20'), ``seed`` (bond strengths; and the packing when the sweep makes its
    prisms)."""

    depth: float
    width: float
    material: str
    seed: int

    @property
    def key(self) -> str:
        mm = lambda v: f"{round(v * 1e3, 4):g}"  # noqa: E731
        return (f"d{mm(self.depth)}mm_w{mm(self.width)}mm_{self.sample.slug}_"
                f"seed{self.seed}")

    @property
    def sample(self) -> Sample:
        """The member's :class:`Sample`."""
        return Sample.parse(self.material)


@dataclasses.dataclass(frozen=True)
class Cut:
    """The knobs of a sweep that are the same for every member: the ``cutter`` ('L' or
    'box'), the cutting ``distance`` [m] each cut runs to (None: 0.8 L, §5.3) and the
    averaging ``window`` (s_lo, s_hi) [m] of the read-outs (§5.3: 10–70 mm)."""

    cutter: str = "L"
    distance: float | None = None
    window: tuple[float, float] = cutting.WINDOW_5_3

    def __post_init__(self) -> None:
        if self.cutter not in CUTTERS:
            raise ValueError(f"cutter must be one of {CUTTERS}, got {self.cutter!r}")
        if self.distance is not None:
            check_range("distance [m]", self.distance, 0.0, 10.0, low_open=True)
        lo, hi = (float(v) for v in self.window)
        check_range("window start [m]", lo, 0.0, 10.0)
        check_range("window end [m]", hi, lo, 10.0, low_open=True)
        object.__setattr__(self, "window", (lo, hi))


def plan(depths: Iterable[float], widths: Iterable[float], materials: Iterable[str],
         seeds: Iterable[int]) -> list[ScratchMember]:
    """The members of a sweep, every value checked before any compute.

    Args:
        depths: depths of cut d [m], each in (0, 10].
        widths: cutter widths w [m], each in (0, 10].
        materials: samples (:meth:`Sample.parse`): 'S1', 'M1', 'M2', each alone or with a
            middle layer, 'S1+soft:20' (t in mm).
        seeds: bond-strength (and packing) seeds.

    Returns:
        The members, depth by depth, width by width, material by material, seed by seed.
    """
    depths = [float(d) for d in depths]
    widths = [float(w) for w in widths]
    materials = [Sample.parse(m).name for m in materials]
    seeds = [int(s) for s in seeds]
    for d in depths:
        check_range("depth [m]", d, 0.0, 10.0, low_open=True)
    for w in widths:
        check_range("width [m]", w, 0.0, 10.0, low_open=True)
    for s in seeds:
        check_range("seed", s, 0, 2**31 - 1)
    for name, vals in (("depth", depths), ("width", widths), ("material", materials),
                       ("seed", seeds)):
        if len(set(vals)) != len(vals):
            raise ValueError(f"plan: each {name} once, got {vals!r}")
    if not (depths and widths and materials and seeds):
        raise ValueError("a sweep needs at least one depth, width, material and seed")
    return [ScratchMember(d, w, m, s) for d in depths for w in widths for m in materials
            for s in seeds]


def member_test(m: ScratchMember, cut: Cut, length: float) -> Scratch:
    """The :class:`~jaxdem.labtests.scratch.Scratch` test of member ``m``.

    Args:
        m: the member (its depth d [m], width w [m] and sample's layer).
        cut: the sweep's cut (cutter, distance [m]).
        length: the prism's length L [m]; a layer is centred on L/2.

    Returns:
        The test.
    """
    smp = m.sample
    if smp.layer is None:
        return Scratch(cut.cutter, m.depth, m.width, distance=cut.distance)
    return Scratch(cut.cutter, m.depth, m.width, distance=cut.distance,
                   layer=Layer.centred(0.5 * length, smp.thickness), layer_material=smp.layer)


def member_setup(m: ScratchMember, prism, loading: Loading, dt: float | None = None
                 ) -> Setup:
    """The :class:`~jaxdem.labtests.setup.Setup` of member ``m`` on ``prism``, as
    :func:`jaxdem.labtests.scratch.scratch` builds it (β = ∞, the named material).

    Args:
        m: the member (its sample's prism material and seed).
        prism: the prism assembly.
        loading: the loading.
        dt: time step [s] (None: the loading's safety × the critical step).

    Returns:
        The set-up.
    """
    mat, strengths = scratch_material(m.sample.material)
    return Setup(prism, beta=math.inf, material=mat, strengths=strengths, seed=m.seed,
                 loading=loading, dt=dt)


def prism_text(prism) -> str:
    """The prism a sweep runs on, for its settings: its box [m] (the genesis box, else its
    particles' bounds), its particle and bond counts and a SHA-1 of its positions, radii and
    bonds (so a part run on another prism of the same size is not mixed in).

    Args:
        prism: the prism assembly.

    Returns:
        One line of text.
    """
    info = prism.info
    keys = ("length_m", "width_m", "height_m")
    box = [float(info[k]) for k in keys] if set(keys) <= set(info) else \
        [float(v) for v in prism.bounds()[1]]
    h = hashlib.sha1()
    for a in (prism.position, prism.radius, prism.bonds):
        h.update(np.ascontiguousarray(a).tobytes())
    return (f"box {[round(v, 9) for v in box]} m, {prism.n_particles} particles, "
            f"{prism.n_bonds} bonds, sha1 {h.hexdigest()[:12]}")


def sweep_settings(loading: Loading, cut: Cut, prism: str) -> dict:
    """Every setting that defines a member's run besides its key: the Brazilian map's
    (:func:`jaxdem.studies.maps.settings`: dim 3, every loading knob), the test ('scratch'),
    the cut's knobs and the prism (``prism``: :func:`prism_text` of a given prism, or the
    genesis box of made ones).

    Args:
        loading: the loading.
        cut: the cut's knobs.
        prism: the prism's description.

    Returns:
        A JSON-able dict.
    """
    out = settings(3, loading, "genesis")
    out.update(test="scratch", cutter=cut.cutter,
               distance_m=None if cut.distance is None else float(cut.distance),
               window_m=[float(cut.window[0]), float(cut.window[1])], prism=str(prism))
    return out


def prism_box(prism) -> tuple[float, float, float]:
    """The prism's box L, W, H [m]: the genesis box it records, else its particles' upper
    bounds (as :meth:`jaxdem.labtests.scratch.Scratch.geometry` reads it).

    Args:
        prism: the prism assembly.

    Returns:
        (L, W, H) [m].
    """
    info = prism.info
    keys = ("length_m", "width_m", "height_m")
    box = [info[k] for k in keys] if set(keys) <= set(info) else prism.bounds()[1]
    return tuple(float(v) for v in box)


def cut_problem(members: list[ScratchMember], cut: Cut, box: tuple[float, float, float]
                ) -> str | None:
    """Why the members' cuts would not fit a prism of ``box`` (L, W, H) [m], or None: a
    depth not below H, a width past W, a distance not below L, a window ending past the
    distance (its mean would be over a shorter stretch than asked), a layer not thinner than
    L.

    Args:
        members: the sweep's members.
        cut: the sweep's cut.
        box: the prism's (L, W, H) [m].

    Returns:
        One line saying what does not fit (lengths in mm), or None.
    """
    length, width, height = box
    distance = 0.8 * length if cut.distance is None else cut.distance
    mm = lambda v: f"{round(v * 1e3, 4):g} mm"  # noqa: E731
    for m in members:
        if not m.depth < height:
            return f"depth {mm(m.depth)} must be below the prism's height {mm(height)}"
        if m.width > width + 1e-12:
            return f"width {mm(m.width)} must be at most the prism's width {mm(width)}"
        t = m.sample.thickness
        if t is not None and not t < length:
            return (f"material {m.material}: the layer's thickness {mm(t)} must be below the "
                    f"prism's length {mm(length)}")
    if not distance < length:
        return f"distance {mm(distance)} must be below the prism's length {mm(length)}"
    if cut.window[1] > distance + 1e-12:
        return (f"the window {mm(cut.window[0])} to {mm(cut.window[1])} must end within "
                f"the cut (distance {mm(distance)})")
    return None


class _PerMember:
    """Scratch tests that differ in depth, width and layer only, as one lab test over the
    set-ups of a bucket (:func:`jaxdem.labtests.runner.run_tests` takes one test for all its
    members).
    A member's set-up picks its own test for whatever is asked with a set-up (check,
    geometry, stages, stage, stop, read-outs); what reads the geometry alone (curves,
    variables, seated) is the same code for every member, the cutter's shape being part of
    the geometry. Set-ups are keyed by identity (:class:`~jaxdem.labtests.setup.Setup` has
    ``eq=False``)."""

    def __init__(self, pairs: list[tuple[Setup, Scratch]]) -> None:
        first = pairs[0][1]
        for _, t in pairs:
            if dataclasses.replace(t, depth=first.depth, width=first.width, layer=first.layer,
                                   layer_material=first.layer_material) != first:
                raise ValueError("a bucket's scratch tests may differ in depth, width and "
                                 "layer only")
        self._of = dict(pairs)
        self._first = first
        self.name = first.name
        self.velocity_attr = first.velocity_attr

    def __repr__(self) -> str:
        return f"{self._first!r} (a sweep's bucket of {len(self._of)} cutters)"

    def _t(self, setup: Setup) -> Scratch:
        try:
            return self._of[setup]
        except KeyError:
            raise KeyError("scratch sweep: a set-up that is not one of the bucket's") from None

    def default_loading(self) -> Loading:
        return self._first.default_loading()

    def check(self, setup: Setup) -> None:
        self._t(setup).check(setup)

    def geometry(self, setup: Setup):
        return self._t(setup).geometry(setup)

    def stages(self, setup: Setup) -> tuple[str, ...]:
        return self._t(setup).stages(setup)

    def stage(self, setup: Setup, geo, name: str, dt: float | None):
        return self._t(setup).stage(setup, geo, name, dt)

    def seated(self, geo, state):
        return self._first.seated(geo, state)

    def stop(self, setup: Setup, geo):
        return self._t(setup).stop(setup, geo)

    def curves(self, rec: dict, geo) -> dict:
        return self._first.curves(rec, geo)

    def variables(self, c: dict, geo) -> dict:
        return self._first.variables(c, geo)

    def readouts(self, c: dict, rec: dict, catalog: dict, geo, setup: Setup) -> dict:
        return self._t(setup).readouts(c, rec, catalog, geo, setup)


def run_members(members: list[ScratchMember], prism, loading: Loading, cut: Cut,
                batch_size: int, progress: bool = False, devices: int = 1, on_done=None
                ) -> list:
    """Run the members of one bucket (one prism) as batches of at most ``batch_size`` (the L
    cutter's debris removal edits each member's state between chunks).

    Args:
        members: the members to run.
        prism: their prism (:func:`jaxdem.specimens.prism.make_prism`).
        loading: the loading (:func:`jaxdem.labtests.scratch.default_loading`).
        cut: the cut's knobs.
        batch_size: members per batched call.
        progress: show the runs' progress.
        devices: shard each batch over this many local devices.
        on_done: ``on_done(member, dataset)`` as each member's batch finishes.

    Returns:
        The members' result Datasets, in order, each with ``material_name`` added (the
        test's read-outs hold ``mean_diameter_m``, the prism's d̄).
    """
    # one probe per cutter geometry and material: its members' own time step (that of the
    # cut alone) and the bucket's neighbor box (the union)
    firsts = {(m.depth, m.width, m.material): m for m in members}
    length = prism_box(prism)[0]
    probes = {k: stage_scene(member_test(m, cut, length), member_setup(m, prism, loading))[0]
              for k, m in firsts.items()}
    spec = None if next(iter(probes.values())).config.neighbors is None else union_spec(
        [sc.config.neighbors for sc in probes.values()])
    setups = [member_setup(m, prism, loading,
                           float(probes[(m.depth, m.width, m.material)].params.dt))
              for m in members]
    test = _PerMember([(s, member_test(m, cut, length))
                       for s, m in zip(setups, members, strict=True)])
    out: dict[ScratchMember, object] = {}

    def done(k: int, ds) -> None:  # the test's read-outs hold mean_diameter_m
        ds.attrs.update(material_name=members[k].material)
        out[members[k]] = ds
        if on_done is not None:
            on_done(members[k], ds)

    run_tests(test, setups, progress=progress, devices=devices, neighbors=spec,
              batch_size=batch_size, on_done=done)
    return [out[m] for m in members]


VARIABLES = ("step", "distance", "force_h", "force_v", "force_c", "n_broken", "crack_step",
             "crack_mode", "crack_position")
ATTRIBUTES = ("depth_m", "cutter_width_m", "material_name", "stopped_by", "steps", "dt_s",
              "mean_diameter_m")


def _member_readable(path: str) -> tuple[bool, object]:
    return _readable(path, VARIABLES, ATTRIBUTES)


def sweep(members: list[ScratchMember], out: str, prism=None,
          assembly_dir: str = "specimens", size: tuple[float, float, float] = PRISM_SIZE,
          cut: Cut | None = None, loading: Loading | None = None,
          batch_size: int | None = None, progress: bool = False,
          devices: int | None = None):
    """Run a scratch sweep and write it to ``out`` (netCDF); returns its Dataset
    (:func:`combine`).

    Buckets (one per prism) run in seed order, each in batches of ``batch_size`` (default
    :func:`default_size`) sharded over
    ``devices`` local devices (default all). Resume, refusal of parts of other settings
    (:func:`sweep_settings`), reruns of unreadable parts and interruption are the Brazilian
    map's (:func:`jaxdem.studies.maps.sweep`).

    Args:
        members: :func:`plan`'s members.
        out: the dataset file.
        prism: one prism for every member (the seeds then draw the bond strengths only);
            None: each seed's prism of ``size`` from ``assembly_dir``, made there when
            missing (:func:`jaxdem.specimens.prism.cached_prism`).
        assembly_dir: folder of made prisms.
        size: (L, W, H) [m] of made prisms (§5.2: 100 × 25 × 50 mm).
        cut: the cut's knobs (default :class:`Cut`).
        loading: default :func:`jaxdem.labtests.scratch.default_loading` (5 m/s).
        batch_size: members per batched call.
        progress: show progress.
        devices: local devices a batch is sharded over.

    Returns:
        The sweep's Dataset.

    Raises:
        ValueError: bad arguments, cuts that do not fit the prism (:func:`cut_problem`), or
            saved members of other settings (before any compute).
        jaxdem.studies.maps.SweepInterrupted: on Ctrl-C or SIGTERM.
    """
    if batch_size is not None:
        check_range("batch_size", batch_size, 1, 100_000)
    if not members:
        raise ValueError("sweep: give at least one member (plan)")
    cut = Cut() if cut is None else cut
    loading = default_loading() if loading is None else loading
    if prism is not None and prism.dim != 3:
        raise ValueError("prism: the scratch test is 3D (a prism: x along the cut, z up)")
    box = prism_box(prism) if prism is not None else tuple(float(v) for v in size)
    why = cut_problem(members, cut, box)
    if why:
        raise ValueError(f"sweep: {why}")
    where = prism_text(prism) if prism is not None else \
        f"genesis box {[round(v, 9) for v in box]} m, one packing per seed"
    want = json.loads(json.dumps(sweep_settings(loading, cut, where)))  # as saved
    parts = out + ".parts"
    return interruptible(lambda: _sweep(members, out, parts, want, prism, assembly_dir, box,
                                        cut, loading, batch_size, progress, devices),
                         members, out, parts)


def default_size(cut: Cut) -> int:
    """Members per batched call when the sweep is not told: 1 for the L cutter (a batched
    pair of L cuts ran slower than the two one at a time, docs/scratch.md), else
    :func:`jaxdem.studies.maps.default_batch_size`.

    Args:
        cut: the sweep's cut.

    Returns:
        The batch size.
    """
    return 1 if cut.cutter == "L" else default_batch_size()


def _sweep(members, out, parts, want, prism, assembly_dir, box, cut, loading, batch_size,
           progress, devices):
    import jax

    def stamped(m, ds) -> None:  # every part records the settings it was run with
        ds.attrs[SETTINGS_ATTR] = json.dumps(want)
        write_netcdf(ds, _part(parts, m))

    done = saved_members(members, out, parts, want, readable=_member_readable)
    todo = [m for m in members if m not in done]
    t0 = time.perf_counter()
    buckets = [None] if prism is not None else sorted({m.seed for m in todo})
    for key in buckets:
        group = [m for m in todo if key is None or m.seed == key]
        if not group:
            continue
        release_compiled_programs()  # the last prism's programs (other shapes) are not needed
        a = prism if prism is not None else cached_prism(assembly_dir, *box, key,
                                                         progress=progress)
        run_members(group, a, loading, cut,
                    default_size(cut) if batch_size is None else batch_size, progress,
                    jax.local_device_count() if devices is None else devices,
                    on_done=stamped)
    ds = combine([_load(_part(parts, m)) for m in members], members, cut)
    ds.attrs.update(wall_time_s=time.perf_counter() - t0, members_run=len(todo),
                    members_resumed=len(done), **{SETTINGS_ATTR: json.dumps(want)})
    write_netcdf(ds, out)
    return ds


# member attribute -> (variable, units, long name)
SCALARS = {
    "peak_force_h_n": ("peak_force_h", "N", "largest F_h of the whole cut"),
    "cut_distance_m": ("cut_distance", "m", "cutting distance s reached"),
    "n_particles": ("n_particles", "1", "particles of the prism"),
    "n_bonds": ("n_bonds", "1", "bonds of the prism"),
    "steps": ("steps", "1", "steps run"),
    "dt_s": ("dt", "s", "the member's own time step"),
    "stepping_time_s": ("stepping_time", "s", "stepping time of the member's batch"),
    "mean_diameter_m": ("mean_diameter", "m", "mean particle diameter d of the prism"),
    "mean_force_h_5_6_n": ("mean_force_h_5_6", "N", "mean F_h over Section 5.6's window "
                                                     "(10-80 mm)"),
    "layer_thickness_m": ("layer_thickness", "m", "thickness t of the sample's middle layer "
                                                   "(NaN: none)"),
    "n_layer_particles": ("n_layer_particles", "1", "particles of the middle layer"),
    "n_layer_bonds": ("n_layer_bonds", "1", "bonds with an end in the middle layer"),
    "valley_dip_n": ("valley_dip", "N", "the valley's dip of the low-passed F_h within "
                                         "10-70 mm (Section 5.7.2; layered samples)"),
    "valley_length_m": ("valley_length", "m", "the valley's length (Section 5.7.2)"),
    "valley_bottom_m": ("valley_bottom", "m", "cutting distance of the valley's lowest point"),
}
# window read-out -> (units, long name)
WINDOWED = {
    "mean_force_h": ("N", "mean horizontal cutter force F_h over the window"),
    "mean_force_v": ("N", "mean vertical cutter force F_v over the window"),
    "mean_force_c": ("N", "mean horizontal force on the rake face F_c over the window"),
    "specific_energy": ("Pa", "specific energy E = F_h/(w d) over the window (Eq. 34)"),
    "drilling_strength": ("Pa", "drilling strength S = F_v/(w d) over the window (Eq. 35)"),
    "force_h_std": ("N", "standard deviation of F_h over the window"),
    "force_h_cv": ("1", "F_h's standard deviation over its mean in the window"),
    "force_h_max": ("N", "largest F_h in the window"),
    "spectral_exponent": ("1", "beta_s of P(k) ~ k^-beta_s of F_h over the window, "
                               "k <= 1/d (Eq. 39); NaN with fewer than 3 bins"),
    "hurst": ("1", "Hurst exponent H = (beta_s - 1)/2 (Section 5.7.1)"),
    "fractal_dimension": ("1", "fractal dimension D_f = (5 - beta_s)/2 (Section 5.7.1)"),
    "spectral_bins": ("1", "spectral bins the exponent was fitted over"),
    "window_records": ("1", "records in the window"),
    "n_broken_end": ("1", "broken bonds N_b at the end of the cut"),
}
HISTORIES = ("distance", "force_h", "force_v", "force_c", "n_broken", "kinetic_energy")
CRACKS = ("crack_step", "crack_mode", "crack_position")


def window_readouts(ds, window: tuple[float, float]) -> dict:
    """One member's read-outs over the averaging window s_lo ≤ s ≤ s_hi: :data:`WINDOWED`
    and the 50-bin histogram of F_h/F̄_h (§5.3.2).

    Args:
        ds: the member's result Dataset (``distance``, ``force_h``, ``force_v``,
            ``force_c`` over ``record``; ``depth_m``, ``cutter_width_m``,
            ``mean_diameter_m``).
        window: (s_lo, s_hi) [m].

    Returns:
        name → value (NaN where the window holds no record, or too few for the spectrum),
        with ``histogram`` and ``histogram_centre`` [BINS].
    """
    s = np.asarray(ds["distance"].values, float)
    fh = np.asarray(ds["force_h"].values, float)
    d, w = float(ds.attrs["depth_m"]), float(ds.attrs["cutter_width_m"])
    m = (s >= window[0]) & (s <= window[1])
    out = {k: math.nan for k in WINDOWED}
    out.update(window_records=int(m.sum()), histogram=np.full(BINS, math.nan),
               histogram_centre=np.full(BINS, math.nan),
               n_broken_end=float(ds["n_broken"].values[-1]) if ds.sizes["record"] else
               math.nan)
    if not m.any():
        return out
    for name in ("force_h", "force_v", "force_c"):
        out["mean_" + name] = cutting.window_mean(s, ds[name].values, window)
    out["specific_energy"] = float(cutting.specific_energy(out["mean_force_h"], w, d))
    out["drilling_strength"] = float(cutting.drilling_strength(out["mean_force_v"], w, d))
    out["force_h_std"] = float(np.std(fh[m]))
    out["force_h_max"] = float(np.max(fh[m]))
    if out["mean_force_h"] > 0:
        out["force_h_cv"] = out["force_h_std"] / out["mean_force_h"]
        out["histogram_centre"], out["histogram"] = force_signal.histogram(fh[m], BINS)
    try:
        sp = force_signal.spectral_exponent(s[m], fh[m],
                                            k_max=1.0 / float(ds.attrs["mean_diameter_m"]))
        out.update(spectral_exponent=sp["beta_s"], hurst=sp["hurst"],
                   fractal_dimension=sp["fractal_dimension"], spectral_bins=sp["n_bins"])
    except ValueError:  # too few records, or too few bins up to 1/d
        pass
    return out


def es_fits(ds) -> dict:
    """The E–S diagram of each material of a sweep Dataset (§5.5.2): one friction line
    E = E_0 + μ′ S per depth over its widths and seeds, their least-squares cutting point
    (:func:`jaxdem.analysis.cutting.es_diagram`), over the members with finite E and S.

    Args:
        ds: a sweep Dataset (:func:`combine`).

    Returns:
        material → ``es_diagram``'s dict (``depths`` [m], ``lines`` [(E_0 [Pa], μ′)],
        ``S_star``, ``E_star`` [Pa], ``zeta``), or {'error': why} where no cutting point can
        be fitted (fewer than two depths with two distinct S; parallel lines).
    """
    out = {}
    for mat in ds.material.values:
        sel = ds.sel(material=mat)
        d = np.broadcast_to(sel.depth.values[:, None, None], sel.specific_energy.shape)
        e = sel.specific_energy.values.ravel()
        s = sel.drilling_strength.values.ravel()
        ok = np.isfinite(e) & np.isfinite(s)
        try:
            out[str(mat)] = cutting.es_diagram(d.ravel()[ok], s[ok], e[ok])
        except ValueError as err:
            out[str(mat)] = {"error": str(err)}
    return out


def combine(datasets: list, members: list[ScratchMember], cut: Cut):
    """One Dataset for the sweep: dimensions ``depth``, ``width``, ``material``, ``seed``
    (and ``record`` for the histories, ``crack`` for the crack catalogs, padded with NaN /
    −1, ``bin`` for the force histograms).

    Args:
        datasets: the members' result Datasets.
        members: the members, in the same order.
        cut: the sweep's cut (its window is the read-outs').

    Returns:
        The Dataset: the window read-outs of :data:`WINDOWED` (``specific_energy`` and
        ``drilling_strength`` [Pa] the E–S diagram draws), ``force_histogram`` and
        ``force_histogram_centre`` over ``bin``, the scalars of :data:`SCALARS`,
        ``stopped_by``, the histories and the crack catalogs; the attributes hold the
        window, the cut, the loading and the E–S fit of each material (:func:`es_fits`:
        ``es_fit_json``, and ``es_cutting_point_s_pa_<sample>``,
        ``es_cutting_point_e_pa_<sample>``, ``es_zeta_<sample>`` where it was fitted, with
        the sample's :attr:`Sample.slug`).
    """
    import xarray as xr

    depths = sorted({m.depth for m in members})
    widths = sorted({m.width for m in members})
    mats = sorted({m.material for m in members}, key=lambda k: Sample.parse(k).order())
    seeds = sorted({m.seed for m in members})
    dims = ("depth", "width", "material", "seed")
    shape = (len(depths), len(widths), len(mats), len(seeds))
    ix = {m: (depths.index(m.depth), widths.index(m.width), mats.index(m.material),
              seeds.index(m.seed)) for m in members}
    data = scalar_records(members, datasets, ix, shape, dims, SCALARS)
    win = {k: np.full(shape, np.nan) for k in WINDOWED}
    hist = np.full(shape + (BINS,), np.nan)
    centre = np.full(shape + (BINS,), np.nan)
    stopped = np.full(shape, "", dtype=object)
    for m, ds in zip(members, datasets, strict=True):
        r = window_readouts(ds, cut.window)
        for k in WINDOWED:
            win[k][ix[m]] = r[k]
        hist[ix[m]] = r["histogram"]
        centre[ix[m]] = r["histogram_centre"]
        stopped[ix[m]] = ds.attrs["stopped_by"]
    for k, (units, long) in WINDOWED.items():
        data[k] = (dims, win[k], {"units": units, "long_name": long})
    data["force_histogram"] = (dims + ("bin",), hist, {
        "units": "1", "long_name": "fraction of the window's F_h samples in each of 50 "
                                   "equal bins of F_h/mean (Section 5.3.2)"})
    data["force_histogram_centre"] = (dims + ("bin",), centre, {
        "units": "1", "long_name": "bin centre of F_h/mean"})
    data["stopped_by"] = (dims, stopped, {"long_name": "what ended the member's run"})
    data.update(padded_records(members, datasets, ix, shape, dims, HISTORIES, CRACKS,
                               {"crack_position": 3}))
    first = datasets[0].attrs
    attrs = {k: first[k] for k in ("dim", "cutter", "cutter_velocity_m_s", "rake_angle_rad",
                                   "cutter_kn_factor", "cutter_friction", "prism_length_m",
                                   "prism_width_m", "prism_height_m", "record_every",
                                   "max_steps", "ramp_steps", "dtype", "safety")
             if k in first}
    attrs.update(provenance(), n_members=len(members), test="scratch",
                 window_start_m=cut.window[0], window_end_m=cut.window[1],
                 distance_m=float(0.8 * first["prism_length_m"] if cut.distance is None
                                  else cut.distance))
    coords = {"depth": ("depth", np.array(depths), {"units": "m", "long_name": "depth of "
                                                                              "cut d"}),
              "width": ("width", np.array(widths), {"units": "m", "long_name": "cutter "
                                                                              "width w"}),
              "material": ("material", np.array(mats, dtype=object)),
              "seed": ("seed", np.array(seeds)),
              "axis": ["x", "y", "z"]}
    out = xr.Dataset(data, coords=coords, attrs=attrs)
    fits = es_fits(out)
    out.attrs["es_fit_json"] = json.dumps(fits)
    for mat, f in fits.items():
        if "error" not in f:
            slug = Sample.parse(mat).slug
            out.attrs.update({f"es_cutting_point_s_pa_{slug}": f["S_star"],
                              f"es_cutting_point_e_pa_{slug}": f["E_star"],
                              f"es_zeta_{slug}": f["zeta"]})
    return out
