"""Batched β × D maps of the Brazilian test (Chapter III), as one xarray Dataset.

A map is a set of members (β, D, seed). Members of one diameter form a size bucket: their
disks (one packing per seed, :func:`jaxdem.specimens.disks.cached_disk`) are padded to the
bucket's largest particle and bond counts (:func:`jaxdem.specimens.disks.pad`) and run as batched
``vmap`` calls (:func:`jaxdem.labtests.runner.run_tests`): members differing in β, seed,
packing and bond
strengths share one compiled program, and finished members are dropped from the batch as it
halves. Buckets, not one padded batch for all sizes: a 40 mm disk padded to a 280 mm one
would cost 50× its own work.

On a CPU one XLA process uses about one core, so the members are spread over Dask workers
(a ``LocalCluster`` with one single-threaded worker process per core by default, or an
existing cluster at ``scheduler``); the map is cut into tasks of one bucket's members, a
batch each, which the workers take as they come free. Every finished member is written
at once to ``OUT.parts/`` (atomically), with the settings it was run with; a sweep started
again skips the members found there when their settings are the ones asked for (and refuses
to mix in members of other settings), reruns members whose file is unreadable, and the map is
written (atomically) when all are done. Ctrl-C or SIGTERM stop a sweep with
:class:`SweepInterrupted`, saying how to resume.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import signal
import threading
import time
from collections.abc import Iterable

import numpy as np

from jaxdem.common.compiled import release_compiled_programs
from jaxdem.common.netcdf import write_netcdf
from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range
from jaxdem.engine.loop import union_spec
from jaxdem.labtests.brazilian import Brazilian, default_loading
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.runner import run_tests, stage_scene
from jaxdem.labtests.setup import Setup
from jaxdem.specimens.disks import cached_disk, pad, specimen_file


@dataclasses.dataclass(frozen=True)
class Member:
    """One run of a map: ``beta``, ``diameter`` [m], ``seed`` (packing and bond strengths)."""

    dim: int
    beta: float
    diameter: float
    seed: int

    @property
    def key(self) -> str:
        b = "inf" if math.isinf(self.beta) else f"{self.beta:g}"
        return f"{self.dim}d_beta{b}_D{round(self.diameter * 1e3, 3):g}mm_seed{self.seed}"


def plan(dim: int, betas: Iterable[float], diameters: Iterable[float], seeds: Iterable[int]
         ) -> list[Member]:
    """The members of a map, with every value checked before any compute."""
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim!r}")
    betas = [float(b) for b in betas]
    diameters = [float(d) for d in diameters]
    seeds = [int(s) for s in seeds]
    for b in betas:
        check_range("beta", b, 0.0, math.inf, low_open=True)
    for d in diameters:
        check_range("diameter [m]", d, 0.01, 10.0)
    for s in seeds:
        check_range("seed", s, 0, 2**31 - 1)
    if not (betas and diameters and seeds):
        raise ValueError("a map needs at least one beta, one diameter and one seed")
    return [Member(dim, b, d, s) for d in diameters for b in betas for s in seeds]


def run_members(members: list[Member], assembly_dir: str, loading=None,
                batch_size: int | None = 64,
                progress: bool = False, bucket_seeds: dict | None = None,
                on_done=None, devices: int = 1, packing: str = "genesis") -> list:
    """Run members (on this process) bucket by bucket as padded batches of at most
    ``batch_size``; returns their result Datasets in order.

    Padding and neighbor setting are those of the whole bucket (every seed of the diameter
    in ``bucket_seeds``, default the members' own), so a member's run does not depend on how
    the map was split between workers; each member runs at its own disk's time step, the
    one it takes alone (the batch's ghosts left out), in the bucket's one compiled program.

    Args:
        members: the members to run.
        assembly_dir: folder of made disks (:func:`jaxdem.specimens.disks.cached_disk`).
        loading: default :func:`jaxdem.labtests.brazilian.default_loading`.
        batch_size: members per batched call; None: :func:`default_batch_size` of the
            process running them (a Dask worker picks its own).
        progress: show a progress bar.
        bucket_seeds: every seed of each diameter in the whole map.
        on_done: ``on_done(member, dataset)`` called as each batch finishes.
        devices: shard each batch over this many local devices.
        packing: how missing disks are made.

    Returns:
        The members' Datasets, each with the settings it was run with as the JSON attribute
        ``sweep_settings`` (:func:`settings`).
    """
    test = Brazilian()
    loading = default_loading() if loading is None else loading
    out: dict[Member, object] = {}
    stamps = {dim: json.dumps(settings(dim, loading, packing))
              for dim in {m.dim for m in members}}
    buckets: dict[tuple[int, float], list[Member]] = {}
    for m in members:
        buckets.setdefault((m.dim, m.diameter), []).append(m)
    for (dim, diameter), group in buckets.items():
        release_compiled_programs()  # the last bucket's programs (other shapes) are not needed
        seeds = set(bucket_seeds.get(diameter, ())) if bucket_seeds else set()
        disks = {s: cached_disk(assembly_dir, dim, diameter, s, packing)
                 for s in sorted(seeds | {m.seed for m in group})}
        n_max = max(a.n_particles for a in disks.values())
        m_max = max(a.n_bonds for a in disks.values())
        ragged = len({(a.n_particles, a.n_bonds) for a in disks.values()}) > 1
        n_pad = n_max + (2 if ragged else 0)
        soft = any(not math.isinf(m.beta) for m in group)
        padded = {s: pad(a, n_pad, m_max) if ragged else (a, 0, 0) for s, a in disks.items()}
        # each packing's own time step (the ghosts left out: that of the disk alone) and the
        # bucket's neighbor setting (the union of the packings')
        probes = {s: stage_scene(test, Setup(p, loading=loading, ghosts=gh, padded_bonds=ex),
                                 "load")[0] for s, (p, gh, ex) in padded.items()}
        dts = {s: float(sc.params.dt) for s, sc in probes.items()}
        first = next(iter(probes.values()))
        spec = None if first.config.neighbors is None else union_spec(
            [sc.config.neighbors for sc in probes.values()])
        setups = [Setup(padded[m.seed][0], beta=m.beta, seed=m.seed, loading=loading,
                        dt=dts[m.seed], softening=soft, ghosts=padded[m.seed][1],
                        padded_bonds=padded[m.seed][2]) for m in group]

        def done(k: int, ds, group=group, n_pad=n_pad, m_max=m_max) -> None:
            ds.attrs.update(padded_particles=n_pad, padded_bonds=m_max)
            ds.attrs[SETTINGS_ATTR] = stamps[group[k].dim]
            out[group[k]] = ds
            if on_done is not None:
                on_done(group[k], ds)

        run_tests(test, setups, progress=progress, devices=devices, neighbors=spec,
                  batch_size=default_batch_size() if batch_size is None else batch_size,
                  on_done=done)
    return [out[m] for m in members]


def _make_disk(assembly_dir: str, dim: int, diameter: float, seed: int,
               packing: str = "genesis") -> str:
    cached_disk(assembly_dir, dim, diameter, seed, packing)
    return specimen_file(assembly_dir, dim, diameter, seed, packing)


def _bucket_seeds(members: list[Member]) -> dict[float, list[int]]:
    return {d: sorted({m.seed for m in members if m.diameter == d})
            for d in {m.diameter for m in members}}


def _shares(todo: list[Member], batch_size: int) -> list[list[Member]]:
    """The tasks of a map: each size bucket's members in batches of ``batch_size``, biggest
    buckets first (a finished batch is written at once)."""
    shares = []
    for d in sorted({m.diameter for m in todo}, reverse=True):
        group = [m for m in todo if m.diameter == d]
        shares += [group[k: k + batch_size] for k in range(0, len(group), batch_size)]
    return shares


def default_batch_size() -> int:
    """Members per batched call: on a CPU one per local device (1 unless the process was
    started with ``jax_num_cpu_devices`` > 1; then the batch is sharded over them, one
    member per core, because a batch on one core buys no throughput: docs/design_notes.md);
    64 on an accelerator. One compilation serves a bucket's members either way."""
    import jax

    return jax.local_device_count() if jax.default_backend() == "cpu" else 64


SETTINGS_ATTR = "sweep_settings"  # a member file's settings, JSON (see settings)


MEMBER_TIME_STEP = "own"  # each member at its own time step (was the bucket's smallest)


def settings(dim: int, loading: Loading, packing: str) -> dict:
    """Every setting that defines a member's run besides its β, D and seed (its key): ``dim``,
    ``packing``, ``member_time_step`` ('own': the member's own step, as alone; a part saved
    before it was recorded ran at its bucket's smallest step and is not mixed in) and every
    field of the :class:`~jaxdem.labtests.loading.Loading`. The package version is not one of
    them: a sweep resumed after a code update keeps its members.

    Args:
        dim: 2 or 3.
        loading: the loading knobs.
        packing: how the specimens are made.

    Returns:
        A JSON-able dict, in that order.
    """
    out = {"dim": int(dim), "packing": str(packing), "member_time_step": MEMBER_TIME_STEP}
    for f in dataclasses.fields(Loading):
        v = getattr(loading, f.name)
        out[f.name] = v.item() if isinstance(v, np.generic) else v
    return out


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C (SIGINT) or SIGTERM; its finished members are kept.

    ``str(exc)`` is one line saying how to resume. Attributes: ``signum`` (``signal.SIGINT``
    or ``signal.SIGTERM``), ``exit_status`` (128 + signum: 130, 143), ``kept`` (members kept
    in the parts folder), ``total`` (members of the map) and ``parts`` (that folder). A
    subclass of ``KeyboardInterrupt``, so code that handles Ctrl-C handles it.
    """

    def __init__(self, message: str, signum: int = signal.SIGINT, kept: int = 0,
                 total: int = 0, parts: str = "") -> None:
        super().__init__(message)
        self.signum = int(signum)
        self.exit_status = 128 + int(signum)
        self.kept = kept
        self.total = total
        self.parts = parts

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def _part(parts: str, m: Member) -> str:
    return os.path.join(parts, m.key + ".nc")


def _readable(path: str, variables: tuple[str, ...] | None = None,
              attributes: tuple[str, ...] | None = None) -> tuple[bool, object]:
    """Whether a member file opens and holds a member's ``variables`` and ``attributes``
    (default a Brazilian member's), and the settings it records (None: none)."""
    import netCDF4  # noqa: F401  (a missing library must not read as broken files)
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            ds.load()
            want_v = ("step",) + HISTORIES + CRACKS if variables is None else variables
            want_a = (*SCALARS, "scenario", "stopped_by") if attributes is None else attributes
            ok = (all(v in ds.variables for v in want_v)
                  and all(k in ds.attrs for k in want_a))
            return ok, ds.attrs.get(SETTINGS_ATTR)
    except Exception:  # noqa: BLE001 (any failure to read it means it is not a result)
        return False, None


def _differs(path: str, parts: str, got, want: dict) -> str | None:
    """The one-line refusal when a saved member's settings are not ``want``, else None."""
    tail = (f"parts of other settings are not mixed into one map: use another --out, or "
            f"delete {parts} to start again")
    if got is None:
        return f"{path} records no settings (saved by an older jaxdem); {tail}"
    try:
        got = json.loads(got)
        if not isinstance(got, dict):
            raise ValueError
    except (TypeError, ValueError):
        return f"{path} records unreadable settings {got!r}; {tail}"
    missing = _NotRecorded()
    # a loading knob added after the part was saved reads as its default there
    defaults = {f.name: f.default for f in dataclasses.fields(Loading)}
    for name in [*want, *(k for k in got if k not in want)]:
        a, b = got.get(name, defaults.get(name, missing)), want.get(name, missing)
        if a != b:
            return (f"{path} was run with {name}={a!r}, this sweep asks for {name}={b!r}; "
                    f"{tail}")
    return None


class _NotRecorded:
    def __repr__(self) -> str:
        return "(not recorded)"


def _remove_partials(out: str, parts: str) -> None:
    """Remove the temporary files of this sweep's atomic writes: ``.OUT.<pid>.partial``
    beside ``out`` and every ``*.partial`` in ``parts`` (other files' are left alone)."""
    folder = os.path.dirname(os.path.abspath(out))
    mine = f".{os.path.basename(out)}."
    for where, start in ((folder, mine), (parts, "")):
        try:
            names = os.listdir(where)
        except OSError:
            continue
        for f in names:
            if f.endswith(".partial") and f.startswith(start):
                try:
                    os.remove(os.path.join(where, f))
                except OSError:
                    pass


def _on_sigterm():
    """A SIGTERM handler that raises :class:`SweepInterrupted` once (a second SIGTERM while
    the sweep cleans up is ignored)."""
    fired = []

    def handler(signum, frame):
        if not fired:
            fired.append(signum)
            raise SweepInterrupted("terminated (SIGTERM)", signal.SIGTERM)

    return handler


def sweep(members: list[Member], out: str, assembly_dir: str, workers: int = 0,
          scheduler: str | None = None, loading=None, batch_size: int | None = None,
          progress: bool = False, devices: int | None = None, packing: str = "genesis"):
    """Run a map and write it to ``out`` (netCDF); returns the map Dataset (:func:`combine`).

    ``workers`` 0 runs every member in this process; N > 0 starts a Dask ``LocalCluster``
    of N single-threaded worker processes; ``scheduler`` (an address) uses a running Dask
    cluster instead. ``batch_size`` members per batched call (default
    :func:`default_batch_size`). In this process each batch is sharded over ``devices``
    local devices (default: all of them; on a CPU as many as ``jax_num_cpu_devices``).
    ``packing`` how missing disks are made (:func:`jaxdem.specimens.disks.disk_specimen`).

    Resume: finished members are kept in ``out + '.parts'`` as they arrive, each with the
    settings it was run with (:func:`settings`: ``dim``, ``packing`` and every loading knob;
    not the package version). A sweep started again skips the members found there whose
    settings are the ones asked for. If a saved member was run with other settings the sweep
    refuses, before it runs anything or touches a file: ``ValueError`` naming the first
    differing setting and both values (use another ``out``, or delete the parts folder) —
    members of other settings are never mixed into one map. A member file that does not open
    or lacks a member's variables (a truncated or empty file) is deleted and run again. Stray
    ``.partial`` files of this sweep (beside ``out`` and in the parts folder) are removed at
    the start and on an interruption.

    Interruption: Ctrl-C (``KeyboardInterrupt``) or SIGTERM (a handler is installed for the
    sweep's duration when called from the main thread and SIGTERM is not ignored; the
    previous one is restored after)
    stop the sweep with :class:`SweepInterrupted`, whose message is one line: how many
    members are kept and that the same command resumes it; its ``exit_status`` is 130
    (Ctrl-C) or 143 (SIGTERM).

    Raises:
        ValueError: bad arguments, or saved members of other settings.
        SweepInterrupted: on Ctrl-C or SIGTERM.
    """
    check_range("workers", workers, 0, 1024)
    if batch_size is not None:  # None: each process running members picks its own
        check_range("batch_size", batch_size, 1, 100_000)
    if not members:
        raise ValueError("sweep: give at least one member (plan)")
    if len({m.dim for m in members}) > 1:
        raise ValueError("sweep: the members of one map have one dim")
    loading = default_loading() if loading is None else loading
    want = json.loads(json.dumps(settings(members[0].dim, loading, packing)))  # as saved
    parts = out + ".parts"
    return interruptible(
        lambda: _sweep(members, out, parts, want, assembly_dir, workers, scheduler, loading,
                       batch_size, progress, devices, packing), members, out, parts)


def interruptible(body, members: list, out: str, parts: str):
    """Run a resumable sweep's ``body()`` (which writes ``out`` from the member files in
    ``parts``) so that Ctrl-C or SIGTERM stop it as :class:`SweepInterrupted`, and remove
    ``parts`` once it has returned.

    A SIGTERM handler is installed for the call's duration when called from the main thread
    and SIGTERM is not ignored (the previous one is restored after). On an interruption the
    stray ``.partial`` files are removed and the members kept in ``parts`` counted.

    Args:
        body: the sweep, returning its Dataset.
        members: the sweep's members (each with a ``key``: its file in ``parts``).
        out: the sweep's output file.
        parts: its folder of member files.

    Returns:
        What ``body()`` returns.

    Raises:
        SweepInterrupted: on Ctrl-C or SIGTERM, its message one line saying how to resume.
    """
    # signals are handled in the main thread only; a SIGTERM the caller ignores stays ignored
    main = (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGTERM) is not signal.SIG_IGN)
    previous = signal.signal(signal.SIGTERM, _on_sigterm()) if main else None
    try:
        try:
            ds = body()
        except KeyboardInterrupt as e:
            signum = e.signum if isinstance(e, SweepInterrupted) else signal.SIGINT
            _remove_partials(out, parts)
            kept = sum(os.path.exists(_part(parts, m)) for m in members)
            name = signal.Signals(signum).name
            raise SweepInterrupted(
                f"sweep interrupted ({name}): {kept} of {len(members)} members are kept in "
                f"{parts}; run the same command again (same --out and settings) to resume",
                signum, kept, len(members), parts) from e
    finally:
        if main:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
    shutil.rmtree(parts, ignore_errors=True)  # the map is written
    return ds


def saved_members(members: list, out: str, parts: str, want: dict, readable=None) -> set:
    """The members a resumed sweep skips: those whose file in ``parts`` opens, holds a
    member's read-outs and records the settings ``want``. Every saved member is checked
    before anything is deleted or written; then ``parts`` is made, this sweep's stray
    ``.partial`` files are removed and so are the unreadable member files (to be run again).

    Args:
        members: the sweep's members (each with a ``key``).
        out: the sweep's output file.
        parts: its folder of member files.
        want: the settings asked for (JSON-able, as saved: :func:`settings`).
        readable: ``readable(path) -> (ok, settings JSON or None)``; default the Brazilian
            map's member check.

    Returns:
        The set of members kept.

    Raises:
        ValueError: a saved member was run with other settings (one line naming the first
            differing setting, both values and what to do).
    """
    readable = _readable if readable is None else readable
    done, broken = set(), []
    for m in members:
        path = _part(parts, m)
        if not os.path.lexists(path):
            continue
        ok, got = readable(path)
        if not ok:
            broken.append(path)
            continue
        why = _differs(path, parts, got, want)
        if why is not None:
            raise ValueError(why)
        done.add(m)
    os.makedirs(parts, exist_ok=True)
    _remove_partials(out, parts)
    for path in broken:
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        else:
            os.remove(path)
    return done


def _sweep(members, out, parts, want, assembly_dir, workers, scheduler, loading, batch_size,
           progress, devices, packing):
    """:func:`sweep` up to the map written; the parts are left for the caller to remove."""
    import jax

    done = saved_members(members, out, parts, want)
    todo = [m for m in members if m not in done]
    t0 = time.perf_counter()

    def keep(m: Member, ds) -> None:
        write_netcdf(ds, _part(parts, m))

    seeds = _bucket_seeds(members)
    if todo and workers == 0 and scheduler is None:
        for d in sorted({m.diameter for m in todo}, reverse=True):
            run_members([m for m in todo if m.diameter == d], assembly_dir, loading,
                        default_batch_size() if batch_size is None else batch_size,
                        progress, seeds, on_done=keep,
                        devices=jax.local_device_count() if devices is None else devices,
                        packing=packing)
    elif todo:
        from dask.distributed import Client, LocalCluster, as_completed

        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        client = Client(scheduler if scheduler is not None else cluster)
        try:
            specs = sorted({(m.dim, m.diameter, m.seed) for m in todo})
            client.gather(client.map(_make_disk, [assembly_dir] * len(specs),
                                     *zip(*specs, strict=True), [packing] * len(specs),
                                     pure=False))
            # a worker picks its own batch size (one per local device, 64 on a GPU) unless
            # one was given: a task is then a whole size bucket
            shares = _shares(todo, len(todo) if batch_size is None else batch_size)
            futures = {client.submit(run_members, s, assembly_dir, loading, batch_size,
                                     False, seeds, packing=packing, pure=False): s
                       for s in shares}
            for fut in as_completed(futures):
                for m, ds in zip(futures[fut], fut.result(), strict=True):
                    keep(m, ds)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    ds = combine([_load(_part(parts, m)) for m in members], members)
    ds.attrs.update(wall_time_s=time.perf_counter() - t0, members_run=len(todo), packing=packing,
                    members_resumed=len(done), workers=workers,
                    scheduler=scheduler or ("local cluster" if workers else "in process"))
    write_netcdf(ds, out)
    return ds


def _load(path: str):
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


SCALARS = {"bts_peak_pa": ("bts_peak", "Pa", "nominal strength 2P/(pi D t) at the peak load"),
           "bts_initiation_pa": ("bts_initiation", "Pa", "nominal stress at crack initiation"),
           "scenario_f_centre": ("f_centre", "1", "share of the first cracks near the centre"),
           "scenario_f_wall": ("f_wall", "1", "share of the first cracks near the walls"),
           "n_particles": ("n_particles", "1", "particles of the disk"),
           "n_broken_at_peak": ("n_broken_at_peak", "1", "N_b at the peak"),
           "steps": ("steps", "1", "steps run"),
           "dt_s": ("dt", "s", "the member's own time step"),
           "stepping_time_s": ("stepping_time", "s", "stepping time of the member's batch")}
# read-outs a member file may lack (written before they were read): combine recomputes them
# from the member's histories (:func:`_stages_of`) or leaves NaN
STAGES = {"bts_nominal_pa": ("bts_nominal", "Pa", "nominal peak (A_3, Section 3.6.1): the "
                                                  "largest nominal stress up to the end of "
                                                  "the crack-growth segment of N_b/N_d "
                                                  "(N_b at beta = inf)")}
# the loading's rate read-outs (NaN in a member file written before they were read)
RATES = {"strain_rate_per_s": ("strain_rate", "1/s", "nominal strain rate V/D of the walls"),
         "kinetic_energy_fraction_at_peak": ("kinetic_fraction_at_peak", "1",
                                             "kinetic energy / work of the walls at the "
                                             "peak")}
# the three strengths a size-effect figure can draw, and the one the thesis' Figures
# 3.14-3.16 can be (docs/brazilian.md): the BTS at the peak load, Eq. 13
STRENGTHS = ("bts_initiation", "bts_nominal", "bts_peak")
THESIS_SIZE_EFFECT = "bts_peak"
HISTORIES = ("displacement", "force", "nominal_stress", "n_damaged", "n_broken", "time")
CRACKS = ("crack_step", "crack_mode", "crack_position", "crack_energy")


def scalar_records(members: list, datasets: list, ix: dict, shape: tuple, dims: tuple,
                   table: dict) -> dict:
    """The members' scalar read-outs (attributes of their result Datasets) as sweep variables.

    Args:
        members: the sweep's members, in the order of ``datasets``.
        datasets: each member's result Dataset.
        ix: member → its index tuple in the sweep's grid.
        shape: the grid's shape; ``dims`` its dimension names.
        table: result attribute → (variable name, units, long name).

    Returns:
        name → (dims, values, attrs); NaN where a member's result lacks the attribute.
    """
    data = {}
    for attr, (name, units, long) in table.items():
        v = np.full(shape, np.nan)
        for m, ds in zip(members, datasets, strict=True):
            v[ix[m]] = float(ds.attrs.get(attr, np.nan))
        data[name] = (dims, v, {"units": units, "long_name": long})
    return data


def padded_records(members: list, datasets: list, ix: dict, shape: tuple, dims: tuple,
                   histories: tuple[str, ...], cracks: tuple[str, ...],
                   vectors: dict[str, int]) -> dict:
    """The members' records and crack catalogs as sweep variables, each member's padded to
    the longest (step −1, NaN; crack step and mode −1).

    Args:
        members: the sweep's members, in the order of ``datasets``.
        datasets: each member's result Dataset.
        ix: member → its index tuple in the sweep's grid.
        shape: the grid's shape; ``dims`` its dimension names.
        histories: the record variables to gather (besides ``step``).
        cracks: the crack-catalog variables to gather.
        vectors: crack variables with a trailing ``axis`` dimension → its length.

    Returns:
        name → (dims, values, attrs) for ``step``, ``histories`` and ``cracks``.
    """
    n_rec = max(ds.sizes["record"] for ds in datasets)
    n_crack = max(max(ds.sizes.get("crack", 0) for ds in datasets), 1)
    data = {}
    step = np.full(shape + (n_rec,), -1, np.int64)
    for m, ds in zip(members, datasets, strict=True):
        step[ix[m] + (slice(0, ds.sizes["record"]),)] = ds["step"].values
    data["step"] = (dims + ("record",), step, {"long_name": "step of the record (-1: none)"})
    for h in histories:
        v = np.full(shape + (n_rec,), np.nan)
        for m, ds in zip(members, datasets, strict=True):
            v[ix[m] + (slice(0, ds.sizes["record"]),)] = ds[h].values
        data[h] = (dims + ("record",), v, dict(datasets[0][h].attrs))
    for c in cracks:
        tail = (vectors[c],) if c in vectors else ()
        fill = -1 if c in ("crack_step", "crack_mode") else np.nan
        v = np.full(shape + (n_crack,) + tail, fill,
                    dtype=np.int64 if fill == -1 else np.float64)
        for m, ds in zip(members, datasets, strict=True):
            if ds.sizes.get("crack", 0):
                v[ix[m] + (slice(0, ds.sizes["crack"]),)] = ds[c].values
        data[c] = (dims + ("crack",) + (("axis",) if tail else ()), v,
                   dict(datasets[0][c].attrs))
    return data


def combine(datasets: list, members: list[Member]):
    """One Dataset for the map: dimensions ``beta``, ``diameter``, ``seed`` (and ``record``
    for the histories, ``crack`` for the crack catalogs, padded with NaN / −1).

    Section 3.6.1's three strengths are ``bts_initiation``, ``bts_nominal`` (A_3) and
    ``bts_peak`` over (β, D, seed), with ``mean_particle_diameter`` for D/d_p: what a
    size-effect figure per strength reads (the attribute ``size_effect_strengths`` names
    them, ``thesis_size_effect_strength`` the one the thesis' Figures 3.14–3.16 can be,
    docs/brazilian.md). A member file written before the nominal peak was read has its
    initiation and nominal peak recomputed from its histories (``stages_recomputed`` counts
    them)."""
    import xarray as xr

    betas = sorted({m.beta for m in members})
    diams = sorted({m.diameter for m in members})
    seeds = sorted({m.seed for m in members})
    shape = (len(betas), len(diams), len(seeds))
    dims = ("beta", "diameter", "seed")
    ix = {m: (betas.index(m.beta), diams.index(m.diameter), seeds.index(m.seed))
          for m in members}
    dim = members[0].dim
    data = {}
    recomputed = 0
    at = []
    for ds in datasets:
        a = dict(ds.attrs)
        if "bts_nominal_pa" not in a:  # written before the nominal peak was read
            a.update(_stages_of(ds["step"].values, ds["n_broken"].values,
                                ds["n_damaged"].values, ds["nominal_stress"].values))
            recomputed += 1
        at.append(a)
    for attr, (name, units, long) in {**SCALARS, **STAGES, **RATES}.items():
        v = np.full(shape, np.nan)
        for m, a in zip(members, at, strict=True):
            v[ix[m]] = a.get(attr, np.nan)
        data[name] = (dims, v, {"units": units, "long_name": long})
    dp = np.full(shape, np.nan)
    for m, a in zip(members, at, strict=True):
        dp[ix[m]] = _mean_particle_diameter(a)
    data["mean_particle_diameter"] = (dims, dp, {
        "units": "m", "long_name": "mean particle diameter of the radius law, "
                                   "(r_min + r_max) x the genesis' radius factor (D/d_p of "
                                   "Section 3.3.4)"})
    scen = np.full(shape, "", dtype=object)
    stopped = np.full(shape, "", dtype=object)
    for m, ds in zip(members, datasets, strict=True):
        scen[ix[m]] = ds.attrs["scenario"]
        stopped[ix[m]] = ds.attrs["stopped_by"]
    data["scenario"] = (dims, scen, {"long_name": "failure scenario: I, II, transition, "
                                                  "undetermined (MODEL.md 14.5 rule)"})
    data["stopped_by"] = (dims, stopped, {"long_name": "what ended the member's run: "
                                                       "'stop condition' or 'steps' (its "
                                                       "max_steps)"})
    data.update(padded_records(members, datasets, ix, shape, dims, HISTORIES, CRACKS,
                               {"crack_position": dim}))
    first = datasets[0].attrs
    attrs = {k: first[k] for k in MERGE_KEYS + ("max_steps",) if k in first}
    attrs.update(provenance(), n_members=len(members), stages_recomputed=recomputed,
                 size_effect_strengths=" ".join(STRENGTHS),
                 thesis_size_effect_strength=THESIS_SIZE_EFFECT)
    coords = {"beta": ("beta", np.array(betas), {"long_name": "softening coefficient"}),
              "diameter": ("diameter", np.array(diams), {"units": "m"}),
              "seed": ("seed", np.array(seeds)), "axis": list("xyz"[:dim])}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _stages_of(step, n_broken, n_damaged, stress) -> dict:
    """Section 3.6.1's initiation and nominal peak of one member's histories (padding, step
    −1 or NaN stress, dropped), as the result attributes name them."""
    from jaxdem.analysis.mechanisms import brazilian_stages

    step = np.asarray(step, float)
    stress = np.asarray(stress, float)
    ok = (step >= 0) & np.isfinite(stress)
    if ok.sum() < 2:
        return {"bts_initiation_pa": np.nan, "bts_nominal_pa": np.nan}
    st = brazilian_stages(step[ok], np.asarray(n_broken, float)[ok],
                          np.asarray(n_damaged, float)[ok], stress[ok])
    return {"bts_initiation_pa": st["initiation_pa"], "bts_nominal_pa": st["nominal_pa"]}


def _mean_particle_diameter(attrs: dict) -> float:
    try:
        return ((float(attrs["assembly_rmin_m"]) + float(attrs["assembly_rmax_m"]))
                * float(attrs.get("assembly_radius_factor", 1.0)))
    except (KeyError, TypeError, ValueError):
        return math.nan


def with_stages(ds):
    """A map as this version writes it, from a map written before the nominal peak was read
    (no ``bts_nominal``): the initiation and nominal peak of every member recomputed from its
    histories (:func:`jaxdem.analysis.mechanisms.brazilian_stages`; the old ``bts_initiation``
    was read by the earlier rule, so it is replaced, for the three strengths to come from one
    fit), ``mean_particle_diameter`` NaN; ``stages_recomputed`` counts the members. A map that
    has ``bts_nominal`` is returned as it is. Old maps without a ``step`` variable are read
    against the record index (times ``record_every``): the fit does not depend on the time
    origin or unit.

    Args:
        ds: a map Dataset (:func:`combine`).

    Returns:
        The map with ``bts_nominal`` (a new Dataset when it was recomputed).
    """
    if "bts_nominal" in ds.data_vars:
        return ds
    ds = ds.copy()
    n_rec = ds.sizes["record"]
    ini = np.full(ds["bts_peak"].shape, np.nan)
    nom = np.full(ds["bts_peak"].shape, np.nan)
    n = 0
    for cell in np.ndindex(ini.shape):
        if not np.isfinite(ds["bts_peak"].values[cell]):
            continue  # a cell no member ran
        step = (ds["step"].values[cell] if "step" in ds.data_vars
                else np.arange(n_rec) * float(ds.attrs.get("record_every", 1)))
        st = _stages_of(step, ds["n_broken"].values[cell], ds["n_damaged"].values[cell],
                        ds["nominal_stress"].values[cell])
        ini[cell], nom[cell] = st["bts_initiation_pa"], st["bts_nominal_pa"]
        n += 1
    dims = ds["bts_peak"].dims
    ini_attrs = dict(ds["bts_initiation"].attrs) if "bts_initiation" in ds else {
        "units": "Pa", "long_name": SCALARS["bts_initiation_pa"][2]}
    ds["bts_initiation"] = (dims, ini, ini_attrs)
    name, units, long = STAGES["bts_nominal_pa"]
    ds[name] = (dims, nom, {"units": units, "long_name": long})
    if "mean_particle_diameter" not in ds:
        ds["mean_particle_diameter"] = (dims, np.full(ini.shape, np.nan), {"units": "m"})
    ds.attrs.update(stages_recomputed=n, size_effect_strengths=" ".join(STRENGTHS),
                    thesis_size_effect_strength=THESIS_SIZE_EFFECT)
    return ds


def open_map(path: str):
    """A map file, loaded, with Section 3.6.1's three strengths (:func:`with_stages` for a
    file written before the nominal peak was read)."""
    return with_stages(_load(path))


# attributes that must agree for maps to be merged: they define the test, not the run
MERGE_KEYS = ("dim", "thickness_m", "wall_velocity_m_s", "ramp_steps", "stop_fraction",
              "record_every", "packing", "wall_friction", "seating_stress_pa", "safety",
              "density_scale", "neighbor_skin_radii", "rebuild_at", "dtype")


def merge_maps(maps: list):
    """One map from maps run separately (other diameters, β or seeds of the same test, say a
    280 mm row added to a 40–160 mm map): the union of their ``beta``, ``diameter`` and
    ``seed`` coordinates, histories and crack catalogs padded as :func:`combine` pads them,
    cells no map ran left NaN (``scenario`` ''). Raises ``ValueError`` when the maps differ
    in a test attribute (:data:`MERGE_KEYS`) or two maps both hold a cell."""
    import xarray as xr

    if not maps:
        raise ValueError("maps: give at least one map to merge")
    maps = [with_stages(m) for m in maps]  # maps written before the nominal peak was read
    first = maps[0].attrs
    for k in MERGE_KEYS:
        vals = {str(m.attrs.get(k)) for m in maps}
        if len(vals) > 1:
            raise ValueError(f"maps differ in {k!r} ({', '.join(sorted(vals))}): only maps of "
                             "one test can be merged")
    axes = {d: np.array(sorted({v for m in maps for v in m[d].values.tolist()}))
            for d in ("beta", "diameter", "seed")}
    held = np.zeros(tuple(len(a) for a in axes.values()), bool)
    where = []
    for m in maps:
        ix = tuple(np.searchsorted(axes[d], m[d].values) for d in axes)
        ran = np.isfinite(m["bts_peak"].values)
        cells = held[np.ix_(*ix)]
        if np.any(cells & ran):
            raise ValueError("maps: a (beta, diameter, seed) cell is in more than one map")
        held[np.ix_(*ix)] = cells | ran
        where.append(ix)
    sizes = {d: max(m.sizes.get(d, 0) for m in maps) for d in ("record", "crack")}
    sizes["crack"] = max(sizes["crack"], 1)
    data = {}
    names = list(dict.fromkeys(n for m in maps for n in m.data_vars))
    for name in names:
        var = next(m[name] for m in maps if name in m.data_vars)
        dims = var.dims
        shape = tuple(len(axes[d]) if d in axes else sizes.get(d, var.sizes[d]) for d in dims)
        kind = var.dtype.kind
        fill = "" if kind in "OUS" else -1 if kind in "iu" else np.nan
        out = np.full(shape, fill, dtype=object if kind in "OUS" else var.dtype)
        for m, ix in zip(maps, where, strict=True):
            if name not in m.data_vars:  # a map written before it was kept (dt): left fill
                continue
            v = m[name].values
            grid = np.ix_(*ix, *(np.arange(n) for n in v.shape[3:]))
            out[grid] = v
        data[name] = (dims, out, dict(var.attrs))
    coords = {d: (d, axes[d], dict(maps[0][d].attrs)) for d in axes}
    if "axis" in maps[0].coords:
        coords["axis"] = maps[0]["axis"].values
    attrs = {k: first[k] for k in MERGE_KEYS if k in first}
    attrs.update(size_effect_strengths=" ".join(STRENGTHS),
                 thesis_size_effect_strength=THESIS_SIZE_EFFECT)
    attrs.update(provenance(), n_members=int(held.sum()),
                 wall_time_s=float(sum(m.attrs.get("wall_time_s", 0.0) for m in maps)),
                 merged_from=len(maps))
    return xr.Dataset(data, coords=coords, attrs=attrs)
