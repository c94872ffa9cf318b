"""One staged run for every test: build each stage's scene from the test's fixtures, run the
first stages (confinement, seating) to their servo-settled stop, carry the state and the
grown neighbor list into the loading stage, and write the common result Dataset. One member
and a batch of members (one compiled program, :func:`jaxdem.engine.loop.run_batch`) take the
same path."""

from __future__ import annotations

import dataclasses
import json
import os
import time

import jax.numpy as jnp
import numpy as np

from jaxdem.common.validation import check_range
from jaxdem.engine.checkpoint import checkpoint_scene, load_state
from jaxdem.engine.checkpoint import save_state as save_checkpoint
from jaxdem.engine.loop import (
    RunResult,
    SimulationUnstable,
    restarted,
    run_batch,
    share_neighbors,
)
from jaxdem.engine.scene import Scene, build_scene
from jaxdem.labtests.energy import energy_guard
from jaxdem.labtests.protocol import LabTest, Stage, loading_of
from jaxdem.labtests.result import result_dataset
from jaxdem.labtests.setup import Setup
from jaxdem.labtests.watch import Watch, check_watch, watcher
from jaxdem.physics.neighbors import NeighborSpec
from jaxdem.physics.particles import make_particles, prescribe


def build_stage(test: LabTest, setup: Setup, geo, name: str, dt: float | None
                ) -> tuple[Scene, Stage]:
    """The scene of stage ``name`` of ``test`` for ``setup``.

    Args:
        test: the laboratory test.
        setup: its set-up.
        geo: the specimen's geometry (``test.geometry``).
        name: one of ``test.stages(setup)``.
        dt: time step [s]; None: the loading's safety × the critical step.

    Returns:
        (scene, stage fixtures).
    """
    a = setup.specimen
    loading = loading_of(test, setup)
    stage = test.stage(setup, geo, name, dt)
    p = make_particles(a.position, a.radius, density=a.density, dtype=jnp.dtype(setup.dtype))
    ghosts = np.arange(a.n_particles) >= a.n_particles - setup.ghosts
    if setup.ghosts:
        p = prescribe(p, ghosts, (0.0,) * a.dim)
    for mask, velocity in stage.prescribed:
        p = prescribe(p, mask, velocity)
    normal, shear = setup.strengths
    sc = build_scene(p, a.bonds, material=setup.material, beta=setup.beta,
                     normal_strength=normal, shear_strength=shear, seed=setup.seed,
                     walls=list(stage.walls), dt=dt, safety=loading.safety,
                     ramp_steps=loading.ramp_steps if stage.ramp else 0, records=stage.records,
                     record_every=loading.record_every, probes=stage.probes,
                     softening=setup.compile_softening, padded_bonds=setup.padded_bonds,
                     restrain=stage.restrain, unbreakable=_bond_mask(stage.unbreakable, setup),
                     padding=ghosts if setup.ghosts else None,
                     stiffness_factor=_particle_factor(stage.stiffness_factor, setup),
                     strength_zones=tuple((_bond_mask(mask, setup), normal, shear)
                                          for mask, normal, shear in stage.strength_zones),
                     **loading.scene_kwargs(a.radius))
    if stage.tune is not None:
        sc = stage.tune(sc)
    return sc, stage


def _bond_mask(mask: np.ndarray | None, setup: Setup) -> np.ndarray | None:
    """A stage's bond mask (unbreakable bonds, a strength zone) over the set-up's bonds
    (padding bonds appended, False)."""
    if mask is None:
        return None
    mask = np.asarray(mask, bool)
    n = setup.specimen.n_bonds
    return np.concatenate([mask, np.zeros(n - len(mask), bool)]) if len(mask) < n else mask


def _particle_factor(factor: np.ndarray | None, setup: Setup) -> np.ndarray | None:
    """A stage's per-particle stiffness factor over the set-up's particles (ghosts appended,
    1)."""
    if factor is None:
        return None
    factor = np.asarray(factor, float)
    n = setup.specimen.n_particles
    return np.concatenate([factor, np.ones(n - len(factor))]) if len(factor) < n else factor


