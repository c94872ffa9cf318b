"""Free contacts through the jax-md neighbor list: shear history across rebuilds, overflow
detection and recovery, and agreement with a brute-force contact search."""

from __future__ import annotations

import numpy as np
import pytest

from jaxdem.engine.loop import run
from jaxdem.engine.scene import build_scene, contact_pairs
from jaxdem.physics.materials import Material
from jaxdem.physics.particles import make_particles, prescribe

R = 1.0e-3


@pytest.mark.parametrize("dim", [2, 3])
def test_rebuild_keeps_sliding_shear_force(dim):
    """B pressed into A slides tangentially past several rebuilds; its shear force keeps
    growing as K_s × tangential travel (no slip: μ = 10), instead of restarting at zero."""
    overlap = 1e-6
    pos = np.zeros((2, dim))
    pos[1, 0] = 2 * R - overlap
    p = make_particles(pos, [R, R])
    p = prescribe(p, np.array([True, False]), np.zeros(dim))
    v = np.zeros(dim)
    v[1] = 1.0  # tangential [m/s]: 1.2e-5 m over the run
    p = prescribe(p, np.array([False, True]), v)
    mat = Material(friction=10.0)
    skin = 4e-6
    sc = build_scene(p, np.zeros((0, 2)), material=mat, damping=0.0, skin=skin,
                     records=("step",), record_every=50, dt=2e-8)
    n_steps = 600
    res = run(sc, n_steps, chunk_records=4)
    fc = res.state.free
    assert int(fc.n_builds) >= 3  # travel 1.2e-5 m > several × skin/2
    live = np.asarray(fc.pairs[:, 0]) < 2
    assert live.sum() == 1
    fs = np.array([np.asarray(c)[live][0] for c in fc.shear])  # tangent basis: (F_s·t,) in 2D
    ks = float(sc.params.ks_self[0])
    travel = v[1] * float(sc.params.dt) * (n_steps - 1)  # step 0 has no prior motion
    # the ramp is off (ramp_steps=0) so every later step moves v·dt
    assert np.linalg.norm(fs) == pytest.approx(ks * travel, rel=0.02)
    along_y = fs[0] if dim == 2 else fs[1]  # t = (−n_y, n_x) = (0, 1) for n = x̂
    assert along_y < 0  # opposes B's motion


def test_overflow_is_detected_and_recovered():
    """A loose grid squeezed together outgrows a deliberately tiny free-contact list: the run
    reallocates, redoes the chunk, and ends with every touching pair in the list."""
    k = 6
    g = np.stack(np.meshgrid(np.arange(k), np.arange(k)), -1).reshape(-1, 2) * (2.2 * R)
    p = make_particles(g, np.full(len(g), R))
    centre = g.mean(0)
    p = prescribe(p, np.ones(len(g), bool), -(g - centre) * 1500.0)  # converge on the centre
    sc = build_scene(p, np.zeros((0, 2)), free_capacity=16, skin=0.2 * R, records=("step",),
                     record_every=100, dt=2e-8)
    assert sc.config.neighbors.capacity == 16
    res = run(sc, 4000, chunk_records=5)
    assert res.scene.config.neighbors.capacity > 16
    assert not bool(res.state.free.overflow)
    x = np.asarray(res.state.particles.position)
    touching = {tuple(t) for t in contact_pairs(x, np.full(len(g), R), 0.0).tolist()}
    assert len(touching) > 10
    pairs = np.asarray(res.state.free.pairs)
    listed = {tuple(t) for t in pairs[pairs[:, 0] < len(g)].tolist()}
    assert touching <= listed


@pytest.mark.slow  # the batched overflow; the plain overflow is tested by default
def test_overflow_in_a_batch_enlarges_every_member():
    """The same squeeze run as a batch of two (``run_batch``): the overflow regrows both
    members' lists, and each ends with every touching pair listed."""
    from jaxdem.engine.loop import run_batch

    k = 6
    g = np.stack(np.meshgrid(np.arange(k), np.arange(k)), -1).reshape(-1, 2) * (2.2 * R)
    p = make_particles(g, np.full(len(g), R))
    p = prescribe(p, np.ones(len(g), bool), -(g - g.mean(0)) * 1500.0)
    scenes = [build_scene(p, np.zeros((0, 2)), free_capacity=16, skin=0.2 * R,
                          records=("step",), record_every=100, dt=2e-8) for _ in range(2)]
    results = run_batch(scenes, 4000, chunk_records=5)
    for res in results:
        assert res.scene.config.neighbors.capacity > 16 and res.steps == 4000
        assert not bool(res.state.free.overflow)
        x = np.asarray(res.state.particles.position)
        touching = {tuple(t) for t in contact_pairs(x, np.full(len(g), R), 0.0).tolist()}
        pairs = np.asarray(res.state.free.pairs)
        assert len(touching) > 10
        assert touching <= {tuple(t) for t in pairs[pairs[:, 0] < len(g)].tolist()}


