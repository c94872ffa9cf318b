"""Batched sweep of Appendix A's notched beam over notch depth and width, β, normal bond
strength σ̄_c, strength ratio τ̄_c/σ̄_c and seed, as one xarray Dataset with each member's
AE catalog and FPZ read-outs.

A member is (a, w, β, σ̄_c, τ̄_c/σ̄_c, seed). Members of one notch (a, w) and one softening
branch (finite β, or β = ∞ whose programs skip softening at trace time) form a bucket: one
:class:`~jaxdem.labtests.notched_beam.NotchedBeam` (its crack depth), one compiled program.
Their beams (one per seed: the beam of ``--assembly`` for every seed, or one genesis per
seed, :func:`jaxdem.specimens.beams.cached_beam`; refined with the seed's split directions,
then cut by the notch, :func:`jaxdem.labtests.notched_beam.prepare`) are padded to the
bucket's largest particle and bond counts (:func:`jaxdem.specimens.disks.pad`); β, the bond
strength draws (σ̄_c and τ̄_c with the layout's coefficient of variation, the seed), the
packing, the time step (each member's own, that of its beam alone) and the CMOD groups are
traced. The batches
run with a chunk hook per member (:func:`jaxdem.labtests.watched_batch.run_watched`: the AE
onsets of :class:`~jaxdem.labtests.notched_beam.AEWatch`), sharded over the local devices.
Every finished member is written at once (atomically) to ``OUT.parts/`` with its settings; a
sweep started again skips the members found there, refuses parts of other settings and
reruns unreadable ones; Ctrl-C or SIGTERM stop it with
:class:`jaxdem.studies.maps.SweepInterrupted` (the bending sweep's machinery,
:mod:`jaxdem.studies.bending_sweep`).

Besides the notched beam's read-outs at the peak and at the end, each member has the FPZ at
the loading stages of Table A.3's layout (:data:`STAGES`), read from its AE catalog at the
end: the events dated at or before the stage's record (to the AE watch's chunk), at their
positions at the end.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Iterable

import numpy as np

from jaxdem.common.compiled import release_compiled_programs
from jaxdem.common.netcdf import write_netcdf
from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import union_spec
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.notched_beam import (
    AEWatch,
    NotchedBeamGeometry,
    beam_test,
    default_laws,
    default_loading,
    fpz_readouts,
    prepare,
    prepared_attrs,
    with_ae,
)
from jaxdem.labtests.result import result_dataset
from jaxdem.labtests.runner import stage_scene
from jaxdem.labtests.setup import Setup
from jaxdem.labtests.watched_batch import run_watched
from jaxdem.physics.materials import Strength
from jaxdem.specimens.assembly import Assembly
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

SETTINGS_ATTR = "sweep_settings"
# Table A.3's layout: stage name -> (branch, fraction of the peak load); 'crack' the first
# broken bond, 'peak' the peak record
STAGES = {"A": ("pre", 0.5), "B": ("pre", 0.7), "C": ("pre", 0.8), "D": ("pre", 0.9),
          "E": ("crack", math.nan), "F": ("peak", 1.0), "G": ("post", 0.9),
          "H": ("post", 0.8)}


@dataclasses.dataclass(frozen=True)
class NotchedMember:
    """One run of a notched-beam sweep: ``notch_depth`` a [m], ``notch_width`` w [m] (0: the
    crossing bonds removed), ``beta``, ``normal_strength`` σ̄_c [Pa], ``strength_ratio``
    τ̄_c/σ̄_c and ``seed`` (bond strengths, split directions; the packing with the genesis)."""

    notch_depth: float
    notch_width: float
    beta: float
    normal_strength: float
    strength_ratio: float
    seed: int

    @property
    def key(self) -> str:
        b = "inf" if math.isinf(self.beta) else f"{self.beta:g}"
        return (f"a{round(self.notch_depth * 1e3, 4):g}mm_w{round(self.notch_width * 1e3, 4):g}"
                f"mm_beta{b}_sn{round(self.normal_strength / 1e6, 4):g}MPa_ratio"
                f"{self.strength_ratio:g}_seed{self.seed}")


@dataclasses.dataclass(frozen=True)
class Layout:
    """The knobs every member shares: ``span`` S and ``nose_radius`` [m] (None: 146.8/160 L,
    H/6 of the beam), ``refine_level`` l and ``phi`` φ of Eqs. 42–43 (2D), ``strength_cv``
    the bond strengths' std/mean (None: Table A.7's 1 % in 2D, Table A.1's 10 % in 3D)."""

    span: float | None = None
    nose_radius: float | None = None
    refine_level: int = 0
    phi: float = 1.0
    strength_cv: float | None = None

    def __post_init__(self) -> None:
        for name in ("span", "nose_radius"):
            v = getattr(self, name)
            if v is not None:
                check_range(f"{name} [m]", v, 0.0, 100.0, low_open=True)
        check_range("refine_level", self.refine_level, 0, 4)
        check_range("phi", self.phi, 0.0, 1.0)
        if self.strength_cv is not None:
            check_range("strength_cv", self.strength_cv, 0.0, 1.0)


