"""Batched beta x D maps of the Brazilian test: sharded and padded batches, resume, the Dask
cluster, refused members, one compilation per size bucket."""

import math
import os
import shutil

import numpy as np
import pytest
from helpers import D40, DISKS
from helpers import shipped_disk as _disk

SHARDED = """
import jax
jax.config.update("jax_num_cpu_devices", 2)
jax.config.update("jax_enable_x64", True)
import numpy as np
from jaxdem.specimens.assembly import load
from jaxdem.labtests import Brazilian, Setup
from jaxdem.labtests.brazilian import default_loading
from jaxdem.labtests.runner import stage_scene
from jaxdem.engine.loop import run_batch
a = load({path!r})
L = default_loading()
scs = [stage_scene(Brazilian(), Setup(a, beta=b, seed=s, loading=L, dt=8e-8))[0]
       for s, b in ((0, 0.1), (1, 0.1))]
out = []
for devices in (1, 2):
    res = run_batch(scs, 600, chunk_records=3, compact=False, devices=devices)
    out.append(np.stack([r.records["wall_load"] for r in res]))
print("DEVICES", jax.local_device_count())
print("DIFF", float(np.max(np.abs(out[0] - out[1]))), float(np.max(np.abs(out[0]))))
"""


def test_batch_sharded_over_two_cpu_devices_matches_one_device():
    """The member axis sharded over two XLA CPU devices (a fresh process: the device count is
    set before JAX starts) gives each member the records it has on one device."""
    import subprocess
    import sys

    code = SHARDED.format(path=os.path.join(DISKS, "disk2d_D40mm_seed0.nc"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       check=False, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = dict(line.split(" ", 1) for line in r.stdout.splitlines() if " " in line)
    assert lines["DEVICES"].strip() == "2"
    diff, top = (float(v) for v in lines["DIFF"].split())
    assert top > 0 and diff <= 1e-9 * top


def test_padded_batch_matches_single_runs():
    """Two packings of different particle and bond counts, padded into one batch, step as
    each alone (same time step) to rounding: compared over the first 300 steps, before the
    contact dynamics amplify rounding differences (summation order) past 1e-7."""
    import jax.numpy as jnp

    from jaxdem.engine.loop import run, run_batch
    from jaxdem.labtests import Brazilian, Setup
    from jaxdem.labtests.brazilian import default_loading
    from jaxdem.labtests.runner import stage_scene
    from jaxdem.specimens.disks import pad

    disks = [_disk(0), _disk(1)]
    assert disks[0].n_particles != disks[1].n_particles
    n = max(a.n_particles for a in disks) + 2
    m = max(a.n_bonds for a in disks)
    loading = default_loading()
    dt = 8e-8
    singles, padded = [], []
    for s, a in enumerate(disks):
        singles.append(stage_scene(Brazilian(), Setup(a, beta=0.1, seed=s, loading=loading,
                                                      dt=dt))[0])
        p, ghosts, extra = pad(a, n, m)
        padded.append(stage_scene(Brazilian(), Setup(p, beta=0.1, seed=s, loading=loading, dt=dt,
                                                     ghosts=ghosts, padded_bonds=extra))[0])
    batch = run_batch(padded, 300, chunk_records=3, compact=False)
    for sc, res in zip(singles, batch, strict=True):
        one = run(sc, 300, chunk_records=3)
        np.testing.assert_allclose(res.records["wall_load"], one.records["wall_load"],
                                   rtol=1e-7, atol=1e-6)
        np.testing.assert_array_equal(res.records["bond_counts"], one.records["bond_counts"])
    assert float(jnp.max(batch[0].records["wall_load"])) > 0
    for a, res in zip(disks, batch, strict=True):  # the ghosts stayed put and unloaded
        p = res.state.particles
        assert float(jnp.max(jnp.abs(p.disp[a.n_particles:]))) == 0.0
        assert not bool(jnp.any(res.state.bonds.break_step[a.n_bonds:] >= 0))


def _small_loading():
    from jaxdem.labtests.loading import Loading

    return Loading(velocity=0.1, ramp_steps=500, max_steps=3000, record_every=100)


def test_sweep_resumes_without_redoing_finished_members(tmp_path, monkeypatch):
    from jaxdem.studies import maps as sw
    adir = tmp_path / "disks"
    shutil.copytree(DISKS, adir)
    out = str(tmp_path / "map.nc")
    members = sw.plan(2, [math.inf, 0.1], [D40], [0])
    # an earlier, interrupted sweep finished the first member only
    first = sw.run_members(members[:1], str(adir), _small_loading())
    os.makedirs(out + ".parts")
    from jaxdem.common.netcdf import write_netcdf
    write_netcdf(first[0], os.path.join(out + ".parts", members[0].key + ".nc"))
    asked = []
    real = sw.run_members

    def spy(ms, *a, **k):
        asked.extend(ms)
        return real(ms, *a, **k)

    monkeypatch.setattr(sw, "run_members", spy)
    ds = sw.sweep(members, out, str(adir), loading=_small_loading())
    assert asked == members[1:]
    assert ds.attrs["members_resumed"] == 1 and ds.attrs["members_run"] == 1
    assert os.path.exists(out) and not os.path.exists(out + ".parts")
    assert ds.bts_peak.dims == ("beta", "diameter", "seed")
    assert float(ds.bts_peak.sel(beta=math.inf, diameter=D40, seed=0)) == pytest.approx(
        first[0].attrs["bts_peak_pa"])
    assert not [f for f in os.listdir(tmp_path) if "partial" in f]
    # the map keeps each member's steps, times and how it ended, and names what made it
    assert ds.step.dims == ("beta", "diameter", "seed", "record")
    assert int(ds.step.sel(beta=0.1, diameter=D40, seed=0)[0]) == 100
    assert set(ds.stopped_by.values.ravel()) <= {"stop condition", "steps"}
    assert float(ds.time.sel(beta=0.1, diameter=D40, seed=0)[0]) == pytest.approx(
        100 * ds.attrs["dt_s"])
    for key in ("Conventions", "history", "jaxdem_commit", "wall_friction",
                "seating_stress_pa", "wall_velocity_m_s"):
        assert key in ds.attrs


def test_sweep_on_a_local_dask_cluster_matches_in_process(tmp_path):
    from jaxdem.studies import maps as sw
    adir = tmp_path / "disks"
    shutil.copytree(DISKS, adir)
    members = sw.plan(2, [math.inf], [D40], [0, 1])
    here = sw.sweep(members, str(tmp_path / "a.nc"), str(adir), loading=_small_loading())
    dask = sw.sweep(members, str(tmp_path / "b.nc"), str(adir), workers=2,
                    loading=_small_loading())
    assert dask.attrs["scheduler"] == "local cluster"
    # same padding and time step on both sides; the workers run each member alone (the plain
    # path) and this process both as one vmap batch, which rounds differently: the contact
    # dynamics amplify that to ~1e-3 over 3,000 steps
    np.testing.assert_allclose(dask.bts_peak.values, here.bts_peak.values, rtol=5e-3)
    assert list(dask.scenario.values.ravel()) == list(here.scenario.values.ravel())


def test_sweep_refuses_bad_members_before_compute():
    from jaxdem.studies.maps import plan

    with pytest.raises(ValueError, match="beta"):
        plan(2, [0.0], [D40], [0])
    with pytest.raises(ValueError, match="diameter"):
        plan(2, [0.1], [-0.04], [0])
    with pytest.raises(ValueError, match="dim"):
        plan(4, [0.1], [D40], [0])


def test_a_bucket_compiles_once_across_packings_and_betas(tmp_path):
    """Members of one diameter, two packings (171 and 146 disks) × two β, run one at a time:
    one neighbor setting and list shape for the bucket, so only the first compiles."""
    from jaxdem.studies import maps as sw
    adir = tmp_path / "disks"
    shutil.copytree(DISKS, adir)
    members = sw.plan(2, [math.inf, 0.1], [D40], [0, 1])
    datasets = sw.run_members(members, str(adir), _small_loading(), batch_size=1)
    compiles = [ds.attrs["compile_s"] for ds in datasets]
    assert sum(c > 0 for c in compiles) <= 1
    assert len({ds.attrs["n_particles"] for ds in datasets}) == 2
