"""The time loop: a host loop over jitted chunks of steps (:mod:`jaxdem.engine.chunks`, a
``lax.scan`` recording every k steps) that checks overflow, stability and stop conditions
without recompiling; serial (:func:`run`) and batched over members (:func:`run_batch`).

A chunk whose free-contact list overflowed is redone from its start with a larger list (the
only case that recompiles). A chunk in which the velocities became non-finite, or a contact
overlapped by more than half the smaller radius (``contacts.MAX_OVERLAP``), stops the run with
:class:`SimulationUnstable`, naming the step and the cause and carrying the records kept so
far (all from before that step).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from jaxdem.engine.chunks import (
    batched_chunk_fn,
    chunk_fn,
    compiled_chunk,
    exact_batched_chunk_fn,
    member_mesh,
)
from jaxdem.engine.scene import Scene
from jaxdem.engine.state import CAUSE_ENERGY, CAUSES, Config, Params, State
from jaxdem.engine.step import fresh_wall_contacts, wall_capacity, with_wall_contacts
from jaxdem.physics import neighbors as nbl

# The chunk builders live in jaxdem.engine.chunks and are re-exported here.
__all__ = [
    "MAX_REGROW", "ChunkEnd", "RunResult", "SimulationUnstable", "batched_chunk_fn", "chunk_fn",
    "compiled_chunk", "exact_batched_chunk_fn", "load_below", "restarted", "run", "run_batch",
    "share_neighbors", "stack_members", "StopRun", "union_spec",
]


class StopRun(Exception):
    """Raised by a between-chunk ``edit`` (:func:`run`) to end the run after the chunk just
    kept: the records so far and the state before the edit are kept, and the message is the
    run's ``stopped_by`` (a scratch test whose debris graveyard is full)."""


class SimulationUnstable(RuntimeError):
    """Raised when a run goes numerically unstable; ``step`` is the first bad step, ``cause``
    what went wrong there (a sentence of :data:`jaxdem.engine.state.CAUSES`) and ``records`` what
    was recorded before it; ``state`` the last good state kept (the start of the chunk in
    which the run went bad), ``scene`` its scene, ``member`` the batch member (None: a single
    run) and ``result`` a result Dataset of the records kept, when a laboratory test made one
    (:func:`jaxdem.labtests.runner.run_test`)."""

    def __init__(self, step: int, records: dict[str, np.ndarray], cause: str, state=None,
                 scene=None, member: int | None = None):
        super().__init__(f"simulation became unstable at step {step}: {cause}; "
                         f"{len(next(iter(records.values()), []))} records kept")
        self.step = step
        self.cause = cause
        self.records = records
        self.state = state
        self.scene = scene
        self.member = member
        self.result = None


def _cause(code: int) -> str:
    what = CAUSES.get(int(code), f"cause code {int(code)}")
    if int(code) in (2, 3):  # the overlap causes
        what += (" (particles interpenetrate: an impact or a wall faster than the particles "
                 "can follow, or too large a time step)")
    return what


@dataclasses.dataclass
class RunResult:
    """Final ``state``, ``records`` (numpy arrays with a leading record axis), ``steps`` run,
    ``wall_time_s`` stepping time (compilation excluded), ``compile_s``, ``stopped_by``,
    ``exact_chunks`` chunks of a batch redone exactly
    (:func:`jaxdem.engine.chunks.batched_chunk_fn`)."""

    state: State
    records: dict[str, np.ndarray]
    steps: int
    wall_time_s: float
    compile_s: float
    stopped_by: str
    scene: Scene
    exact_chunks: int = 0


MAX_REGROW = 12


@dataclasses.dataclass(frozen=True)
class ChunkEnd:
    """What :func:`run`'s ``on_chunk`` hook sees at the end of each chunk it keeps.

    ``scene`` the scene (with the neighbor settings the chunk ran with), ``state`` the state at
    the chunk's end, ``records`` this chunk's records (numpy, leading record axis), ``steps``
    the steps run so far and ``max_steps`` the most this run may run, ``seconds`` the stepping
    time so far [s] (compilation excluded), ``chunk_steps`` and ``chunk_seconds`` [s] this
    chunk's, ``index`` the chunk's number (0: the first)."""

    scene: Scene
    state: State
    records: dict[str, np.ndarray]
    steps: int
    max_steps: int
    seconds: float
    chunk_steps: int
    chunk_seconds: float
    index: int