def test_batch_redoes_a_chunk_whose_block_outran_the_list():
    """Batched blocks rebuild lists only at block starts; with blocks of 2,000 steps the
    squeezed particles move more than half the skin within one, the chunk is flagged stale
    and redone exactly: the batch then matches the plain run and lists every contact."""
    from jaxdem.engine.loop import run_batch

    k = 6
    g = np.stack(np.meshgrid(np.arange(k), np.arange(k)), -1).reshape(-1, 2) * (2.2 * R)
    p = make_particles(g, np.full(len(g), R))
    p = prescribe(p, np.ones(len(g), bool), -(g - g.mean(0)) * 1500.0)
    scenes = [build_scene(p, np.zeros((0, 2)), skin=0.2 * R, records=("step", "max_speed"),
                          record_every=2000, dt=2e-8) for _ in range(2)]
    results = run_batch(scenes, 4000, chunk_records=1)
    single = run(scenes[0], 4000, chunk_records=1)
    assert results[0].exact_chunks > 0
    for res in results:
        np.testing.assert_allclose(np.asarray(res.state.particles.position),
                                   np.asarray(single.state.particles.position), rtol=1e-9)
        x = np.asarray(res.state.particles.position)
        touching = {tuple(t) for t in contact_pairs(x, np.full(len(g), R), 0.0).tolist()}
        pairs = np.asarray(res.state.free.pairs)
        assert len(touching) > 10
        assert touching <= {tuple(t) for t in pairs[pairs[:, 0] < len(g)].tolist()}


@pytest.mark.parametrize("dim, n, extra", [(2, 300, 0), (3, 400, 0),
                                           pytest.param(2, 500, 2, marks=pytest.mark.slow)])
def test_the_compiled_allocation_gives_jax_mds_own_list(dim, n, extra):
    """``jaxmd_list`` (three compiled programs) sizes its buffers and finds its pairs exactly
    as jax-md's own ``allocate``, and the two lists update alike after a move."""
    import jax
    import jax.numpy as jnp

    from jaxdem.physics import neighbors as nbl

    rng = np.random.default_rng(dim * n)
    side = n ** (1 / dim) * 2.2 * R
    x = jnp.asarray(rng.uniform(0.0, side, (n, dim)))
    spec = nbl.NeighborSpec(skin=0.2 * R, cutoff=2.2 * R, origin=(0.0,) * dim,
                            box=(1.05 * side,) * dim, capacity=100, extra=extra)
    fns = nbl.neighbor_fns(spec)
    want = fns.allocate(x, extra_capacity=extra)
    got = nbl.jaxmd_list(spec, fns, x)
    assert got.cell_list_capacity == want.cell_list_capacity
    assert got.max_occupancy == want.max_occupancy
    np.testing.assert_array_equal(np.asarray(got.idx), np.asarray(want.idx))
    assert int(got.error.code) == int(want.error.code) == 0
    moved = x + 0.3 * R
    np.testing.assert_array_equal(np.asarray(jax.jit(lambda nb, y: nb.update(y))(got, moved).idx),
                                  np.asarray(want.update(moved).idx))
    # a spec that differs only in what jax-md does not depend on (the free list's capacity,
    # the origin, the rebuild test) reuses the compiled empty list and finds the same pairs
    import dataclasses

    compiled = nbl._empty_list._cache_size()
    other = dataclasses.replace(spec, capacity=7, origin=(-1.0,) * dim, rebuild_at=0.4)
    again = nbl.jaxmd_list(other, nbl.neighbor_fns(other), x)
    assert nbl._empty_list._cache_size() == compiled
    np.testing.assert_array_equal(np.asarray(again.idx), np.asarray(got.idx))