def stage_scene(test: LabTest, setup: Setup, name: str | None = None,
                dt: float | None = None) -> tuple[Scene, object]:
    """The scene of one stage (default: the loading stage) and the specimen's geometry, for
    callers that step a test's scene themselves (benchmarks, tests).

    Returns:
        (scene, geometry).
    """
    geo = test.geometry(setup)
    name = test.stages(setup)[-1] if name is None else name
    return build_stage(test, setup, geo, name, setup.dt if dt is None else dt)[0], geo


def time_step(test: LabTest, setup: Setup) -> tuple[float, Scene | None]:
    """The time step [s] of ``setup`` (its own ``dt``, else that of its loading stage) and, when
    it was built on the way and does not depend on the step, the loading scene.

    Returns:
        (dt, loading scene or None).
    """
    if setup.dt is not None:
        return setup.dt, None
    geo = test.geometry(setup)
    sc, stage = build_stage(test, setup, geo, test.stages(setup)[-1], None)
    return float(sc.params.dt), None if stage.uses_dt else sc


def servo_settled(walls, tol: float = 0.01, persist: int = 1):
    """Stop rule of a first stage: every servo wall (gain > 0) within ``tol`` of its target
    load for the last ``persist`` records.

    Args:
        walls: the scene's wall parameters (``scene.params.walls``).
        tol: relative tolerance on the load.
        persist: records the condition must hold for.

    Returns:
        ``cond(records) -> bool``.
    """
    servo = np.asarray(walls.gain) > 0
    targets = np.asarray(walls.target)[servo]

    def cond(rec: dict) -> bool:
        load = rec["wall_load"][-persist:][:, servo]
        return bool(len(load) == persist and np.all(np.abs(load - targets) <= tol * targets))

    return cond


def _carry(scene: Scene, res: RunResult) -> Scene:
    """``scene`` with the neighbor setting its previous stage ended with (grown, never
    shrunk), so the next stage starts from the list that stage built."""
    if scene.config.neighbors is None:
        return scene
    return dataclasses.replace(scene, config=dataclasses.replace(
        scene.config, neighbors=res.scene.config.neighbors))


def batch_length(n_members: int, batch_size: int | None) -> int:
    """Members per batched call: ``batch_size`` (refused outside 1 … 100,000 members) or, when
    None, all ``n_members``."""
    if batch_size is None:
        return n_members
    check_range("batch_size", batch_size, 1, 100_000)
    return int(batch_size)


def run_staged(test: LabTest, setups: list[Setup], progress: bool = False, devices: int = 1,
               neighbors: NeighborSpec | None = None, batch_size: int | None = None,
               on_batch=None, on_load=None, chunk_ends_every: int | None = None
               ) -> list[tuple[RunResult, object, dict[str, RunResult]]]:
    """Run every stage of ``test`` for the members ``setups``, in batches of ``batch_size``
    (one batched program per stage and batch).

    Args:
        test: the laboratory test.
        setups: the members (one configuration and array shapes: pad otherwise); a member
            without ``dt`` runs at its own time step (:func:`time_step`), the one it takes
            alone: members of different steps share the compiled program (the step is a
            traced parameter), and each runs its own number of steps to its stop rule.
        progress: show a progress bar.
        devices: shard each batch over this many local devices.
        neighbors: one neighbor setting for all members: their free-contact lists are made
            of one shape over all of them (not batch by batch), so every batch shares one
            compiled program; None: :func:`jaxdem.engine.loop.run_batch` decides.
        batch_size: members per batched call (default: all).
        on_batch: ``on_batch(first_index, results)`` called as each batch finishes.
        on_load: ``on_load(geometry) -> on_chunk``: the loading stage's chunk hook
            (:func:`jaxdem.engine.loop.run`) made from the geometry after the first stages;
            one member only.
        chunk_ends_every: the loading's chunks also end at every multiple of this [steps].

    Returns:
        Per member: (loading-stage RunResult, geometry after the first stages, the first
        stages' RunResults by stage name).
    """
    for s in setups:
        test.check(s)
    size = batch_length(len(setups), batch_size)
    own = [time_step(test, s) for s in setups]
    setups = [s if s.dt is not None else s.replace(dt=dt)
              for s, (dt, _) in zip(setups, own, strict=True)]
    names = test.stages(setups[0])
    geos = [test.geometry(s) for s in setups]
    loads = [built if built is not None else build_stage(test, s, g, names[-1], s.dt)[0]
             for s, g, (_, built) in zip(setups, geos, own, strict=True)]
    firsts = loads if len(names) == 1 else [
        build_stage(test, s, g, names[0], s.dt)[0] for s, g in zip(setups, geos, strict=True)]
    states = None
    if neighbors is not None and firsts[0].config.neighbors is not None:
        firsts, states = share_neighbors(firsts, [sc.state for sc in firsts], neighbors)
        if len(names) == 1:
            loads = firsts
    out = []
    for lo in range(0, len(setups), size):
        part = slice(lo, lo + size)
        res = _stages(test, names, setups[part], geos[part], loads[part], firsts[part],
                      None if states is None else states[part], progress, devices,
                      on_load, chunk_ends_every)
        if on_batch is not None:
            on_batch(lo, res)
        out += res
    return out


