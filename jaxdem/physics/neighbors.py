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


@functools.lru_cache(maxsize=32)
def neighbor_fns(spec: NeighborSpec):
    """jax-md ``(allocate, update)`` for free space and an ordered (i < j) sparse list; one
    pair of functions per spec, so that scenes with equal specs share them (and batch)."""
    from jax_md import partition, space

    disp, _ = space.free()
    return partition.neighbor_list(disp, jnp.asarray(spec.box), spec.cutoff,
                                   dr_threshold=spec.skin, capacity_multiplier=1.5,
                                   format=partition.OrderedSparse)


_CELL_FNS: dict = {}


def _canonical(spec: NeighborSpec, nbrs):
    """The jax-md list with one cell-list function object per (box, cutoff): jax-md makes a
    new one at every allocation, and as static metadata it would make every scene's state a
    new pytree structure (a recompilation per scene, and no batching across scenes). The
    function depends on the box and the cutoff only; capacities travel separately."""
    key = (spec.box, spec.cutoff)
    fn = _CELL_FNS.setdefault(key, nbrs.cell_list_fn)
    return nbrs if nbrs.cell_list_fn is fn else dataclasses.replace(nbrs, cell_list_fn=fn)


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


def allocate(spec: NeighborSpec, fns, x: Array, radius: Array, keys: Array,
             old: FreeContacts | None = None, template=None) -> FreeContacts:
    """Build the list outside ``jit`` (sizes the jax-md buffers); keeps ``old``'s histories.
    With a jax-md list ``template`` its buffer sizes are reused (an update, not an
    allocation), so that members of a batch get lists of one shape."""
    shifted = x - jnp.asarray(spec.origin, x.dtype)
    nbrs = _canonical(spec, fns.allocate(shifted, extra_capacity=spec.extra)
                      if template is None else template.update(shifted))
    pairs, shear, count = _filter(x, radius, nbrs.idx[0], nbrs.idx[1], keys, spec.skin,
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