@dataclasses.dataclass(frozen=True)
class Beams:
    """Where the members' beams come from: ``assembly`` (one beam, every seed) or the
    genesis' beams of ``length`` × ``depth`` [m] (× ``thickness`` in 3D) kept in
    ``assembly_dir``, one per seed."""

    assembly: Assembly | None = None
    assembly_dir: str | None = None
    length: float | None = None
    depth: float | None = None
    thickness: float | None = None

    def beam(self, seed: int, progress: bool = False) -> Assembly:
        """The beam of ``seed`` as given (uncut, unrefined)."""
        if self.assembly is not None:
            return self.assembly
        from jaxdem.specimens.beams import cached_beam

        return cached_beam(self.assembly_dir, self.length, self.depth, seed,
                           progress=progress, thickness=self.thickness)

    def describe(self) -> dict:
        """The source as JSON-able settings."""
        if self.assembly is not None:
            info = self.assembly.info
            return {"beam": str(info.get("file") or info.get("procedure", "an assembly")),
                    "beam_particles": int(self.assembly.n_particles)}
        return {"beam": "genesis", "beam_length_m": self.length, "beam_depth_m": self.depth,
                "beam_thickness_m": self.thickness}


def plan(notch_depths: Iterable[float], notch_widths: Iterable[float],
         betas: Iterable[float], normal_strengths: Iterable[float],
         strength_ratios: Iterable[float], seeds: Iterable[int]) -> list[NotchedMember]:
    """The members of a sweep, every value checked before any compute.

    Args:
        notch_depths: a [m], each in (0, 10].
        notch_widths: w [m], each in [0, 10].
        betas: β (> 0; ``inf`` brittle).
        normal_strengths: σ̄_c [Pa], each in (0, 1e10].
        strength_ratios: τ̄_c/σ̄_c, each in (0, 1e4].
        seeds: seeds.

    Returns:
        The members, notch by notch, β by β, σ̄_c by σ̄_c, ratio by ratio, seed by seed.
    """
    lists = [[float(v) for v in x] for x in (notch_depths, notch_widths, betas,
                                              normal_strengths, strength_ratios)]
    seeds = [int(s) for s in seeds]
    depths, widths, betas, sn, ratios = lists
    for v in depths:
        check_range("notch_depth [m]", v, 0.0, 10.0, low_open=True)
    for v in widths:
        check_range("notch_width [m]", v, 0.0, 10.0)
    for v in betas:
        check_range("beta", v, 0.0, math.inf, low_open=True)
    for v in sn:
        check_range("normal_strength [Pa]", v, 0.0, 1e10, low_open=True)
    for v in ratios:
        check_range("strength_ratio", v, 0.0, 1e4, low_open=True)
    for s in seeds:
        check_range("seed", s, 0, 2**31 - 1)
    if not all(lists) or not seeds:
        raise ValueError("a sweep needs at least one notch depth, width, beta, normal "
                         "strength, strength ratio and seed")
    return [NotchedMember(a, w, b, s, r, k) for a in depths for w in widths for b in betas
            for s in sn for r in ratios for k in seeds]


