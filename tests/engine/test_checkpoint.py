"""Save and restore a model state (issue 17, §3): a run continued from a checkpoint gives the
records of the uninterrupted run bit for bit, also after its free-contact list grew; a
checkpoint of another scene and a file that is not a checkpoint are refused in one line.

The scene is the shipped 212-disk 2D specimen (25 × 50 mm, 377 bonds, free contacts through a
jax-md list) between the two platens of a uniaxial compression, β = 0.1 (softening branch).
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
import pytest
import xarray as xr
from helpers import SMALL_2D

from jaxdem.common.netcdf import write_netcdf
from jaxdem.engine.checkpoint import checkpoint_scene, leaf_name, load_state, save_state
from jaxdem.engine.loop import run
from jaxdem.labtests.runner import stage_scene
from jaxdem.labtests.setup import Setup
from jaxdem.labtests.uniaxial import Uniaxial
from jaxdem.physics import neighbors as nbl
from jaxdem.specimens.assembly import load

CHUNK = 2  # records per compiled chunk
N = 400  # steps per half: 2 chunks of 2 records every 100 steps, so chunk boundaries align


@pytest.fixture(scope="module")
def scene():
    sc, _ = stage_scene(Uniaxial("compression"), Setup(load(SMALL_2D), beta=0.1))
    assert sc.config.neighbors is not None and sc.state.free is not None
    assert N % (sc.config.record_every * CHUNK) == 0
    return sc


def _leaves(st):
    return jax.tree_util.tree_flatten_with_path(st)[0]


def _assert_same_state(a, b):
    """Every leaf equal bit for bit, with its dtype and shape."""
    la, lb = _leaves(a), _leaves(b)
    assert [jax.tree_util.keystr(p) for p, _ in la] == [jax.tree_util.keystr(p) for p, _ in lb]
    for (p, x), (_, y) in zip(la, lb, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape, jax.tree_util.keystr(p)
        assert np.array_equal(x, y), jax.tree_util.keystr(p)


def _assert_continued(full, half, rest):
    """``half`` then ``rest`` give the records of ``full``, bit for bit."""
    n = len(half.records["step"])
    assert set(full.records) == set(half.records) == set(rest.records)
    for key, v in full.records.items():
        assert len(v) == 2 * n
        assert np.array_equal(v[:n], half.records[key]), key
        assert np.array_equal(v[n:], rest.records[key]), key
    assert rest.records["step"][0] == half.records["step"][-1] + half.scene.config.record_every
    _assert_same_state(full.state, rest.state)


def _continue(path, scene, state, steps):
    """Save ``state`` of ``scene``, load it back and run ``steps`` more from it."""
    save_state(path, scene, state, stage="loading")
    loaded = load_state(path, scene)
    _assert_same_state(state, loaded)
    # the same tree structure as the live state, jax-md's metadata included: no recompilation
    assert jax.tree_util.tree_structure(loaded) == jax.tree_util.tree_structure(state)
    return run(scene, steps, state=loaded, chunk_records=CHUNK)


def test_continued_run_gives_the_uninterrupted_records(scene, tmp_path):
    full = run(scene, 2 * N, chunk_records=CHUNK)
    half = run(scene, N, chunk_records=CHUNK)
    assert half.scene.config == scene.config  # no growth here: the scene's own settings
    path = tmp_path / "state.nc"
    rest = _continue(path, half.scene, half.state, N)
    _assert_continued(full, half, rest)
    # the run moved: the comparison is not between two states at rest
    assert np.ptp(full.records["wall_position"][:, 0, 1]) > 0
    assert np.ptp(full.records["kinetic_energy"]) > 0
    # the file: one variable per leaf, bool leaves as int8, scalars 0-d, the attributes
    with xr.open_dataset(path, decode_cf=False) as ds:
        assert ds.attrs["jaxdem_checkpoint"] == 1
        assert ds.attrs["n_particles"] == 212 and ds.attrs["n_bonds"] == 377
        assert ds.attrs["dim"] == 2 and ds.attrs["step"] == N and ds.attrs["bad_step"] == -1
        assert ds.attrs["stage"] == "loading" and "jaxdem_commit" in ds.attrs
        assert "NeighborList" in ds.attrs["tree_structure"]
        assert len(ds.data_vars) == len(_leaves(half.state))
        assert ds["particles_fixed"].dtype == np.int8
        assert ds["particles_fixed"].attrs["jax_dtype"] == "bool"
        assert ds["step"].ndim == 0 and ds["step"].dtype == np.int32
        assert ds["walls_shear_1_0"].attrs["tree_path"] == ".walls.shear[1][0]"
        assert ds["free_nbrs_idx"].shape == tuple(half.state.free.nbrs.idx.shape)


def test_continued_run_after_the_free_list_grew(scene, tmp_path):
    """A free list too small for the specimen's 40 free contacts grows in the first chunk; the
    final state carries larger buffers than the scene the run started from. load_state takes
    the scene the run ended with (RunResult.scene), or the rebuilt scene through
    checkpoint_scene, and refuses the scene of the start."""
    spec = dataclasses.replace(scene.config.neighbors, capacity=32)
    fns = nbl.neighbor_fns(spec)
    p = scene.state.particles
    free = nbl.allocate(spec, fns, p.ref + p.disp, p.radius, scene.params.bond_keys)
    assert int(free.count) > spec.capacity
    small = dataclasses.replace(scene, config=dataclasses.replace(scene.config, neighbors=spec),
                                neighbor_fns=fns, state=scene.state.set(free=free))
    full = run(small, 2 * N, chunk_records=CHUNK)
    half = run(small, N, chunk_records=CHUNK)
    grown = half.scene.config.neighbors
    assert grown.capacity > spec.capacity and half.state.free.pairs.shape[0] == grown.capacity
    path = tmp_path / "grown.nc"
    rest = _continue(path, half.scene, half.state, N)  # the scene the run ended with
    _assert_continued(full, half, rest)
    # a new process builds the scene of the start again: checkpoint_scene gives it the settings
    again = checkpoint_scene(path, small)
    assert again.config == half.scene.config and again.state is small.state
    _assert_continued(full, half, run(again, N, state=load_state(path, again),
                                      chunk_records=CHUNK))
    assert checkpoint_scene(path, half.scene) is half.scene
    # the scene of the start is refused, naming the settings and the way out
    with pytest.raises(ValueError, match=r"grown free-contact list \(capacity \d+, extra 0; "
                       r"this scene: 32, 0\).*RunResult\.scene.*checkpoint_scene") as e:
        load_state(path, small)
    assert str(path) in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ValueError, match="RunResult.scene"):  # saving with it too
        save_state(tmp_path / "wrong.nc", small, half.state)


def _pair_scene():
    """Another scene: 2 disks, 1 bond, no walls, no free contacts."""
    from helpers import bonded_pair

    return bonded_pair(2)


def test_checkpoint_of_another_scene_is_refused(scene, tmp_path):
    path = tmp_path / "state.nc"
    save_state(path, scene, scene.state)
    # another particle count: the pair scene has no free contacts either
    with pytest.raises(ValueError, match="does not fit this scene: free contacts searched in "
                                         "the file, not searched in the scene") as e:
        load_state(path, _pair_scene())
    assert str(path) in str(e.value)
    # the same settings, another particle count: the first leaf names the shapes
    a = load(SMALL_2D)
    sub = dataclasses.replace(a, position=a.position[:150], radius=a.radius[:150],
                              bonds=a.bonds[np.all(a.bonds < 150, axis=1)])
    other, _ = stage_scene(Uniaxial("compression"), Setup(sub, beta=0.1))
    other = dataclasses.replace(other, config=dataclasses.replace(
        other.config, neighbors=scene.config.neighbors))
    with pytest.raises(ValueError) as e:
        load_state(path, other)
    msg = str(e.value)
    assert msg.startswith(f"{path} does not fit this scene: leaf particles_ref (.particles.ref) "
                          "expected (150, 2) float64, found (212, 2) float64")
    assert "the file: 212 particles, 377 bonds" in msg and "\n" not in msg
    # another neighbor search (another specimen's box) is refused by checkpoint_scene too
    with pytest.raises(ValueError, match="neighbor search expected"):
        checkpoint_scene(path, dataclasses.replace(other, config=dataclasses.replace(
            other.config, neighbors=dataclasses.replace(scene.config.neighbors, skin=1.0))))
    # a checkpoint of the pair scene in this scene
    pair = _pair_scene()
    save_state(tmp_path / "pair.nc", pair, pair.state)
    with pytest.raises(ValueError, match="free contacts not searched in the file, searched "
                                         "in the scene"):
        load_state(tmp_path / "pair.nc", scene)


def test_leaf_of_another_dtype_is_refused(tmp_path):
    pair = _pair_scene()
    path = tmp_path / "pair.nc"
    save_state(path, pair, pair.state)
    assert np.array_equal(np.asarray(load_state(path, pair).particles.fixed),
                          np.asarray(pair.state.particles.fixed))
    with xr.open_dataset(path, decode_cf=False) as ds:
        ds = ds.load()
    ds["bonds_break_step"] = ds["bonds_break_step"].astype(np.int64)
    write_netcdf(ds, tmp_path / "changed.nc")
    with pytest.raises(ValueError, match=r"leaf bonds_break_step \(\.bonds\.break_step\) "
                                         r"expected \(1,\) int32, found \(1,\) int64"):
        load_state(tmp_path / "changed.nc", pair)
    ds["bonds_break_step"] = ds["bonds_break_step"].astype(np.int32)
    write_netcdf(ds.drop_vars("step"), tmp_path / "missing.nc")
    with pytest.raises(ValueError, match=r"leaf step \(\.step\) expected \(\) int32, not found"):
        load_state(tmp_path / "missing.nc", pair)
    # a leaf the scene has no place for (a ledger, another wall, ...)
    write_netcdf(ds.assign(ledger_wall_work=((), 0.0)), tmp_path / "more.nc")
    with pytest.raises(ValueError, match="leaf ledger_wall_work .* has no place in the scene"):
        load_state(tmp_path / "more.nc", pair)


def test_a_file_that_is_not_a_checkpoint_is_refused(tmp_path):
    pair = _pair_scene()
    # a result file / an assembly: netCDF, but no checkpoint
    result = tmp_path / "result.nc"
    write_netcdf(xr.Dataset({"stress": ("record", np.arange(3.0))},
                            attrs={"test": "uniaxial"}), result)
    with pytest.raises(ValueError, match=r"result\.nc is not a jaxdem checkpoint \(no "
                                         r"jaxdem_checkpoint attribute"):
        load_state(result, pair)
    with pytest.raises(ValueError, match="is not a jaxdem checkpoint"):
        load_state(SMALL_2D, pair)  # the shipped assembly
    junk = tmp_path / "junk.nc"
    junk.write_text("not netCDF\n")
    with pytest.raises(ValueError, match=r"junk\.nc is not a jaxdem checkpoint: not a readable "
                                         "netCDF file"):
        load_state(junk, pair)
    with pytest.raises(ValueError, match="is a directory"):
        load_state(tmp_path, pair)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_state(tmp_path / "absent.nc", pair)
    with pytest.raises(ValueError, match="checkpoint's own"):
        save_state(tmp_path / "x.nc", pair, pair.state, step=3)


def test_leaf_names_are_netcdf_safe():
    paths = jax.tree_util.tree_flatten_with_path(_pair_scene().state)[0]
    names = [leaf_name(p) for p, _ in paths]
    assert len(set(names)) == len(names)
    assert all(n.replace("_", "").isalnum() and "__" not in n for n in names)
    assert "particles_ref" in names and "bonds_shear_0" in names