def _stages(test: LabTest, names: tuple[str, ...], setups: list[Setup], geos: list,
            loads: list[Scene], firsts: list[Scene], states, progress: bool, devices: int,
            on_load=None, chunk_ends_every: int | None = None
            ) -> list[tuple[RunResult, object, dict[str, RunResult]]]:
    """The stages of one batch: each first stage to its servo-settled stop, its state
    restarted into the next stage with the neighbor setting it grew to, then the loading."""
    loading = loading_of(test, setups[0])
    stage_runs: list[dict[str, RunResult]] = [{} for _ in setups]
    for k, name in enumerate(names):
        last = k == len(names) - 1
        stage = test.stage(setups[0], geos[0], name, setups[0].dt)
        if last:
            scenes = loads
            stops = [test.stop(s, g) for s, g in zip(setups, geos, strict=True)]
        else:
            scenes = firsts if k == 0 else [build_stage(test, s, g, name, s.dt)[0]
                                            for s, g in zip(setups, geos, strict=True)]
            stops = [servo_settled(sc.params.walls, *stage.settle) for sc in scenes]
        hook = on_load(geos[0]) if last and on_load is not None else None
        edits = None  # each member's own (its stage's edit sees its own geometry)
        if last and stage.edit is not None:
            edits = [stage.edit] if len(setups) == 1 else [
                test.stage(s, g, name, s.dt).edit for s, g in zip(setups, geos, strict=True)]
        guards = None
        if last:
            guards = [energy_guard(test, g, sc, None if states is None else st)
                      for g, sc, st in zip(geos, scenes, states or [None] * len(scenes),
                                           strict=True)]
        try:
            results = run_batch(scenes, loading.max_steps if last else loading.confine_steps,
                                stops=stops, chunk_records=stage.chunk_records, states=states,
                                progress=progress, devices=devices, on_chunk=hook,
                                chunk_ends_every=chunk_ends_every if last else None,
                                guards=guards, edit=edits)
        except SimulationUnstable as e:
            b = 0 if e.member is None else e.member
            n = len(next(iter(e.records.values()), []))
            if last and e.state is not None and n:
                # what the loading stage recorded before it went bad, for the result file
                e.partial = (setups[b], RunResult(
                    state=e.state, records=e.records, steps=n * loads[b].config.record_every,
                    wall_time_s=0.0, compile_s=0.0, scene=e.scene,
                    stopped_by=f"unstable at step {e.step}: {e.cause}"), geos[b], stage_runs[b])
            raise
        if last:
            return list(zip(results, geos, stage_runs, strict=True))
        for b, r in enumerate(results):
            if stage.must_settle and r.stopped_by != "stop condition":
                raise RuntimeError(f"member {b}: the {name} stage did not settle within "
                                   f"{loading.confine_steps} steps (confine_steps)")
            stage_runs[b][name] = r
        geos = [test.seated(g, r.state) for g, r in zip(geos, results, strict=True)]
        states = [restarted(r.state, sc) for r, sc in zip(results, loads, strict=True)]
        loads = [_carry(sc, r) for sc, r in zip(loads, results, strict=True)]
    raise AssertionError("a test has at least one stage")