def strengths(m: NotchedMember, cv: float) -> tuple[Strength, Strength]:
    """A member's (normal, shear) bond strength laws: Gaussian σ̄_c and τ̄_c = ratio × σ̄_c,
    each with std ``cv`` × its mean [Pa]."""
    tau = m.strength_ratio * m.normal_strength
    return (Strength.gaussian(m.normal_strength, cv * m.normal_strength),
            Strength.gaussian(tau, cv * tau))


def strength_cv(layout: Layout, dim: int) -> float:
    """The bond strengths' std/mean: the layout's, else 0.01 in 2D (Table A.7), 0.1 in 3D
    (Table A.1)."""
    if layout.strength_cv is not None:
        return layout.strength_cv
    return 0.01 if dim == 2 else 0.1


def sweep_settings(loading: Loading, layout: Layout, beams: Beams, dim: int) -> dict:
    """Every setting that defines a member's run besides its key: dim, every loading knob
    (:func:`jaxdem.studies.maps.settings`), the test ('notched-beam'), the layout and the
    beams' source.

    Returns:
        A JSON-able dict.
    """
    out = settings(dim, loading, "genesis" if beams.assembly is None else "assembly")
    out.update(test="notched-beam", **{f"layout_{k}": v
                                       for k, v in dataclasses.asdict(layout).items()},
               **beams.describe())
    return out


def _bucket(m: NotchedMember) -> tuple:
    return (m.notch_depth, m.notch_width, not math.isinf(m.beta))


def stage_records(load: np.ndarray, n_broken: np.ndarray) -> dict[str, int]:
    """The record of each of :data:`STAGES` (−1: not reached): 'pre' the first record at or
    after which the load reaches the fraction of its peak on the way up, 'crack' the first
    with a broken bond (at or before the peak), 'peak' the peak, 'post' the first after the
    peak below the fraction."""
    out = {}
    if not len(load):
        return {s: -1 for s in STAGES}
    k = int(np.argmax(load))
    peak = float(load[k])
    for name, (branch, f) in STAGES.items():
        if branch == "pre":
            hit = np.flatnonzero(load[: k + 1] >= f * peak)
        elif branch == "crack":
            hit = np.flatnonzero(n_broken[: k + 1] > 0)
        elif branch == "peak":
            hit = np.array([k])
        else:
            hit = k + 1 + np.flatnonzero(load[k + 1:] < f * peak)
        out[name] = int(hit[0]) if hit.size else -1
    return out


