"""The walls' candidate lists: a wall evaluated on the particles near it only gives what the
wall evaluated on every particle gives, through rebuilds, wall moves and an overflow."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from jaxdem.engine.loop import run, run_batch
from jaxdem.engine.scene import build_scene
from jaxdem.engine.step import wall_skin, with_wall_contacts
from jaxdem.physics.materials import Strength
from jaxdem.physics.particles import make_particles
from jaxdem.physics.walls import Wall, wall_geometry
from jaxdem.specimens.genesis import install_bonds, pack_box

W, H = 0.02, 0.03  # [m] a small 2D block (about 400 disks)


@functools.cache
def _block():
    x, r = pack_box((W, H), rmin=0.4e-3, rmax=0.8e-3, seed=3)
    return x, r, install_bonds(x, r)


def _scene(wall_lists: bool, tilt: float = 0.0, sigma: float = 5e6):
    """The block on a frictional floor, pressed by a platen at 0.5 m/s (tilted by ``tilt``
    [rad], so that it first meets the block's top left corner) and by a circular nose at
    0.3 m/s from one side: particles enter and leave the walls' lists. ``sigma`` [Pa]: the
    mean normal bond strength."""
    x, r, pairs = _block()
    walls = [Wall.plane((0.0, 0.0), (0.0, 1.0), friction=0.5),
             Wall.plane((0.0, H), (np.sin(tilt), -np.cos(tilt)), velocity=(0.0, -0.5)),
             Wall.cylinder((W + 0.004, 0.5 * H), 0.004, velocity=(-0.3, 0.0), friction=0.3)]
    return build_scene(make_particles(x, r), pairs, beta=0.1,
                       normal_strength=Strength.gaussian(sigma, 0.1 * sigma),
                       shear_strength=Strength.gaussian(20e6, 2e6), walls=walls,
                       ramp_steps=200, record_every=100,
                       records=("wall_load", "bond_counts", "kinetic_energy"),
                       wall_lists=wall_lists)


def _close(a, b, rel=1e-7):
    scale = max(np.max(np.abs(b)), 1e-300)
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) <= rel * scale


@pytest.fixture(scope="module")
def everywhere():
    sc = _scene(False)
    return sc, run(sc, 3000, chunk_records=10)


def test_wall_lists_give_the_answer_of_every_particle(everywhere):
    full_scene, full = everywhere
    sc = _scene(True)
    near = sc.state.walls.near
    assert near is not None and full_scene.state.walls.near is None
    assert near.idx.shape[1] < sc.n_particles  # the lists are shorter than the scene
    res = run(sc, 3000, chunk_records=10)
    st = res.state
    # the lists were rebuilt as the walls moved, and are those of the last free-list build
    assert int(st.free.n_builds) > 1 and int(st.walls.near.build) == int(st.free.n_builds)
    assert not bool(st.walls.near.overflow)
    assert int(np.sum(np.asarray(st.bonds.break_step) >= 0)) > 0  # the walls did break it
    for key in ("wall_load", "bond_counts"):
        assert _close(res.records[key], full.records[key]), key
    assert _close(st.particles.disp, full.state.particles.disp)
    for k in range(3):  # the shear histories with each wall, particle by particle
        for a, b in zip(st.walls.shear[k], full.state.walls.shear[k], strict=True):
            assert _close(a, b, 1e-6)


def test_the_lists_hold_every_particle_within_their_skin():
    sc = _scene(True)
    ws, prm = sc.state.walls, sc.params
    x = sc.state.particles.ref + sc.state.particles.disp
    xc = tuple(x[:, c] for c in range(2))
    skin = wall_skin(sc.config.neighbors)
    n = sc.n_particles
    for k, spec in enumerate(sc.config.walls):
        gap = np.asarray(wall_geometry(spec, k, prm.walls, ws, xc, sc.state.particles.radius)[0])
        listed = np.asarray(ws.near.idx[k])
        listed = set(listed[listed < n].tolist())
        assert listed == set(np.flatnonzero(gap < skin).tolist())
        assert int(ws.near.count[k]) == len(listed)


def test_a_list_that_overflows_in_a_chunk_is_redone_larger():
    tilt = 0.004  # the platen's right end 80 µm above its left end
    full = run(_scene(False, tilt), 4000, chunk_records=10)
    sc = _scene(True, tilt)
    counts = np.asarray(sc.state.walls.near.count)
    assert counts[1] < counts[0]  # the tilted platen starts near a few particles only
    # lists as long as the most candidates at the start (the floor's): the platen, settling
    # on the whole top, brings more within its skin during the run
    st = with_wall_contacts(sc.config, sc.params, sc.state, int(counts.max()))
    assert not bool(st.walls.near.overflow)
    res = run(sc, 4000, chunk_records=10, state=st)
    near = res.state.walls.near
    assert int(near.count[1]) > counts.max()  # the case this test is for did arise
    assert near.idx.shape[1] >= int(near.count.max()) and not bool(near.overflow)
    assert _close(res.records["wall_load"], full.records["wall_load"])
    assert _close(res.state.particles.disp, full.state.particles.disp)


def test_a_batch_evaluates_its_walls_on_the_lists_as_a_lone_run_on_every_particle(everywhere):
    """Two members (bond strengths 5 and 4 MPa) batched: the batched chunk rebuilds each
    member's wall lists with its free-contact list, and each member's records are those of
    its lone run with every wall on every particle."""
    _, full = everywhere
    other = run(_scene(False, sigma=4e6), 3000, chunk_records=10)
    res = run_batch([_scene(True), _scene(True, sigma=4e6)], 3000, chunk_records=10)
    for r, lone in zip(res, (full, other), strict=True):
        st = r.state
        assert st.walls.near.idx.shape[1] < st.particles.radius.shape[0]
        assert int(st.free.n_builds) > 1 and int(st.walls.near.build) == int(st.free.n_builds)
        for key in ("wall_load", "bond_counts"):
            assert _close(r.records[key], lone.records[key]), key
        assert _close(st.particles.disp, lone.state.particles.disp)
    assert not _close(res[0].records["bond_counts"], res[1].records["bond_counts"], 0.0)


def test_a_batch_whose_wall_list_overflows_is_redone_larger():
    tilt = 0.004
    full = run(_scene(False, tilt), 4000, chunk_records=10)
    sc = _scene(True, tilt)
    counts = np.asarray(sc.state.walls.near.count)
    st = with_wall_contacts(sc.config, sc.params, sc.state, int(counts.max()))
    res = run_batch([sc, _scene(True, tilt)], 4000, chunk_records=10, states=[st, st])
    for r in res:
        near = r.state.walls.near
        assert int(near.count[1]) > counts.max()  # the list did outgrow its slots
        assert near.idx.shape[1] >= int(near.count.max()) and not bool(near.overflow)
        assert _close(r.records["wall_load"], full.records["wall_load"])
        assert _close(r.state.particles.disp, full.state.particles.disp)