def _call(test: LabTest, setup: Setup) -> str:
    """The Python call of a run, for the file's ``history``."""
    info = setup.specimen.info
    name = info.get("file") or info.get("procedure", "an assembly")
    return (f"jaxdem.labtests.run_test({test!r}, Setup(<{name}>, beta={setup.beta!r}, "
            f"seed={setup.seed}, loading={setup.loading!r}, dtype={setup.dtype!r}))")


def run_test(test: LabTest, setup: Setup, progress: bool = False,
             save_state: str | os.PathLike | None = None,
             from_state: str | os.PathLike | None = None, watch: Watch | None = None):
    """Run one laboratory test.

    Args:
        test: e.g. :class:`jaxdem.labtests.uniaxial.Uniaxial` or
            :class:`jaxdem.labtests.brazilian.Brazilian`.
        setup: the set-up.
        progress: show a progress bar.
        save_state: write the loading stage's final state to this netCDF checkpoint
            (:func:`jaxdem.engine.checkpoint.save_state`, with the test's geometry).
        from_state: continue the loading stage from this checkpoint (saved by a run of the
            same test and set-up): the first stages are not run again, the step counter goes
            on, and the run ends at ``max_steps`` more steps or at the stop rule, which sees
            the continued run's records only.
        watch: checkpoints during the loading (every N steps, at the peak: named from
            ``save_state``), the run-time estimate and a time limit
            (:class:`jaxdem.labtests.watch.Watch`).

    Returns:
        The result Dataset (:func:`jaxdem.labtests.result.result_dataset`); a continued run's
        records are those after the checkpoint (attribute ``from_state``: the file's name).
        A run stopped by the time limit keeps its records so far (``stopped_by`` 'time
        limit: ...', ``incomplete`` 1); its final state is saved to ``save_state`` as usual.

    Raises:
        ValueError: a watch that cannot run (:func:`jaxdem.labtests.watch.check_watch`),
            before any compute.
    """
    t0 = time.perf_counter()
    on_load, ends = None, None
    if watch is not None:
        check_watch(watch, save_state, loading_of(test, setup).record_every, test)

        def on_load(geo):
            attrs = dict(test_name=test.name, stage="load", geometry_json=_geometry_json(geo))
            return watcher(watch, test, geo, save_state, attrs)

        ends = watch.save_every
    try:
        if from_state is None:
            ((res, geo, steps),) = run_staged(test, [setup], progress=progress,
                                              on_load=on_load, chunk_ends_every=ends)
        else:
            res, geo, steps = _continued_run(test, setup, from_state, progress, on_load, ends)
    except SimulationUnstable as e:
        _attach_partial(test, e, time.perf_counter() - t0)
        raise
    if save_state is not None:
        save_checkpoint(save_state, res.scene, res.state, test_name=test.name, stage="load",
                        geometry_json=_geometry_json(geo))
    ds = result_dataset(test, setup, res, geo, steps, time.perf_counter() - t0,
                        call=_call(test, setup))
    if from_state is not None:
        ds.attrs["from_state"] = os.path.basename(os.fspath(from_state))
    return ds


def _geometry_json(geo) -> str:
    """A test's geometry (a dataclass of floats and arrays) as JSON, for a checkpoint."""
    return json.dumps({f.name: np.asarray(v).tolist() if isinstance(v, np.ndarray) else v
                       for f in dataclasses.fields(geo) for v in [getattr(geo, f.name)]})