class _Keeper:
    """The bookkeeping of one member of a run: the records kept so far, chunk by chunk."""

    def __init__(self) -> None:
        self._chunks: dict[str, list[np.ndarray]] = {}

    def add(self, rec: dict[str, np.ndarray]) -> None:
        """Keep a chunk's records."""
        for key, v in rec.items():
            self._chunks.setdefault(key, []).append(v)

    def records(self) -> dict[str, np.ndarray]:
        """All records kept, each with a leading record axis."""
        return {key: np.concatenate(v) for key, v in self._chunks.items()}

    def n_records(self) -> int:
        """How many records are kept (0 before the first)."""
        return sum(len(v) for v in next(iter(self._chunks.values()), []))

    def check_stop(self, stop: Callable[[dict[str, np.ndarray]], bool] | None) -> bool:
        """Whether ``stop`` (None: never) ends the run on the records kept so far."""
        return stop is not None and bool(stop(self.records()))

    def check_guard(self, guard, rec: dict[str, np.ndarray], state=None, scene=None,
                    member: int | None = None, suffix: str = "") -> None:
        """Raise :class:`SimulationUnstable` with the energy cause (read from the records) when
        ``guard`` (None: none) finds a step in the records kept so far and the chunk ``rec``;
        the records up to that step are kept."""
        if guard is None:
            return
        before = self.records()
        joined = {key: np.concatenate([before[key], v]) if key in before else v
                  for key, v in rec.items()}
        bad = guard(joined)
        if bad is not None:
            keep = int(np.sum(np.asarray(rec["step"]) <= int(bad))) if "step" in rec else 0
            self.add({key: v[:keep] for key, v in rec.items()})
            raise SimulationUnstable(int(bad), self.records(), _cause(CAUSE_ENERGY)
                                     + ", read from the kinetic-energy records" + suffix,
                                     state=state, scene=scene, member=member)

    def raise_unstable(self, rec: dict[str, np.ndarray], bad_step: int, start_step: int,
                       every: int, cause: str, state=None, scene=None,
                       member: int | None = None) -> None:
        """Keep the records of the chunk ``rec`` (started at ``start_step``, a record every
        ``every`` steps) from before ``bad_step`` and raise :class:`SimulationUnstable` with
        the chunk's start ``state`` and ``scene``."""
        keep = max(0, (bad_step - start_step) // every)
        self.add({key: v[:keep] for key, v in rec.items()})
        raise SimulationUnstable(bad_step, self.records(), cause, state=state, scene=scene,
                                 member=member)


class _Progress:
    """A progress bar over ``total`` steps (tqdm), or nothing when ``on`` is False."""

    def __init__(self, on: bool, total: int) -> None:
        self._bar = None
        if on:
            from tqdm import tqdm
            self._bar = tqdm(total=total, unit="step", leave=False)

    def update(self, steps: int) -> None:
        if self._bar is not None:
            self._bar.update(steps)

    def close(self) -> None:
        """End the bar at the run's real end: a run stopped by its stop condition (or an
        error) before ``total`` counts to the steps it ran, as 100 %."""
        if self._bar is not None:
            self._bar.total = self._bar.n
            self._bar.refresh()
            self._bar.close()


class _Regrowth:
    """The free-contact enlargements in a row: at most :data:`MAX_REGROW` before giving up."""

    def __init__(self) -> None:
        self.count = 0

    def grow(self, detail: str = "") -> None:
        """One more enlargement; RuntimeError (``detail`` appended) past the limit."""
        self.count += 1
        if self.count > MAX_REGROW:
            raise RuntimeError(f"free-contact list still overflows after {MAX_REGROW} "
                               f"enlargements{detail}")

    def reset(self) -> None:
        """A chunk went through: the count starts again."""
        self.count = 0


def _timed(fn, params, st) -> tuple[State, dict, float]:
    """One compiled chunk run to completion: ``(state, records, seconds)``."""
    t0 = time.perf_counter()
    new, rec = fn(params, st)
    jax.block_until_ready(new)
    return new, rec, time.perf_counter() - t0


def _grown_spec(spec: nbl.NeighborSpec, overflowed: nbl.FreeContacts) -> nbl.NeighborSpec:
    """The neighbor spec with whichever buffer overflowed enlarged (jax-md's candidates, or
    the filtered free list)."""
    jaxmd_full = bool(overflowed.nbrs.did_buffer_overflow)
    list_full = int(overflowed.count) > spec.capacity
    return dataclasses.replace(
        spec, capacity=int(spec.capacity * 2) if list_full or not jaxmd_full else spec.capacity,
        extra=max(1, 2 * spec.extra) if jaxmd_full else spec.extra)


def _reallocate(scene: Scene, st: State, spec: nbl.NeighborSpec) -> tuple[Scene, State]:
    """The scene with neighbor settings ``spec`` and the free list rebuilt for them at the
    chunk's start (shear histories kept)."""
    fns = nbl.neighbor_fns(spec)
    p = st.particles
    free = nbl.allocate(spec, fns, p.ref + p.disp, p.radius, scene.params.bond_keys,
                        old=st.free)
    cfg = dataclasses.replace(scene.config, neighbors=spec)
    # the walls' candidate lists are built again for this list before the next chunk
    # (fresh_wall_contacts)
    return dataclasses.replace(scene, config=cfg, neighbor_fns=fns), st.set(free=free)


def check_time_step(scene: Scene) -> None:
    """Refuse, before any compute, a scene whose time step is above the critical step it was
    built with (a time step raised after the build would break bonds or blow up).

    Raises:
        ValueError: naming dt and the critical step [s].
    """
    dt = float(np.max(np.asarray(scene.params.dt)))
    if math.isfinite(scene.dt_crit) and dt > scene.dt_crit * (1.0 + 1e-9):
        raise ValueError(f"dt = {dt!r} s is above the scene's critical time step "
                         f"{scene.dt_crit!r} s (set after the build?); allowed (0, "
                         f"{scene.dt_crit!r}] s")


def _chunk_length(k: int, step: int, every: int, ends_every: int | None) -> int:
    """Records of the next chunk: ``k``, cut short to end at the next multiple of
    ``ends_every`` steps of the step counter (None: not cut)."""
    if not ends_every:
        return k
    return max(1, min(k, -(-(ends_every - step % ends_every) // every)))


def run(scene: Scene, n_steps: int, stop: Callable[[dict[str, np.ndarray]], bool] | None = None,
        chunk_records: int = 50, state: State | None = None, progress: bool = False,
        check_dt: bool = True, on_chunk: Callable[[ChunkEnd], str | None] | None = None,
        chunk_ends_every: int | None = None,
        guard: Callable[[dict[str, np.ndarray]], int | None] | None = None,
        edit: Callable[[Scene, State], State] | None = None) -> RunResult:
    """Run up to ``n_steps`` steps in chunks of ``chunk_records × record_every`` steps.

    ``stop(records)`` is called on the host after every chunk with all records so far and ends
    the run when it returns True. ``check_dt`` refuses a time step above the scene's critical
    one before any compute (:func:`check_time_step`; the stability tests turn it off to
    drive a scene unstable on purpose). ``on_chunk(ChunkEnd)`` is called after every chunk
    kept, before the stop rule (checkpoints, time limits); a string it returns ends the run,
    as ``stopped_by``. ``chunk_ends_every`` [steps] also ends a chunk at every multiple of it
    of the step counter, so that ``on_chunk`` sees the state there (a length other than
    ``chunk_records`` compiles once more; the records do not change, bit for bit).
    ``guard(records)`` is called on the host after every chunk with all records so far,
    this chunk's included; a step it returns makes the run unstable there with the energy
    cause, keeping the records up to that step (:func:`jaxdem.labtests.energy.energy_guard`).
    ``edit(scene, state) -> state`` is applied to the state after every chunk kept, before
    ``on_chunk`` (a test that removes particles between chunks: the scratch test's debris,
    :mod:`jaxdem.labtests.scratch`); its arrays must keep their shapes.
    """
    if check_dt:
        check_time_step(scene)
    every = scene.config.record_every
    n_records_total = max(1, n_steps // every)
    st = scene.state if state is None else state
    start_step = int(st.step)
    keeper = _Keeper()
    done = 0
    compile_s = 0.0
    t_run = 0.0
    stopped = "steps"
    regrowth = _Regrowth()
    bar = _Progress(progress, n_records_total * every)
    chunks = 0
    while done < n_records_total:
        k = _chunk_length(min(chunk_records, n_records_total - done), int(st.step), every,
                          chunk_ends_every)
        st = fresh_wall_contacts(scene.config, scene.params, st)
        fn, c_s = compiled_chunk(scene.config, k, scene.params, st)
        compile_s += c_s
        new, rec, dt = _timed(fn, scene.params, st)
        if new.free is not None and bool(new.free.overflow):
            regrowth.grow(f" (capacity {scene.config.neighbors.capacity})")
            scene, st = _reallocate(scene, st, _grown_spec(scene.config.neighbors, new.free))
            continue
        if new.walls is not None and new.walls.near is not None \
                and bool(new.walls.near.overflow):
            # a wall's candidates outgrew its list inside the chunk: redo it with room for
            # twice as many as that build found
            regrowth.grow(" (a wall's candidate list)")
            st = with_wall_contacts(scene.config, scene.params, st, wall_capacity(
                new.walls.near.count, st.particles.radius.shape[0]))
            continue
        regrowth.reset()
        t_run += dt
        rec = {key: np.asarray(v) for key, v in rec.items()}
        bad = int(new.bad_step)
        if bad >= 0:
            keeper.raise_unstable(rec, bad, int(st.step), every, _cause(new.bad_cause),
                                  state=st, scene=scene)
        keeper.check_guard(guard, rec, state=st, scene=scene)
        keeper.add(rec)
        try:
            st = new if edit is None else edit(scene, new)
        except StopRun as e:  # the edit cannot go on: the run ends here, its records kept
            st, stopped = new, str(e)
            done += k
            break
        done += k
        bar.update(k * every)
        if on_chunk is not None:
            why = on_chunk(ChunkEnd(scene=scene, state=st, records=rec, steps=done * every,
                                    max_steps=n_records_total * every, seconds=t_run,
                                    chunk_steps=k * every, chunk_seconds=dt, index=chunks))
            if why:
                stopped = str(why)
                break
        chunks += 1
        if keeper.check_stop(stop):
            stopped = "stop condition"
            break
    bar.close()
    return RunResult(state=st, records=keeper.records(), steps=int(st.step) - start_step,
                     wall_time_s=t_run, compile_s=compile_s, stopped_by=stopped, scene=scene)


def restarted(st: State, scene: Scene) -> State:
    """A first stage's final state as the start of ``scene`` (the next stage: confinement →
    loading, seating → loading): the step counter, and with it the velocity ramp, restarted;
    the particles' kinematic constraints (fixed, prescribed velocities) those of ``scene``;
    the energy ledger carried on where both stages keep one, else that of ``scene``."""
    p = scene.state.particles
    ledger = st.ledger if st.ledger is not None and scene.state.ledger is not None \
        else scene.state.ledger
    return st.set(step=jnp.zeros_like(st.step), particles=st.particles.set(
        prescribed_vel=p.prescribed_vel, fixed=p.fixed, fixed_rot=p.fixed_rot), ledger=ledger)


def load_below(fraction: float, key: str = "wall_load", wall: int = 0,
               min_peak: float = 0.0) -> Callable[[dict[str, np.ndarray]], bool]:
    """Stop condition: the load has fallen below ``fraction`` of its peak (after a peak above
    ``min_peak``)."""

    def cond(rec: dict[str, np.ndarray]) -> bool:
        load = np.abs(rec[key][:, wall]) if rec[key].ndim > 1 else np.abs(rec[key])
        peak = load.max(initial=0.0)
        return bool(peak > min_peak and load[-1] < fraction * peak)

    return cond


def stack_members(trees: list):
    """Stack equal-shaped pytrees along a new leading axis. The structure of the first is used
    for all: jax-md neighbor lists carry freshly made cell-list functions as metadata, equal
    in effect for equal specs but not equal as objects."""
    treedef = jax.tree_util.tree_structure(trees[0])
    leaves = [jax.tree_util.tree_leaves(t) for t in trees]
    if any(len(lv) != len(leaves[0]) for lv in leaves):
        raise ValueError("batch members have different state layouts")
    return treedef.unflatten([_stack_leaf(xs) for xs in zip(*leaves, strict=True)])


def _strong(x) -> bool:
    """Whether ``x`` is an array of a fixed dtype (a weakly typed one, or a Python number,
    promotes differently and is left to JAX)."""
    return isinstance(x, (np.ndarray, jax.Array)) and not getattr(x, "weak_type", False)


def _stack_leaf(xs: tuple):
    """``jnp.stack(xs)``, made on the host for arrays of fixed dtype: one eager XLA program
    per leaf shape is what a batch's set-up spent most of its time compiling
    (docs/engine_notes.md, "Time to the answer")."""
    if all(_strong(x) for x in xs):
        return jnp.asarray(np.stack([np.asarray(x) for x in xs]))
    return jnp.stack(xs)


def _member(tree, b: int):
    """Member ``b`` of a stacked pytree (taken on the host, as :func:`_stack_leaf`)."""
    return jax.tree_util.tree_map(
        lambda x: jnp.asarray(np.asarray(x)[b]) if isinstance(x, jax.Array) and _strong(x)
        else x[b], tree)


def _place(tree, devices: int):
    """Shard a stacked pytree's leading member axis over ``devices`` devices (a 1-D mesh with
    ``AxisType.Auto``, so XLA propagates the sharding through the vmapped chunk); left as it
    is when ``devices`` is 1 or does not divide the batch."""
    if devices <= 1:
        return tree
    size = jax.tree_util.tree_leaves(tree)[0].shape[0]
    if size % devices:
        return tree
    from jax.sharding import NamedSharding, PartitionSpec

    return jax.device_put(tree, NamedSharding(member_mesh(devices), PartitionSpec("member")))


def union_spec(specs: list[nbl.NeighborSpec]) -> nbl.NeighborSpec:
    """One neighbor spec serving every member: the union of their cell boxes, the largest
    cutoff, capacity and extra slots, the smallest skin."""
    lo = np.min([sp.origin for sp in specs], 0)
    hi = np.max([np.add(sp.origin, sp.box) for sp in specs], 0)
    return nbl.NeighborSpec(skin=min(sp.skin for sp in specs),
                            cutoff=max(sp.cutoff for sp in specs),
                            origin=tuple(lo.tolist()), box=tuple((hi - lo).tolist()),
                            capacity=max(sp.capacity for sp in specs),
                            extra=max(sp.extra for sp in specs))


def share_neighbors(scenes: list[Scene], states: list[State], spec: nbl.NeighborSpec
                    ) -> tuple[list[Scene], list[State]]:
    """Free-contact lists of one shape for members of different packings: one spec, the
    jax-md buffers of the member that needs the most, updated (not allocated) for the
    others; enlarged until no member overflows. Shear histories are kept."""
    fns = nbl.neighbor_fns(spec)
    origin = jnp.asarray(spec.origin)
    xs = [st.particles.ref + st.particles.disp for st in states]
    for _ in range(MAX_REGROW):
        allocs = [nbl.jaxmd_list(spec, fns, x - origin.astype(x.dtype)) for x in xs]
        template = max(allocs, key=lambda nb: (nb.idx.shape[-1], nb.cell_list_capacity or 0))
        frees = [nbl.allocate(spec, fns, x, st.particles.radius, sc.params.bond_keys,
                              old=st.free, template=template)
                 for sc, st, x in zip(scenes, states, xs, strict=True)]
        need = max(int(f.count) for f in frees)
        if any(bool(f.nbrs.did_buffer_overflow) for f in frees):
            spec = dataclasses.replace(spec, extra=max(1, 2 * spec.extra))
        elif need > spec.capacity:
            spec = dataclasses.replace(spec, capacity=2 * need)
        else:
            break
        fns = nbl.neighbor_fns(spec)
    else:
        raise RuntimeError(f"free-contact lists still overflow after {MAX_REGROW} enlargements")
    cfg = dataclasses.replace(scenes[0].config, neighbors=spec)
    scenes = [dataclasses.replace(sc, config=cfg, neighbor_fns=fns) for sc in scenes]
    states = [st.set(free=f) for st, f in zip(states, frees, strict=True)]
    near = [st.walls.near for st in states if st.walls is not None and st.walls.near is not None]
    if len(near) == len(states):  # the members' wall lists made one size
        slots = max(nr.idx.shape[1] for nr in near)
        states = [with_wall_contacts(cfg, sc.params, st, slots)
                  for sc, st in zip(scenes, states, strict=True)]
    return scenes, states


def _layout(tree) -> tuple:
    return (jax.tree_util.tree_structure(tree),
            tuple(np.shape(x) for x in jax.tree_util.tree_leaves(tree)))


def _batch_members(scenes: list[Scene], states: list[State] | None
                   ) -> tuple[list[Scene], list[State], Config]:
    """The members of a batch checked for one configuration and one set of array shapes,
    given free-contact lists of one shape where their neighbor settings or layouts differ
    (:func:`share_neighbors`): ``(scenes, states, config)``."""
    cfg = scenes[0].config
    for b, sc in enumerate(scenes):
        if dataclasses.replace(sc.config, neighbors=cfg.neighbors) != cfg:
            raise ValueError(f"scene {b} has another configuration than scene 0; a batch "
                             "shares one (same walls, records, softening branch)")
    sts = [sc.state for sc in scenes] if states is None else list(states)
    if cfg.neighbors is not None and (
            any(sc.config.neighbors != cfg.neighbors for sc in scenes)
            or any(_layout(st) != _layout(sts[0]) for st in sts)):
        scenes, sts = share_neighbors(scenes, sts,
                                      union_spec([sc.config.neighbors for sc in scenes]))
        cfg = scenes[0].config
    for b, (sc, st_b) in enumerate(zip(scenes, sts, strict=True)):
        if _layout((sc.params, st_b)) != _layout((scenes[0].params, sts[0])):
            raise ValueError(f"scene {b} has other array shapes than scene 0 (particle or "
                             "bond counts differ): pad the members to one size")
    return scenes, sts, cfg


def _regrown(scenes: list[Scene], live: list[int], cfg: Config, st: State, overflowed,
             devices: int) -> tuple[Config, State]:
    """Every stacked member's free-contact list enlarged after an overflow (in any member) at
    the chunk's start ``st``; ``scenes`` updated in place: ``(config, stacked state)``."""
    grown = [_grown_spec(cfg.neighbors, _member(overflowed, i)) for i in range(len(live))]
    spec = dataclasses.replace(cfg.neighbors,
                               capacity=max(g.capacity for g in grown),
                               extra=max(g.extra for g in grown))
    members, states_b = share_neighbors([scenes[b] for b in live],
                                        [_member(st, i) for i in range(len(live))],
                                        spec)
    for b, sc in zip(live, members, strict=True):
        scenes[b] = sc
    return members[0].config, _place(stack_members(states_b), devices)


@functools.lru_cache(maxsize=16)
def _batch_wall_builder(cfg: Config, capacity: int):
    return jax.jit(jax.vmap(lambda prm, st: with_wall_contacts(cfg, prm, st, capacity)))


def _fresh_batch_walls(cfg: Config, params: Params, st: State,
                       capacity: int | None = None) -> State:
    """The stacked ``st`` with every member's wall candidate lists built again (``capacity``
    slots; None: as many as now) when ``capacity`` is given, or when some member's lists
    were made for another free-contact list or overflowed (:func:`fresh_wall_contacts`, for
    a batch); ``st`` itself otherwise, or when the walls carry no lists."""
    near = None if st.walls is None else st.walls.near
    if near is None or cfg.neighbors is None:
        return st
    if capacity is None:
        if np.array_equal(np.asarray(near.build), np.asarray(st.free.n_builds)) and not \
                np.any(np.asarray(near.overflow)):
            return st
        capacity = int(near.idx.shape[-1])
    return _batch_wall_builder(cfg, int(capacity))(params, st)


def run_batch(scenes: list[Scene], n_steps: int,
              stops: list[Callable[[dict[str, np.ndarray]], bool] | None] | None = None,
              chunk_records: int = 50, states: list[State] | None = None,
              progress: bool = False, compact: bool = True,
              devices: int = 1, check_dt: bool = True, on_chunk=None,
              chunk_ends_every: int | None = None,
              guards: list | None = None, edit=None) -> list[RunResult]:
    """Run scenes that share one configuration and array shapes as one batched (``vmap``)
    program: members differing in β, bond strengths, seed or packing (of equal particle and
    bond counts; pad otherwise) compile once together.

    Members of different packings get one neighbor setting and free-contact lists of one
    shape (:func:`share_neighbors`). Each member's ``stops[b]`` is checked on the host after
    every chunk; a stopped member's records end at the chunk where it stopped. With
    ``compact``, finished members stop costing work: once the members still running fit in
    half the batch, the batch is re-stacked with them only (one compilation per halving, at
    most log₂ B), and a last member runs on the plain path. A free-contact overflow in any
    member enlarges every member's list and redoes the chunk; a member that goes unstable
    raises :class:`SimulationUnstable`. A batch of one takes the plain path (:func:`run`),
    which is faster than ``vmap``. With ``devices`` > 1 the member axis is sharded over that
    many local devices (:func:`_place`) whenever they divide the members stacked; a batch of
    exactly one member per device runs each member's serial chunk on its device
    (:func:`jaxdem.engine.chunks.per_device_chunk_fn`: no ``vmap``, each member's records
    those of its lone run).
    ``on_chunk`` and ``chunk_ends_every`` (:func:`run`) apply to a batch of one only;
    ``guards[b]`` is member b's ``guard`` (:func:`run`). ``edit`` (:func:`run`: one for every
    member, or a list of one per member, None where a member has none) is applied after
    every chunk to each running member's state with that member's scene, before its stop
    rule, as :func:`run` does; the batch is re-stacked only when an edit changed a state
    (it returns a new one).
    """
    if check_dt:
        for sc in scenes:
            check_time_step(sc)
    if (on_chunk is not None or chunk_ends_every) and len(scenes) != 1:
        raise ValueError(f"run_batch: on_chunk and chunk_ends_every apply to a batch of "
                         f"one member, not {len(scenes)}")
    edits = _member_edits(edit, len(scenes))
    if len(scenes) == 1:
        return [run(scenes[0], n_steps, stop=None if stops is None else stops[0],
                    chunk_records=chunk_records, state=None if states is None else states[0],
                    progress=progress, check_dt=False, on_chunk=on_chunk,
                    chunk_ends_every=chunk_ends_every,
                    guard=None if guards is None else guards[0], edit=edits[0])]
    scenes, sts, cfg = _batch_members(scenes, states)
    stops = stops or [None] * len(scenes)
    guards = guards or [None] * len(scenes)
    every = cfg.record_every
    n_records_total = max(1, n_steps // every)
    final: list[State | None] = [None] * len(scenes)
    keepers = [_Keeper() for _ in scenes]
    active = np.ones(len(scenes), bool)
    stopped_by = ["steps"] * len(scenes)
    live = list(range(len(scenes)))  # the members stacked in the batch now
    params = _place(stack_members([sc.params for sc in scenes]), devices)
    st = _place(stack_members(sts), devices)
    done, compile_s, t_run, exact_chunks = 0, 0.0, 0.0, 0
    regrowth = _Regrowth()
    bar = _Progress(progress, n_records_total * every)
    while done < n_records_total and active.any():
        running = [b for b in live if active[b]]
        if compact and len(running) <= len(live) // 2:
            pos = [live.index(b) for b in running]
            params = _place(stack_members([_member(params, i) for i in pos]), devices)
            st = _place(stack_members([_member(st, i) for i in pos]), devices)
            live = running
        if compact and len(live) == 1:  # the last member: the plain path is faster
            b = live[0]
            scenes[b] = dataclasses.replace(scenes[b], config=cfg)
            try:
                res = run(scenes[b], (n_records_total - done) * every,
                          stop=_continued(stops[b], keepers[b]), chunk_records=chunk_records,
                          state=_member(st, 0), check_dt=False,
                          guard=_continued(guards[b], keepers[b]), edit=edits[b])
            except SimulationUnstable as e:  # the records kept before this path, then its
                e.records = {key: np.concatenate([keepers[b].records()[key], v])
                             for key, v in e.records.items()} if keepers[b].n_records() \
                    else e.records
                e.member = b
                raise
            keepers[b].add(res.records)
            compile_s += res.compile_s
            t_run += res.wall_time_s
            stopped_by[b] = res.stopped_by
            final[b] = res.state
            scenes[b] = res.scene
            active[b] = False
            break
        k = min(chunk_records, n_records_total - done)
        st = _fresh_batch_walls(cfg, params, st)
        # one member per device: each device runs the serial (exact) chunk on its member
        per_device = devices if devices > 1 and len(live) == devices else 0
        fn, c_s = compiled_chunk(cfg, k, params, st, batched=True, per_device=per_device)
        compile_s += c_s
        new, rec, dt = _timed(fn, params, st)
        if not per_device and new.free is not None \
                and bool(np.any(np.asarray(new.free.stale))):
            # a member outran its list within a block: redo the chunk exactly
            fn, c_s = compiled_chunk(cfg, k, params, st, batched=True, exact=True)
            compile_s += c_s
            new, rec, dt = _timed(fn, params, st)
            exact_chunks += 1
        if new.free is not None and bool(np.any(np.asarray(new.free.overflow))):
            regrowth.grow()
            cfg, st = _regrown(scenes, live, cfg, st, new.free, devices)
            continue
        if new.walls is not None and new.walls.near is not None \
                and bool(np.any(np.asarray(new.walls.near.overflow))):
            # a member's wall outgrew its list inside the chunk: every member's lists made
            # again at the chunk's start, with room for twice the most candidates found
            regrowth.grow(" (a wall's candidate list)")
            st = _fresh_batch_walls(cfg, params, st, wall_capacity(
                np.asarray(new.walls.near.count), st.particles.radius.shape[-1]))
            continue
        regrowth.reset()
        t_run += dt
        rec = {key: np.asarray(v) for key, v in rec.items()}
        bad = np.asarray(new.bad_step)
        for i, b in enumerate(live):
            if active[b] and bad[i] >= 0:
                keepers[b].raise_unstable(
                    {key: v[i] for key, v in rec.items()}, int(bad[i]),
                    int(np.asarray(st.step)[i]), every,
                    f"{_cause(np.asarray(new.bad_cause)[i])} in batch member {b}",
                    state=_member(st, i), scene=scenes[b], member=b)
        for i, b in enumerate(live):
            if active[b]:
                keepers[b].check_guard(guards[b], {key: v[i] for key, v in rec.items()},
                                       state=_member(st, i), scene=scenes[b], member=b,
                                       suffix=f" in batch member {b}")
        new, halted = _edited(new, live, active, edits, scenes, devices)
        for i, b in enumerate(live):
            if b in halted:  # its edit ended it (StopRun): this chunk's records kept
                keepers[b].add({key: v[i] for key, v in rec.items()})
                active[b] = False
                stopped_by[b] = halted[b]
                final[b] = _member(new, i)
        for i, b in enumerate(live):
            if not active[b]:
                continue
            keepers[b].add({key: v[i] for key, v in rec.items()})
            if keepers[b].check_stop(stops[b]):
                active[b] = False
                stopped_by[b] = "stop condition"
                final[b] = _member(new, i)
        st = new
        done += k
        bar.update(k * every)
    bar.close()
    out = []
    for b, sc in enumerate(scenes):
        if final[b] is None:
            final[b] = _member(st, live.index(b))
        out.append(RunResult(state=final[b], records=keepers[b].records(),
                             steps=keepers[b].n_records() * every, wall_time_s=t_run,
                             compile_s=compile_s, stopped_by=stopped_by[b], scene=sc,
                             exact_chunks=exact_chunks))
    return out


def _member_edits(edit, n: int) -> list:
    """``run_batch``'s ``edit`` as one entry per member (each a callable or None)."""
    if edit is None or callable(edit):
        return [edit] * n
    edits = list(edit)
    if len(edits) != n or not all(e is None or callable(e) for e in edits):
        raise ValueError(f"run_batch: edit must be a callable or a list of {n} (one per "
                         f"member, each a callable or None), got {edit!r}")
    return edits


def _edited(st: State, live: list[int], active: np.ndarray, edits: list, scenes: list[Scene],
            devices: int) -> tuple[State, dict[int, str]]:
    """The batched state after each running member's edit (``run_batch``), re-stacked (and
    sharded again) only when an edit returned a new state, and the members whose edit
    ended their run (:class:`StopRun`: member → its message; their state left unedited)."""
    if all(edits[b] is None or not active[b] for b in live):
        return st, {}
    members = [_member(st, i) for i in range(len(live))]
    changed = False
    halted = {}
    for i, b in enumerate(live):
        if active[b] and edits[b] is not None:
            try:
                out = edits[b](scenes[b], members[i])
            except StopRun as e:
                halted[b] = str(e)
                continue
            changed |= out is not members[i]
            members[i] = out
    return (_place(stack_members(members), devices) if changed else st), halted


def _continued(stop, keeper: _Keeper):
    """A stop condition that sees the records kept before (by ``keeper``) as well as the new
    ones."""
    if stop is None:
        return None
    before = keeper.records()

    def cond(rec: dict[str, np.ndarray]) -> bool:
        return stop({key: np.concatenate([before[key], v]) if key in before else v
                     for key, v in rec.items()})

    return cond


# The former private names, kept until every caller uses the public ones.
_stack = stack_members
_share_neighbors = share_neighbors
_union_spec = union_spec
