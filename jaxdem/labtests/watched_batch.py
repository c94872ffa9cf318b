"""Members of a one-stage lab test run as one batched program with a chunk hook per member.

:func:`jaxdem.engine.loop.run_batch` takes a chunk hook (``on_chunk``) only for a batch of
one. A test whose read-outs need the state at every chunk's end (the notched beam's AE
onsets, :class:`jaxdem.labtests.notched_beam.AEWatch`) runs its batch here one chunk at a
time: each chunk is one ``run_batch`` call of the members still running (one compiled
program, sharded over the devices), carrying every member's state and grown neighbor
setting into the next call; after it, each member's hook sees its own state, then its stop
rule all its records so far. The chunks are those of a run of one member
(:func:`jaxdem.engine.loop.run`: ``stage.chunk_records`` records from the start), so a
member's hook sees the states a lone run's hook sees; a batch of one takes the lone run's
path, chunk by chunk.
"""

from __future__ import annotations

import time

import numpy as np

from jaxdem.engine.loop import (
    ChunkEnd,
    RunResult,
    SimulationUnstable,
    run_batch,
    share_neighbors,
)
from jaxdem.labtests.energy import energy_guard
from jaxdem.labtests.protocol import LabTest, loading_of
from jaxdem.labtests.runner import batch_length, build_stage, time_step
from jaxdem.labtests.setup import Setup
from jaxdem.physics.neighbors import NeighborSpec


def _joined(chunks: list[dict]) -> dict[str, np.ndarray]:
    return {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]} if chunks else {}


def _seen(guard, chunks: list[dict]):
    """``guard`` over the records kept before the call as well as the call's own."""
    if guard is None:
        return None
    before = _joined(chunks)
    return lambda rec: guard({k: np.concatenate([before[k], v]) if k in before else v
                              for k, v in rec.items()})


def run_watched(test: LabTest, setups: list[Setup], on_load, devices: int = 1,
                neighbors: NeighborSpec | None = None, batch_size: int | None = None,
                on_done=None) -> list[tuple[RunResult, object, object]]:
    """Run the members ``setups`` of a one-stage ``test`` in batches, each member with its
    own chunk hook.

    Args:
        test: the laboratory test (one stage: its loading).
        setups: the members (one configuration and array shapes: pad otherwise); a member
            without ``dt`` runs at its own time step, the one it takes alone
            (:func:`jaxdem.labtests.runner.time_step`), as in ``run_staged``.
        on_load: ``on_load(geometry, setup) -> hook``: a member's chunk hook
            (``hook(ChunkEnd) -> str | None``, a string ending that member's run).
        devices: shard each batch over this many local devices.
        neighbors: one neighbor setting for all members (as
            :func:`jaxdem.labtests.runner.run_staged`).
        batch_size: members per batched call (default: all).
        on_done: ``on_done(index, result, geometry, hook)`` as each member finishes.

    Returns:
        Per member, in order: (loading RunResult, geometry, hook); a result's
        ``wall_time_s`` [s] is its batch's stepping time while it ran.

    Raises:
        ValueError: a test of more than one stage.
        jaxdem.engine.loop.SimulationUnstable: a member went unstable (``member`` its index
            in ``setups``).
    """
    for s in setups:
        test.check(s)
    size = batch_length(len(setups), batch_size)
    names = test.stages(setups[0])
    if len(names) != 1:
        raise ValueError(f"run_watched: one-stage tests only, not {names}")
    # a member without dt gets its own; the scene built to find it is kept when the stage
    # does not depend on the step (time_step), so it is not built twice
    steps = [time_step(test, s) for s in setups]
    built = [sc for _, sc in steps]
    setups = [s if s.dt is not None else s.replace(dt=dt)
              for s, (dt, _) in zip(setups, steps, strict=True)]
    out: list = [None] * len(setups)
    for lo in range(0, len(setups), size):
        idx = list(range(lo, min(len(setups), lo + size)))
        try:
            _batch(test, names[0], [setups[i] for i in idx], on_load, devices, neighbors,
                   lambda k, r, g, h, idx=idx: _keep(out, idx[k], r, g, h, on_done),
                   [built[i] for i in idx])
        except SimulationUnstable as e:
            if e.member is not None:
                e.member = idx[e.member]
            raise
    return out


def _keep(out: list, i: int, res, geo, hook, on_done) -> None:
    out[i] = (res, geo, hook)
    if on_done is not None:
        on_done(i, res, geo, hook)


def _batch(test, name: str, setups: list[Setup], on_load, devices: int, neighbors,
           finish, built: list) -> None:
    """One batch, chunk by chunk; ``finish(k, result, geometry, hook)`` for member k as it
    stops; ``built[k]`` member k's scene when already built at its step, else None."""
    geos = [test.geometry(s) for s in setups]
    scenes = [sc if sc is not None else build_stage(test, s, g, name, s.dt)[0]
              for s, g, sc in zip(setups, geos, built, strict=True)]
    stage = test.stage(setups[0], geos[0], name, setups[0].dt)
    states = [sc.state for sc in scenes]
    if neighbors is not None and scenes[0].config.neighbors is not None:
        scenes, states = share_neighbors(scenes, states, neighbors)
    guards = [energy_guard(test, g, sc, st)
              for g, sc, st in zip(geos, scenes, states, strict=True)]
    stops = [test.stop(s, g) for s, g in zip(setups, geos, strict=True)]
    hooks = [on_load(g, s) for g, s in zip(geos, setups, strict=True)]
    loading = loading_of(test, setups[0])
    every = scenes[0].config.record_every
    total = max(1, loading.max_steps // every)
    n = len(setups)
    kept: list[list[dict]] = [[] for _ in range(n)]
    seconds, compile_s, steps = [0.0] * n, [0.0] * n, [0] * n
    stopped = [""] * n
    active = list(range(n))
    done = chunk = 0
    while active:
        k = min(stage.chunk_records, total - done)
        t0 = time.perf_counter()
        try:
            res = run_batch([scenes[i] for i in active], k * every, chunk_records=k,
                            states=[states[i] for i in active], devices=devices,
                            check_dt=chunk == 0, edit=None,
                            guards=[_seen(guards[i], kept[i]) for i in active])
        except SimulationUnstable as e:
            if e.member is not None:
                e.member = active[e.member]
            raise
        dt = time.perf_counter() - t0
        done += k
        for i, r in zip(active, res, strict=True):
            scenes[i], states[i] = r.scene, r.state
            kept[i].append(r.records)
            seconds[i] += r.wall_time_s
            compile_s[i] += r.compile_s
            steps[i] += r.steps
            why = hooks[i](ChunkEnd(scene=r.scene, state=r.state, records=r.records,
                                    steps=done * every, max_steps=total * every,
                                    seconds=seconds[i], chunk_steps=k * every,
                                    chunk_seconds=dt, index=chunk))
            if why:
                stopped[i] = str(why)
            elif stops[i](_joined(kept[i])):
                stopped[i] = "stop condition"
            elif done >= total:
                stopped[i] = "steps"
        chunk += 1
        for i in active:
            if stopped[i]:
                finish(i, RunResult(state=states[i], records=_joined(kept[i]),
                                    steps=steps[i], wall_time_s=seconds[i],
                                    compile_s=compile_s[i], stopped_by=stopped[i],
                                    scene=scenes[i]), geos[i], hooks[i])
        active = [i for i in active if not stopped[i]]