def stage_variables(ds, geo: NotchedBeamGeometry) -> dict[str, tuple]:
    """The FPZ at :data:`STAGES` of one member's result ``ds`` (its AE catalog at the end):
    variables over ``stage``: ``stage_step``, ``stage_load``, ``stage_cmod`` [m],
    ``stage_n_events``, ``stage_crack_tip`` [m], ``stage_fpz_length``,
    ``stage_fpz_width``, ``stage_fpz_length_ahead`` [m], and of the zone grown from the notch
    tip (:func:`jaxdem.labtests.notched_beam.notch_zone`) ``stage_zone_n_events``,
    ``stage_zone_length`` and ``stage_zone_width`` [m]."""
    rec = stage_records(np.asarray(ds["load"].values, float),
                        np.asarray(ds["n_broken"].values))
    cat = {"position": np.asarray(ds["ae_position"].values, float).reshape(-1, geo.dim),
           "energy": np.asarray(ds["ae_energy"].values, float)}
    ev_step = np.asarray(ds["ae_step"].values)
    brk = np.asarray(ds["ae_break_step"].values)
    steps = np.asarray(ds["step"].values)
    cols = {k: [] for k in ("step", "load", "cmod", "n_events", "crack_tip", "fpz_length",
                            "fpz_width", "fpz_length_ahead", "zone_n_events", "zone_length",
                            "zone_width")}
    for name in STAGES:
        k = rec[name]
        if k < 0:
            for c in cols:
                cols[c].append(-1 if c == "step" else math.nan)
            continue
        s = int(steps[k])
        keep = (ev_step >= 0) & (ev_step <= s)
        sub = {"position": cat["position"][keep], "energy": cat["energy"][keep],
               "break_step": np.where(brk[keep] <= s, brk[keep], -1)}
        r = fpz_readouts(sub, geo, "")
        cols["step"].append(s)
        cols["load"].append(float(ds["load"].values[k]))
        cols["cmod"].append(float(ds["cmod"].values[k]))
        cols["n_events"].append(r["n_events"])
        cols["crack_tip"].append(r["crack_tip_m"])
        cols["fpz_length"].append(r["fpz_length_m"])
        cols["fpz_width"].append(r["fpz_width_m"])
        cols["fpz_length_ahead"].append(r["fpz_length_ahead_m"])
        cols["zone_n_events"].append(r["zone_n_events"])
        cols["zone_length"].append(r["zone_length_m"])
        cols["zone_width"].append(r["zone_width_m"])
    unit = "N/m" if geo.dim == 2 else "N"
    meta = {"step": ("1", "step of the stage's record (-1 not reached)"),
            "load": (unit, "load P at the stage"), "cmod": ("m", "CMOD at the stage"),
            "n_events": ("1", "AE events dated at or before the stage"),
            "crack_tip": ("m", "furthest broken bond from the crack mouth"),
            "fpz_length": ("m", "FPZ length of the events (Section A.4.2's rule)"),
            "fpz_width": ("m", "FPZ width of the events (buckets along the crack)"),
            "fpz_length_ahead": ("m", "FPZ length ahead of the crack tip"),
            "zone_n_events": ("1", "events of the zone grown from the notch tip"),
            "zone_length": ("m", "FPZ length of the zone grown from the notch tip"),
            "zone_width": ("m", "FPZ width of the zone grown from the notch tip")}
    return {f"stage_{c}": ("stage", np.asarray(v, np.int64 if c == "step" else float),
                           {"units": meta[c][0], "long_name": meta[c][1]})
            for c, v in cols.items()}


