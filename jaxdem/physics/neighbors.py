"""Free (unbonded) point contacts found through a jax-md neighbor list.

Bonded pairs carry their own point contact (see :mod:`jaxdem.physics.bonds`), so this list
holds only pairs that are *not* bonded and whose gap is below the skin at the last build. It
is rebuilt only when some particle has moved more than half the skin since that build. The
list has a fixed capacity; when the candidates outgrow it (or jax-md's own buffer overflows)
the ``overflow`` flag is set inside ``jit`` and the host loop reallocates and redoes the
chunk, so no contact is ever dropped silently. Shear histories follow their pair across rebuilds.

``import jax_md`` costs seconds; it is imported only by scenes that have free contacts.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxdem.common.struct import pytree


@pytree
class FreeContacts:
    """``pairs`` [c, 2] int32 (padded with n), ``shear`` (k arrays [c]) shear force on the second
    particle in the tangent basis (k = 1 in 2D, 3 in 3D), ``nbrs`` the jax-md neighbor list,
    ``ref_position`` [n, d] positions at the last build, ``count`` pairs found at the last
    build, ``overflow`` set when a build did not fit, ``n_builds`` builds so far, ``stale``
    set when a batched block ran past the list's validity (see
    :func:`jaxdem.engine.chunks.batched_chunk_fn`)."""

    pairs: Array
    shear: Array
    nbrs: object
    ref_position: Array
    count: Array
    overflow: Array
    n_builds: Array
    stale: Array


@dataclasses.dataclass(frozen=True)
class NeighborSpec:
    """Static neighbor-search settings: ``skin`` [m], jax-md ``cutoff`` = 2 r_max [m], the
    ``box`` origin and size used to place particles into cells, ``capacity`` of the free list,
    ``extra`` candidate slots per particle added to jax-md's own buffers (grown when they
    overflow), and the rebuild test: the list is rebuilt once some particle has moved more
    than ``rebuild_at`` × ``skin`` since the last build. 0.5 (default) is exact: no pair
    outside the list can touch before the rebuild; above 0.5 a pair closing from both sides
    can touch unseen until then. The batched chunks of :mod:`jaxdem.engine.chunks` keep their own
    tests (rebuild past a quarter of the skin, redo past half) whatever ``rebuild_at``."""

    skin: float
    cutoff: float
    origin: tuple[float, ...]
    box: tuple[float, ...]
    capacity: int
    extra: int = 0
    rebuild_at: float = 0.5


_MULTIPLIER = 1.5  # jax-md's capacity_multiplier


def neighbor_fns(spec: NeighborSpec):
    """jax-md ``(allocate, update)`` for free space and an ordered (i < j) sparse list; one
    pair of functions per box, cutoff and skin (what they depend on; not the capacities), so
    that scenes of equal geometry share them (and batch) and a list keeps its functions when
    its capacity grows."""
    return _jaxmd_fns(spec.box, spec.cutoff, spec.skin)


@functools.cache  # never evicted: a list's functions are part of its pytree structure
def _jaxmd_fns(box: tuple[float, ...], cutoff: float, skin: float):
    from jax_md import partition, space

    disp, _ = space.free()
    with jax.ensure_compile_time_eval():  # its constants concrete, even if made in a trace
        return partition.neighbor_list(disp, jnp.asarray(box), cutoff, dr_threshold=skin,
                                       capacity_multiplier=_MULTIPLIER,
                                       format=partition.OrderedSparse)


_CELL_FNS: dict = {}


def _cell_fns(spec: NeighborSpec):
    """One jax-md cell-list function object per (box, cell size = cutoff + skin): jax-md makes
    a new one at every allocation, and as static metadata it would make every scene's state
    a new pytree structure (a recompilation per scene, and no batching across scenes)."""
    from jax_md import partition

    key = (spec.box, spec.cutoff + spec.skin)
    if key not in _CELL_FNS:
        box, cut = _jaxmd_box_and_cell(spec)
        _CELL_FNS[key] = partition.cell_list(box, cut, _MULTIPLIER)
    return _CELL_FNS[key]


def _jaxmd_box_and_cell(spec: NeighborSpec) -> tuple[np.ndarray, float]:
    """The box [d] and smallest cell size jax-md's neighbor_list uses: the box cast to
    float32, the cell the cutoff plus the skin (its ``r_cutoff + dr_threshold``, a Python
    float: the cell arithmetic on the float32 box stays float32, as in jax-md)."""
    return np.asarray(spec.box, np.float32), float(spec.cutoff) + float(spec.skin)


def _canonical(spec: NeighborSpec, nbrs):
    """The jax-md list with the spec's one cell-list function object (:func:`_cell_fns`) and
    ``neighbor_fns(spec).update`` as its update function (jax-md's allocation stores an
    inner function instead; the two do the same), so that lists of one spec share one
    pytree structure. The functions depend on the spec only; capacities travel separately."""
    if nbrs.cell_list_fn is None:  # jax-md found the box too small for cells
        return dataclasses.replace(nbrs, update_fn=neighbor_fns(spec).update)
    return dataclasses.replace(nbrs, cell_list_fn=_cell_fns(spec),
                               update_fn=neighbor_fns(spec).update,
                               cell_size=float(nbrs.cell_size))


@functools.lru_cache(maxsize=64)
def _cell_filling(box: tuple[float, ...], cell_size: tuple[float, ...], dtype: str):
    """Compiled: the most particles in one cell (jax-md's count_cell_filling), the box
    float32 and the cell size of ``dtype``, shaped (1, d) as jax-md's cell_list has them."""
    from jax_md import partition

    b = np.reshape(np.asarray(box, np.float32), (1, -1))
    c = np.reshape(np.asarray(cell_size, dtype), (1, -1))
    return jax.jit(lambda x: jnp.max(partition.count_cell_filling(x, b, c)))


def _geometry(spec: NeighborSpec) -> NeighborSpec:
    """The spec with only what jax-md's functions depend on (box, cutoff, skin) kept: its
    origin, capacity, extra slots and rebuild test set to fixed values, so that a compiled
    program keyed on it is shared by every list of one geometry."""
    return NeighborSpec(skin=spec.skin, cutoff=spec.cutoff, origin=(), box=spec.box,
                        capacity=0)


@functools.partial(jax.jit, static_argnames=("spec", "cell_capacity"))
def _empty_list(shifted: Array, spec: NeighborSpec, cell_capacity: int):
    """A jax-md list with every candidate slot (3^d cells of ``cell_capacity`` per particle)
    empty and its reference at infinity, so that an update rebuilds it whole; ``spec`` is
    static, given as :func:`_geometry` has it (one compile per geometry and capacity)."""
    from jax_md import partition

    n, d = shifted.shape
    slots = n * 3**d * cell_capacity
    return partition.NeighborList(
        jnp.full((2, slots), n, jnp.int32), jnp.full_like(shifted, jnp.inf),
        partition.PartitionError(jnp.zeros((), jnp.uint8)), cell_capacity, slots,
        partition.OrderedSparse, _jaxmd_box_and_cell(spec)[1], _cell_fns(spec),
        neighbor_fns(spec).update)


@functools.partial(jax.jit, static_argnames=("n",))
def _occupancy(idx: Array, n: int) -> tuple[Array, Array]:
    """The first empty slot (index ``n``) of a jax-md sparse list, which packs its pairs
    first, and whether every slot but the last holds a pair (jax-md may leave a stray pair
    in the last slot)."""
    head = idx[0, :-1]
    return jnp.argmax(head >= n), jnp.all(head < n)


@functools.partial(jax.jit, static_argnames=("k",))
def _head(idx: Array, k: int) -> Array:
    return idx[:, :k]


def jaxmd_list(spec: NeighborSpec, fns, shifted: Array):
    """jax-md's allocation of the list at ``shifted`` [n, d] (positions less the spec's
    origin), the same buffers and pairs as ``fns.allocate(shifted, extra_capacity=
    spec.extra)`` but in a few compiled programs instead of some fifty operations each
    compiled on its own for every new n (over a second per scene): the cell capacity
    from the fullest cell, then all candidate slots (jax-md's update of an empty list), then
    the slots cut to jax-md's ``int(occupancy × 1.5 + n × extra)``. Boxes too small for
    cells use jax-md's own allocation."""
    from jax_md import partition

    n, d = shifted.shape
    box, cut = _jaxmd_box_and_cell(spec)
    if not bool(np.all(cut < box / 3.0)):
        return _canonical(spec, fns.allocate(shifted, extra_capacity=spec.extra))
    # jax-md's _estimate_cell_capacity, on the cell size its cell list uses
    cell_size = np.asarray(partition._cell_dimensions(d, box.reshape(1, -1), cut)[1])
    fullest = int(_cell_filling(tuple(box.tolist()), tuple(cell_size.ravel().tolist()),
                                str(cell_size.dtype))(shifted))
    cell_capacity = int(fullest * _MULTIPLIER) + spec.extra
    # jax-md's update, called here, not inside a jit of ours: traced inside one first, its
    # closed-over constants went missing from the chunks compiled later (JAX 0.10.2:
    # "Computation compiled for 87 inputs but called with 78"); its functions are made
    # outside the trace of the empty list, too
    _cell_fns(spec), neighbor_fns(spec)
    nbrs = _empty_list(shifted, _geometry(spec), cell_capacity).update(shifted)
    occupancy, full = _occupancy(nbrs.idx, n)
    if bool(full):  # every slot a pair: cannot tell jax-md's occupancy here
        return _canonical(spec, fns.allocate(shifted, extra_capacity=spec.extra))
    slots = nbrs.idx.shape[-1]
    keep = min(int(int(occupancy) * _MULTIPLIER + n * spec.extra), slots, n * (n - 1) // 2)
    return dataclasses.replace(nbrs, idx=_head(nbrs.idx, keep), max_occupancy=keep)


def bond_keys(i: np.ndarray, j: np.ndarray, n: int) -> np.ndarray:
    """Sorted keys min·n + max of the bonded pairs (with a sentinel so the array is never
    empty)."""
    keys = np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j)
    return np.sort(np.append(keys, np.iinfo(np.int64).max))


def _filter(x: Array, radius: Array, cand_i: Array, cand_j: Array, keys: Array, skin: float,
            capacity: int, old: FreeContacts | None) -> tuple[Array, Array, Array]:
    n = x.shape[0]
    ok = (cand_i < n) & (cand_j < n)
    ci = jnp.where(ok, cand_i, 0)
    cj = jnp.where(ok, cand_j, 0)
    a = jnp.minimum(ci, cj)
    b = jnp.maximum(ci, cj)
    dx = x[b] - x[a]
    gap = jnp.sqrt(jnp.sum(dx * dx, -1)) - radius[a] - radius[b]
    key = a.astype(jnp.int64) * n + b
    pos = jnp.searchsorted(keys, key)
    bonded = keys[jnp.clip(pos, 0, keys.shape[0] - 1)] == key
    valid = ok & (gap < skin) & ~bonded
    count = jnp.sum(valid)
    slot = jnp.where(valid, jnp.cumsum(valid) - 1, capacity)
    pairs = jnp.full((capacity, 2), n, jnp.int32)
    pairs = pairs.at[slot].set(jnp.stack([a, b], -1).astype(jnp.int32), mode="drop")
    k = 1 if x.shape[1] == 2 else 3
    if old is None:
        return pairs, (jnp.zeros((capacity,), x.dtype),) * k, count
    # carry each pair's shear history to its new slot
    oi, oj = old.pairs[:, 0], old.pairs[:, 1]
    okey = jnp.where(oi < n, oi.astype(jnp.int64) * n + oj, jnp.iinfo(jnp.int64).max)
    order = jnp.argsort(okey)
    sk = okey[order]
    nkey = jnp.where(pairs[:, 0] < n, pairs[:, 0].astype(jnp.int64) * n + pairs[:, 1], -1)
    hit_pos = jnp.clip(jnp.searchsorted(sk, nkey), 0, sk.shape[0] - 1)
    hit = sk[hit_pos] == nkey
    shear = tuple(jnp.where(hit, s[order[hit_pos]], 0.0) for s in old.shear)
    return pairs, shear, count


# compiled whole for an allocation (outside a chunk): op by op, each op would be compiled on
# its own for every new shape (about 30 small compiles per scene)
_filter_once = jax.jit(_filter, static_argnames=("skin", "capacity"))


def allocate(spec: NeighborSpec, fns, x: Array, radius: Array, keys: Array,
             old: FreeContacts | None = None, template=None) -> FreeContacts:
    """Build the list outside ``jit`` (sizes the jax-md buffers); keeps ``old``'s histories.
    With a jax-md list ``template`` its buffer sizes are reused (an update, not an
    allocation), so that members of a batch get lists of one shape."""
    shifted = x - jnp.asarray(spec.origin, x.dtype)
    nbrs = jaxmd_list(spec, fns, shifted) if template is None else template.update(shifted)
    pairs, shear, count = _filter_once(x, radius, nbrs.idx[0], nbrs.idx[1], keys, spec.skin,
                                  spec.capacity, old)
    return FreeContacts(pairs=pairs, shear=shear, nbrs=nbrs, ref_position=x, count=count,
                        overflow=(count > spec.capacity) | nbrs.did_buffer_overflow,
                        n_builds=jnp.asarray(1 if old is None else old.n_builds + 1, jnp.int32),
                        stale=jnp.asarray(False))


def rebuild_due(spec: NeighborSpec, fc: FreeContacts, x: Array) -> Array:
    """True once some particle has moved more than ``spec.rebuild_at`` (default half) of the
    skin since the last build."""
    return moved2(fc, x) > (spec.rebuild_at * spec.skin) ** 2


def moved2(fc: FreeContacts, x: Array) -> Array:
    """Largest squared displacement of a particle since the last build."""
    return jnp.max(jnp.sum((x - fc.ref_position) ** 2, -1))


def rebuild(spec: NeighborSpec, fc: FreeContacts, x: Array, radius: Array, keys: Array
            ) -> FreeContacts:
    """Rebuild the list inside ``jit`` (buffers kept; an overflow is flagged)."""
    nbrs = fc.nbrs.update(x - jnp.asarray(spec.origin, x.dtype))
    pairs, shear, count = _filter(x, radius, nbrs.idx[0], nbrs.idx[1], keys, spec.skin,
                                  spec.capacity, fc)
    return FreeContacts(pairs=pairs, shear=shear, nbrs=nbrs, ref_position=x, count=count,
                        overflow=fc.overflow | (count > spec.capacity)
                        | nbrs.did_buffer_overflow,
                        n_builds=fc.n_builds + 1, stale=fc.stale)


def maybe_rebuild(spec: NeighborSpec, fc: FreeContacts, x: Array, radius: Array, keys: Array
                  ) -> FreeContacts:
    """Rebuild inside ``jit`` when max |x − x_build| > ``spec.rebuild_at`` × skin."""
    return jax.lax.cond(rebuild_due(spec, fc, x),
                        lambda fc: rebuild(spec, fc, x, radius, keys), lambda fc: fc, fc)