def _geometry_from(geo, text: str):
    """``geo`` with the values a checkpoint's geometry JSON holds (seated walls, ...)."""
    saved = json.loads(text)
    return dataclasses.replace(geo, **{
        k: np.asarray(v) if isinstance(getattr(geo, k), np.ndarray) else v
        for k, v in saved.items() if hasattr(geo, k)})


def _continued_run(test: LabTest, setup: Setup, path, progress: bool, on_load=None,
                   chunk_ends_every: int | None = None):
    """The loading stage of ``test`` continued from the checkpoint ``path``."""
    import xarray as xr

    test.check(setup)
    with xr.open_dataset(path, engine="netcdf4") as f:
        attrs = dict(f.attrs)
    if attrs.get("test_name") not in (None, test.name):
        raise ValueError(f"from_state: {path} is a checkpoint of a {attrs['test_name']} test, "
                         f"not of a {test.name} test")
    dt, scene = time_step(test, setup)
    setup = setup if setup.dt is not None else setup.replace(dt=dt)
    # the loading scene as the uninterrupted run built it (before any seating); the saved
    # geometry (seated walls) is what the read-outs and the stop rule measure from
    geo = test.geometry(setup)
    name = test.stages(setup)[-1]
    stage = test.stage(setup, geo, name, setup.dt)
    if scene is None:
        scene = build_stage(test, setup, geo, name, setup.dt)[0]
    if "geometry_json" in attrs:
        geo = _geometry_from(geo, attrs["geometry_json"])
    scene = checkpoint_scene(path, scene)
    state = load_state(path, scene)
    loading = loading_of(test, setup)
    (res,) = run_batch([scene], loading.max_steps, stops=[test.stop(setup, geo)],
                       guards=[energy_guard(test, geo, scene, state)],
                       chunk_records=stage.chunk_records, states=[state], progress=progress,
                       on_chunk=None if on_load is None else on_load(geo),
                       chunk_ends_every=chunk_ends_every, edit=stage.edit)
    return res, geo, {}


def _attach_partial(test: LabTest, e: SimulationUnstable, wall_time: float) -> None:
    """``e.result``: the result Dataset of what an unstable loading stage recorded, its
    ``stopped_by`` naming the step and the cause (None when nothing was recorded)."""
    partial = getattr(e, "partial", None)
    if partial is not None:
        s, res, geo, stages = partial
        e.result = result_dataset(test, s, res, geo, stages, wall_time, call=_call(test, s))


def run_tests(test: LabTest, setups: list[Setup], progress: bool = False, devices: int = 1,
              neighbors: NeighborSpec | None = None, batch_size: int | None = None,
              on_done=None) -> list:
    """Run members of one test as batched programs (:func:`run_staged`).

    Args:
        test: the laboratory test.
        setups: the members.
        progress: show a progress bar.
        devices: shard each batch over this many local devices.
        neighbors: one neighbor setting for all members (see :func:`run_staged`).
        batch_size: members per batched call (default: all).
        on_done: ``on_done(index, dataset)`` called for each member as its batch finishes.

    Returns:
        The members' result Datasets, in order (``wall_time_s``: their batch's).
    """
    out: list = [None] * len(setups)
    t0 = [time.perf_counter()]

    def finish(lo: int, results: list) -> None:
        wall = time.perf_counter() - t0[0]
        for k, (res, geo, stages) in enumerate(results):
            s = setups[lo + k]
            out[lo + k] = result_dataset(test, s, res, geo, stages, wall, call=_call(test, s))
            out[lo + k].attrs["batch_size"] = len(results)
            if on_done is not None:
                on_done(lo + k, out[lo + k])
        t0[0] = time.perf_counter()

    try:
        run_staged(test, setups, progress=progress, devices=devices, neighbors=neighbors,
                   batch_size=batch_size, on_batch=finish)
    except SimulationUnstable as e:
        _attach_partial(test, e, time.perf_counter() - t0[0])
        raise
    return out