def run_members(members: list[NotchedMember], beams: Beams, loading: Loading,
                layout: Layout, batch_size: int, progress: bool = False, devices: int = 1,
                on_done=None, bucket_seeds: dict | None = None) -> list:
    """Run members bucket by bucket as padded batches of at most ``batch_size``.

    Padding and neighbor setting (the union) are those of every seed of the bucket in
    ``bucket_seeds`` (default the members' own), so that a resumed sweep runs its members as
    the first run would have; each member runs at its own beam's time step, the one it takes
    alone (the batch's ghosts left out).

    Args:
        members: the members to run.
        beams: the beams' source.
        loading: the loading (:func:`jaxdem.labtests.notched_beam.default_loading`).
        layout: the shared knobs.
        batch_size: members per batched call.
        progress: show the genesis' progress.
        devices: shard each batch over this many local devices.
        on_done: ``on_done(member, dataset)`` as each member finishes.
        bucket_seeds: {bucket: seeds} of the whole sweep.

    Returns:
        The members' result Datasets (:func:`jaxdem.labtests.notched_beam.notched_beam`'s,
        with the stage variables of :func:`stage_variables`), in order, each with its
        settings as the JSON attribute ``sweep_settings``.
    """
    out: dict[NotchedMember, object] = {}
    buckets: dict[tuple, list[NotchedMember]] = {}
    for m in members:
        buckets.setdefault(_bucket(m), []).append(m)
    given: dict[int, Assembly] = {}
    for (depth, width, finite), group in buckets.items():
        release_compiled_programs()  # the last bucket's programs (other shapes) are not needed
        seeds = set(bucket_seeds.get((depth, width, finite), ())) if bucket_seeds else set()
        cut = {}
        for s in sorted(seeds | {m.seed for m in group}):
            if s not in given:
                given[s] = beams.beam(s, progress)
            cut[s] = prepare(given[s], beam_test(given[s], layout.span, depth,
                                                 layout.nose_radius),
                             layout.refine_level, layout.phi, s, width)
        test = beam_test(given[group[0].seed], layout.span, depth, layout.nose_radius)
        dim = cut[group[0].seed].dim
        stamp = json.dumps(sweep_settings(loading, layout, beams, dim))
        cv = strength_cv(layout, dim)
        mat = default_laws(dim)[0]
        n_max = max(a.n_particles for a in cut.values())
        m_max = max(a.n_bonds for a in cut.values())
        ragged = len({(a.n_particles, a.n_bonds) for a in cut.values()}) > 1
        n_pad = n_max + (2 if ragged else 0)
        padded = {s: pad(a, n_pad, m_max) if ragged else (a, 0, 0) for s, a in cut.items()}
        m0 = group[0]
        probes = [stage_scene(test, Setup(p, beta=m0.beta, material=mat,
                                          strengths=strengths(m0, cv), loading=loading,
                                          ghosts=gh, padded_bonds=ex), "load")[0]
                  for p, gh, ex in padded.values()]
        # each beam's own time step (the batch's ghosts left out: that of the beam alone)
        dts = {s: float(sc.params.dt) for s, sc in zip(padded, probes, strict=True)}
        spec = None if probes[0].config.neighbors is None else union_spec(
            [sc.config.neighbors for sc in probes])
        setups = [Setup(padded[m.seed][0], beta=m.beta, material=mat,
                        strengths=strengths(m, cv), seed=m.seed, loading=loading,
                        dt=dts[m.seed],
                        softening=finite, ghosts=padded[m.seed][1],
                        padded_bonds=padded[m.seed][2]) for m in group]
        t0 = [time.perf_counter()]

        def watch(geo, setup, test=test):
            n = setup.specimen.n_bonds
            return AEWatch(test, geo, np.arange(n) < n - setup.padded_bonds)

        def done(k, res, geo, hook, group=group, setups=setups, n_pad=n_pad, m_max=m_max,
                 stamp=stamp, cut=cut, test=test, t0=t0):
            m, s = group[k], setups[k]
            ds = result_dataset(test, s, res, geo, {}, time.perf_counter() - t0[0],
                                call=f"jaxdem.studies.notched_beam_sweep member {m.key}")
            ds = with_ae(ds, res, geo, hook)
            ds = ds.assign(stage_variables(ds, geo))
            ds = ds.assign_coords(stage=("stage", list(STAGES)))
            ds.attrs.update(prepared_attrs(cut[m.seed], layout.refine_level, layout.phi,
                                           m.notch_width),
                            notch_bonds_removed=int(cut[m.seed].info.get(
                                "notch_bonds_removed", 0)),
                            padded_particles=n_pad, padded_bonds=m_max,
                            batch_members=len(group), normal_strength_pa=m.normal_strength,
                            strength_ratio=m.strength_ratio,
                            **{SETTINGS_ATTR: stamp})
            out[m] = ds
            if on_done is not None:
                on_done(m, ds)

        run_watched(test, setups, watch, devices=devices, neighbors=spec,
                    batch_size=batch_size, on_done=done)
    return [out[m] for m in members]


VARIABLES = ("step", "load", "cmod", "n_broken", "ae_step", "ae_energy", "stage_fpz_width")
ATTRIBUTES = ("peak_fpz_width_m", "peak_fpz_length_m", "cmod_at_peak_m", "stopped_by")


def _member_readable(path: str) -> tuple[bool, object]:
    return _readable(path, VARIABLES, ATTRIBUTES)


