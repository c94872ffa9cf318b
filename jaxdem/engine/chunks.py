"""The jitted chunks of the time loop: ``n_records × record_every`` steps as one compiled
program, serial (:func:`chunk_fn`) or over a leading member axis (:func:`batched_chunk_fn`,
:func:`exact_batched_chunk_fn`), and their ahead-of-time compilation cache
(:func:`compiled_chunk`). The host loops over chunks are :mod:`jaxdem.engine.loop`.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable

import jax
import jax.numpy as jnp

from jaxdem.common.struct import materialize_token
from jaxdem.engine.records import make_record_fn
from jaxdem.engine.state import Config, Params, State
from jaxdem.engine.step import make_rebuild, make_step, rebuild_due, rebuild_lists
from jaxdem.physics import neighbors as nbl
from jaxdem.physics.walls import wall_moved


@functools.lru_cache(maxsize=64)
def chunk_fn(cfg: Config, n_records: int, wall_list: bool = True
             ) -> Callable[[Params, State], tuple[State, dict]]:
    """Jitted ``(params, state) -> (state, records)`` running ``n_records × record_every``
    steps: a ``lax.scan`` over records of a ``fori_loop`` over steps; ``wall_list`` as for
    :func:`jaxdem.engine.step.make_step`."""
    record = make_record_fn(cfg)
    every = cfg.record_every
    if cfg.neighbors is None:
        step = make_step(cfg)

        def block(prm: Params, s: State) -> State:
            return jax.lax.fori_loop(0, every, lambda _, s: step(prm, s), s)
    else:
        # The rebuild test is not a conditional inside every step: steps run in an inner
        # while loop that stops as soon as a rebuild is due; the outer loop rebuilds (once)
        # and resumes, until the block's steps are done.
        step = make_step(cfg, rebuild=False, wall_list=wall_list)
        rebuild = make_rebuild(cfg)

        def block(prm: Params, s: State) -> State:
            def inner_body(c):
                s, k, _ = c
                s = step(prm, s)
                return s, k + 1, rebuild_due(cfg, s)

            def outer_body(c):
                s, k = c
                s = rebuild(prm, s)
                s, k, _ = jax.lax.while_loop(lambda c: (c[1] < every) & ~c[2], inner_body,
                                             (s, k, jnp.asarray(False)))
                return s, k

            s, _ = jax.lax.while_loop(lambda c: c[1] < every, outer_body,
                                      (s, jnp.asarray(0, jnp.int32)))
            return s

    def run(prm: Params, st: State):
        def body(s: State, _):
            s = block(prm, s)
            return s, record(prm, s)

        return jax.lax.scan(body, st, None, length=n_records)

    return jax.jit(run)


_COMPILED: dict = {}


def compiled_chunk(cfg: Config, n_records: int, prm: Params, st: State,
                   batched: bool = False, exact: bool = False, per_device: int = 0):
    """Ahead-of-time compiled chunk for these shapes (``batched``: the chunk of
    :func:`batched_chunk_fn`, or with ``exact`` of :func:`exact_batched_chunk_fn`, over
    stacked params and states; ``per_device`` > 0: that of :func:`per_device_chunk_fn` over
    that many devices, one member each), cached; returns (fn, compile seconds)."""
    leaves = jax.tree_util.tree_leaves((prm, st))
    sharding = getattr(leaves[0], "sharding", None)  # a batch sharded over devices
    sig = (batched, exact, per_device, cfg, n_records,
           jax.tree_util.tree_structure((prm, st)), tuple((a.shape, a.dtype) for a in leaves),
           1 if sharding is None else len(sharding.device_set))
    if sig in _COMPILED:
        return _COMPILED[sig], 0.0
    t0 = time.perf_counter()
    jitted = (per_device_chunk_fn(cfg, n_records, per_device) if per_device else
              chunk_fn(cfg, n_records) if not batched else exact_batched_chunk_fn(
                  cfg, n_records) if exact else batched_chunk_fn(cfg, n_records))
    fn = jitted.lower(prm, st).compile()
    _COMPILED[sig] = fn
    return fn, time.perf_counter() - t0


# dropped with the lru caches by jaxdem.common.compiled.release_compiled_programs
compiled_chunk.cache_clear = _COMPILED.clear


def member_mesh(devices: int):
    """The 1-D mesh ``("member",)`` over the first ``devices`` local devices (``AxisType.Auto``,
    so XLA propagates a member-axis sharding through a vmapped chunk)."""
    from jax.sharding import AxisType

    return jax.make_mesh((devices,), ("member",), axis_types=(AxisType.Auto,),
                         devices=jax.local_devices()[:devices])


@functools.lru_cache(maxsize=32)
def per_device_chunk_fn(cfg: Config, n_records: int, devices: int):
    """The serial chunk of :func:`chunk_fn` on each of ``devices`` devices, one member per
    device (``shard_map`` over the leading member axis of stacked params and states, of
    length ``devices``): each member runs its own exact loop, its lists rebuilt the step they
    are due, as alone, with no ``vmap`` and no loop control shared between members. On a
    CPU this is faster than the ``vmap``ped chunk of :func:`batched_chunk_fn` sharded the
    same way (docs/engine_notes.md, "Where a map's time goes"). Records are [member, record,
    ...]."""
    from jax.sharding import PartitionSpec

    plain = chunk_fn(cfg, n_records)

    def one(prm: Params, st: State):
        new, rec = plain(*jax.tree_util.tree_map(lambda x: x[0], (prm, st)))
        return jax.tree_util.tree_map(lambda x: x[None], (new, rec))

    spec = PartitionSpec("member")
    return jax.jit(jax.shard_map(one, mesh=member_mesh(devices), in_specs=(spec, spec),
                                 out_specs=spec, check_vma=False))


def _member_axes(prm: Params):
    return jax.tree_util.tree_map(lambda _: 0, prm)


@functools.lru_cache(maxsize=32)
def exact_batched_chunk_fn(cfg: Config, n_records: int):
    """The chunk of :func:`chunk_fn` mapped whole over a leading batch axis: exact (every
    member rebuilds its list the step it is due) but slow on a CPU, where the per-member
    loop conditions become selects over the whole state (docs/engine_notes.md, chunks). The
    fallback of :func:`batched_chunk_fn`."""
    return jax.jit(jax.vmap(chunk_fn(cfg, n_records, wall_list=False)))


@functools.lru_cache(maxsize=32)
def batched_chunk_fn(cfg: Config, n_records: int):
    """The chunk over a leading member axis, with scalar loop control: the steps of a block
    (``record_every`` steps) are a plain loop of the ``vmap``ped step; the free-contact lists,
    and the walls' candidate lists where the state has them, are rebuilt at block starts for
    the members whose particles or walls moved more than a quarter of the skin since their
    last build. A member that moves more than half the skin within a block (the lists'
    validity, :func:`jaxdem.engine.step.wall_skin`) is flagged ``stale`` and the host redoes
    the chunk with :func:`exact_batched_chunk_fn`. Records are [member, record, ...]."""
    if cfg.neighbors is None:
        return jax.jit(jax.vmap(chunk_fn(cfg, n_records)))
    spec = cfg.neighbors
    every = cfg.record_every
    record = make_record_fn(cfg)
    step = make_step(cfg, rebuild=False)  # the walls on their candidates, where listed

    def each(f):
        return lambda prm, s: jax.vmap(f, in_axes=(_member_axes(prm), 0))(prm, s)

    vstep = each(step)
    vrecord = each(record)

    def moved2(prm, s: State):
        """The squared most a particle or (with lists) a wall moved since the last build."""
        m = nbl.moved2(s.free, s.particles.ref + s.particles.disp)
        if s.walls is not None and s.walls.near is not None:
            m = jnp.maximum(m, wall_moved(s.walls) ** 2)
        return m

    vmoved = each(moved2)
    vrebuild = each(lambda prm, s: rebuild_lists(cfg, prm, s))

    def block(prm: Params, s: State) -> State:
        need = vmoved(prm, s) > (0.25 * spec.skin) ** 2

        def rebuild_some(s: State) -> State:
            r = vrebuild(prm, s)

            def pick(a, b):
                return jnp.where(need.reshape((-1,) + (1,) * (a.ndim - 1)), a, b)

            walls = s.walls if s.walls is None or s.walls.near is None else \
                jax.tree_util.tree_map(pick, r.walls, s.walls)
            return s.set(free=jax.tree_util.tree_map(pick, r.free, s.free), walls=walls)

        s = jax.lax.cond(jnp.any(need), rebuild_some, lambda s: s, s)

        def body(_, c):
            s, worst = c
            s = vstep(prm, s)
            return s, jnp.maximum(worst, vmoved(prm, s))

        zero = jnp.zeros_like(need, s.particles.ref.dtype)
        # the step's materialised values stay materialised under vmap: their conditional
        # is taken on a token computed outside it (docs/engine_notes.md, chunks)
        with materialize_token(jnp.max(prm.dt) > 0):
            s, worst = jax.lax.fori_loop(0, every, body, (s, zero))
        stale = worst > (0.5 * spec.skin) ** 2
        return s.set(free=s.free.set(stale=s.free.stale | stale))

    def run(prm: Params, st: State):
        def body(s: State, _):
            s = block(prm, s)
            return s, vrecord(prm, s)

        st, rec = jax.lax.scan(body, st, None, length=n_records)
        return st, jax.tree_util.tree_map(lambda x: jnp.swapaxes(x, 0, 1), rec)

    return jax.jit(run)