def sweep(members: list[NotchedMember], out: str, beams: Beams,
          layout: Layout | None = None, loading: Loading | None = None,
          batch_size: int | None = None, progress: bool = False,
          devices: int | None = None):
    """Run a notched-beam sweep and write it to ``out`` (netCDF); returns its Dataset
    (:func:`combine`).

    Buckets run in the order of their notch depth, each in batches of ``batch_size``
    (default :func:`jaxdem.studies.maps.default_batch_size`) sharded over ``devices`` local
    devices (default all). Resume, refusal of parts of other settings
    (:func:`sweep_settings`), reruns of unreadable parts and interruption are the bending
    sweep's (:func:`jaxdem.studies.bending_sweep.sweep`).

    Args:
        members: :func:`plan`'s members.
        out: the dataset file.
        beams: the beams' source.
        layout: the shared knobs (default :class:`Layout`).
        loading: default :func:`jaxdem.labtests.notched_beam.default_loading`.
        batch_size: members per batched call.
        progress: show the genesis' progress.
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
    loading = default_loading() if loading is None else loading
    dim = beams.assembly.dim if beams.assembly is not None else \
        (2 if beams.thickness is None else 3)
    if layout.refine_level and dim != 2:
        raise ValueError("refine_level: the refined zone is 2D (Section A.4); give 0 in 3D")
    want = json.loads(json.dumps(sweep_settings(loading, layout, beams, dim)))  # as saved
    parts = out + ".parts"
    return interruptible(lambda: _sweep(members, out, parts, want, beams, layout, loading,
                                        batch_size, progress, devices),
                         members, out, parts)


def _sweep(members, out, parts, want, beams, layout, loading, batch_size, progress, devices):
    import jax

    done = saved_members(members, out, parts, want, readable=_member_readable)
    todo = [m for m in members if m not in done]
    t0 = time.perf_counter()
    seeds: dict[tuple, set] = {}
    for m in members:
        seeds.setdefault(_bucket(m), set()).add(m.seed)
    for key in sorted({_bucket(m) for m in todo}):
        run_members([m for m in todo if _bucket(m) == key], beams, loading, layout,
                    default_batch_size() if batch_size is None else batch_size, progress,
                    jax.local_device_count() if devices is None else devices,
                    on_done=lambda m, ds: write_netcdf(ds, _part(parts, m)),
                    bucket_seeds=seeds)
    ds = combine([_load(_part(parts, m)) for m in members], members)
    ds.attrs.update(wall_time_s=time.perf_counter() - t0, members_run=len(todo),
                    members_resumed=len(done), **{SETTINGS_ATTR: json.dumps(want)})
    write_netcdf(ds, out)
    return ds


# member attribute -> (variable, units, long name); the load's unit is the dimension's
SCALARS = {
    "peak_load": ("peak_load", None, "peak load P on the cylinder"),
    "cmod_at_peak_m": ("cmod_at_peak", "m", "CMOD at the peak"),
    "deflection_at_peak_m": ("deflection_at_peak", "m", "travel of the cylinder at the peak"),
    "n_broken_at_peak": ("n_broken_at_peak", "1", "N_b at the peak record"),
    "n_damaged_at_peak": ("n_damaged_at_peak", "1", "N_d at the peak record"),
    "n_tensile": ("n_tensile", "1", "tensile micro-cracks at the end"),
    "n_shear": ("n_shear", "1", "shear micro-cracks at the end"),
    "peak_catalog_step": ("peak_catalog_step", "1", "step of the AE catalog at the peak"),
    "peak_n_events": ("peak_n_events", "1", "AE events at the peak"),
    "peak_n_broken": ("peak_n_broken", "1", "broken bonds among them"),
    "peak_crack_tip_m": ("peak_crack_tip", "m", "crack tip above the mouth at the peak"),
    "peak_fpz_length_m": ("peak_fpz_length", "m", "FPZ length at the peak (all events)"),
    "peak_fpz_width_m": ("peak_fpz_width", "m", "FPZ width at the peak (all events)"),
    "peak_fpz_length_ahead_m": ("peak_fpz_length_ahead", "m", "FPZ length ahead of the "
                                                               "crack tip at the peak"),
    "peak_fpz_e1_e2_width_m": ("peak_fpz_e1_e2_width", "m", "FPZ width at the peak, events "
                                                             "E1 <= E <= E2"),
    "peak_fpz_e1_e2_length_m": ("peak_fpz_e1_e2_length", "m", "FPZ length at the peak, "
                                                               "events E1 <= E <= E2"),
    "peak_zone_n_events": ("peak_zone_n_events", "1", "events of the zone grown from the "
                                                      "notch tip at the peak"),
    "peak_zone_length_m": ("peak_zone_length", "m", "FPZ length of the notch zone at the peak"),
    "peak_zone_width_m": ("peak_zone_width", "m", "FPZ width of the notch zone at the peak"),
    "peak_zone_crack_tip_m": ("peak_zone_crack_tip", "m", "the notch zone's crack tip above "
                                                          "the mouth at the peak"),
    "end_n_events": ("end_n_events", "1", "AE events at the end"),
    "end_n_broken": ("end_n_broken", "1", "broken bonds at the end"),
    "end_crack_tip_m": ("end_crack_tip", "m", "crack tip above the mouth at the end"),
    "end_fpz_length_m": ("end_fpz_length", "m", "FPZ length at the end"),
    "end_fpz_width_m": ("end_fpz_width", "m", "FPZ width at the end"),
    "ae_low_count": ("ae_low_count", "1", "events E < E1 at the end"),
    "ae_intermediate_count": ("ae_intermediate_count", "1", "events E1 <= E <= E2"),
    "ae_high_count": ("ae_high_count", "1", "events E > E2"),
    "ae_total_count": ("ae_total_count", "1", "events at the end"),
    "ae_low_energy_j": ("ae_low_energy", "J", "energy of the low class"),
    "ae_intermediate_energy_j": ("ae_intermediate_energy", "J", "energy of the "
                                                                "intermediate class"),
    "ae_high_energy_j": ("ae_high_energy", "J", "energy of the high class"),
    "ae_total_energy_j": ("ae_total_energy", "J", "energy of all events at the end"),
    "ae_b_value": ("ae_b_value", "1", "Aki b-value of the events E >= E1"),
    "grain_m": ("grain", "m", "mean particle diameter in the zone (an event's width)"),
    "length_m": ("length", "m", "beam length L"),
    "depth_m": ("measured_depth", "m", "beam depth H"),
    "span_m": ("span", "m", "span S"),
    "n_particles": ("n_particles", "1", "particles of the beam"),
    "n_bonds": ("n_bonds", "1", "bonds of the beam (after the notch)"),
    "notch_bonds_removed": ("notch_bonds_removed", "1", "bonds the notch removed"),
    "n_refined_children": ("n_refined_children", "1", "children of the refined zone"),
    "steps": ("steps", "1", "steps run"),
    "dt_s": ("dt", "s", "the member's own time step"),
    "stepping_time_s": ("stepping_time", "s", "stepping time of the member's batch"),
}
HISTORIES = ("load", "deflection", "cmod", "n_broken", "n_damaged")
CRACKS = ("crack_step", "crack_mode", "crack_position")
EVENTS = {"ae_step": -1, "ae_break_step": -1, "ae_kind": -1, "ae_position": math.nan,
          "ae_damage": math.nan, "ae_energy": math.nan}
STAGE_VARIABLES = ("stage_step", "stage_load", "stage_cmod", "stage_n_events",
                   "stage_crack_tip", "stage_fpz_length", "stage_fpz_width",
                   "stage_fpz_length_ahead", "stage_zone_n_events", "stage_zone_length",
                   "stage_zone_width")
DIMS = ("notch_depth", "notch_width", "beta", "normal_strength", "strength_ratio", "seed")


def _peak_load(attrs: dict) -> float:
    return float(attrs.get("peak_load_n_per_m", attrs.get("peak_load_n", math.nan)))


def combine(datasets: list, members: list[NotchedMember]):
    """One Dataset for the sweep: dimensions :data:`DIMS` (and ``record`` for the
    histories, ``crack`` for the crack catalogs, ``event`` for the AE catalogs at the end,
    padded with NaN / −1, ``stage`` for the FPZ at Table A.3's stages).

    Args:
        datasets: the members' result Datasets.
        members: the members, in the same order.

    Returns:
        The Dataset: the read-outs of :data:`SCALARS` (``peak_load`` N/m in 2D, N in 3D;
        lengths [m], energies [J]), ``stopped_by``, the stage variables, the histories and
        the catalogs.
    """
    import xarray as xr

    axes = [sorted({getattr(m, d) for m in members}) for d in DIMS]
    shape = tuple(len(a) for a in axes)
    ix = {m: tuple(a.index(getattr(m, d)) for a, d in zip(axes, DIMS, strict=True))
          for m in members}
    dim = int(datasets[0].attrs["dim"])
    force = "N/m" if dim == 2 else "N"  # a unit None in SCALARS: a force, per the dim
    data = scalar_records(members, datasets, ix, shape, DIMS,
                          {a: (n, force if u is None else u, lng)
                           for a, (n, u, lng) in SCALARS.items() if a != "peak_load"})
    if "peak_load" in SCALARS:  # the result's attribute is named per dim (_peak_load)
        name, units, long = SCALARS["peak_load"]
        v = np.full(shape, np.nan)
        for m, ds in zip(members, datasets, strict=True):
            v[ix[m]] = _peak_load(ds.attrs)
        data[name] = (DIMS, v, {"units": force if units is None else units, "long_name": long})
    stopped = np.full(shape, "", dtype=object)
    for m, ds in zip(members, datasets, strict=True):
        stopped[ix[m]] = ds.attrs["stopped_by"]
    data["stopped_by"] = (DIMS, stopped, {"long_name": "what ended the member's run"})
    for name in STAGE_VARIABLES:
        ints = name == "stage_step"
        v = np.full(shape + (len(STAGES),), -1 if ints else np.nan,
                    np.int64 if ints else float)
        for m, ds in zip(members, datasets, strict=True):
            v[ix[m]] = ds[name].values
        data[name] = (DIMS + ("stage",), v, dict(datasets[0][name].attrs))
    n_ev = max(max(ds.sizes.get("event", 0) for ds in datasets), 1)
    for name, fill in EVENTS.items():
        tail = (dim,) if name == "ae_position" else ()
        ints = fill == -1
        v = np.full(shape + (n_ev,) + tail, fill, np.int64 if ints else float)
        for m, ds in zip(members, datasets, strict=True):
            if ds.sizes.get("event", 0):
                v[ix[m] + (slice(0, ds.sizes["event"]),)] = ds[name].values
        attrs = dict(datasets[0][name].attrs)
        attrs["padding"] = "-1" if ints else "NaN"
        data[name] = (DIMS + ("event",) + (("axis",) if tail else ()), v, attrs)
    data.update(padded_records(members, datasets, ix, shape, DIMS, HISTORIES, CRACKS,
                               {"crack_position": dim}))
    first = datasets[0].attrs
    attrs = {k: first[k] for k in ("dim", "record_every", "max_steps", "stop_fraction",
                                   "wall_friction", "ramp_steps", "load_velocity_m_s",
                                   "dtype", "refine_level", "refine_phi") if k in first}
    attrs.update(provenance(), n_members=len(members), test="notched-beam",
                 stages=json.dumps(STAGES),
                 stage_note="FPZ at a stage: the AE events at the end dated at or before "
                            "the stage's record, at their positions at the end")
    units = {"notch_depth": ("m", "notch depth a"), "notch_width": ("m", "notch width w"),
             "beta": ("1", "softening coefficient"),
             "normal_strength": ("Pa", "mean normal bond strength"),
             "strength_ratio": ("1", "mean shear / normal bond strength"),
             "seed": ("1", "seed")}
    coords = {d: (d, np.asarray(a), {"units": units[d][0], "long_name": units[d][1]})
              for d, a in zip(DIMS, axes, strict=True)}
    coords.update(stage=("stage", list(STAGES)), axis=list("xyz"[:dim]))
    return xr.Dataset(data, coords=coords, attrs=attrs)
