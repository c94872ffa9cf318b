"""Batched beta x D maps of the Brazilian test: sharded and padded batches, resume (keyed on
the settings, truncated parts rerun, Ctrl-C and SIGTERM, stray .partial files), the Dask
cluster, refused members, one compilation per size bucket."""

import dataclasses
import math
import os
import shutil
import signal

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


def _on_two_cpu_devices(script: str) -> dict[str, str]:
    """Run ``script`` (formatted with the shipped 40 mm disk's ``path``) in a fresh process
    (the device count is set before JAX starts), check it exited cleanly on two CPU devices,
    and return its printed lines as ``{first word: the rest}``."""
    import subprocess
    import sys

    code = script.format(path=os.path.join(DISKS, "disk2d_D40mm_seed0.nc"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       check=False, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = dict(line.split(" ", 1) for line in r.stdout.splitlines() if " " in line)
    assert lines["DEVICES"].strip() == "2"
    return lines


@pytest.mark.slow  # a batch over two CPU devices; the one-device batch is tested by default
def test_batch_sharded_over_two_cpu_devices_matches_one_device():
    """The member axis sharded over two XLA CPU devices (a fresh process: the device count is
    set before JAX starts) gives each member the records it has on one device."""
    lines = _on_two_cpu_devices(SHARDED)
    diff, top = (float(v) for v in lines["DIFF"].split())
    assert top > 0 and diff <= 1e-9 * top


PER_DEVICE = """
import jax
jax.config.update("jax_num_cpu_devices", 2)
jax.config.update("jax_enable_x64", True)
import numpy as np
from jaxdem.specimens.assembly import load
from jaxdem.labtests import Brazilian, Setup
from jaxdem.labtests.brazilian import default_loading
from jaxdem.labtests.runner import stage_scene
from jaxdem.engine.loop import run, run_batch
a = load({path!r})
L = default_loading()
scs = [stage_scene(Brazilian(), Setup(a, beta=b, seed=s, loading=L, dt=dt))[0]
       for s, b, dt in ((0, 0.1, 8e-8), (1, 1.0, 7e-8))]
res = run_batch(scs, 900, chunk_records=3, compact=False, devices=2)
alone = [run(sc, 900, chunk_records=3) for sc in scs]
print("DEVICES", jax.local_device_count())
for b, (r, q) in enumerate(zip(res, alone)):
    x, y = r.records["wall_load"], q.records["wall_load"]
    u, v = np.asarray(r.state.particles.disp), np.asarray(q.state.particles.disp)
    print(f"MEMBER{{b}}", r.steps, q.steps, float(np.max(np.abs(x - y))),
          float(np.max(np.abs(y))), float(np.max(np.abs(u - v))), float(np.max(np.abs(v))))
"""


def test_batch_of_one_member_per_device_steps_each_as_alone():
    """A batch of as many members as CPU devices runs each member's serial chunk on its own
    device (:func:`jaxdem.engine.chunks.per_device_chunk_fn`): two members of other time
    steps and β, on two devices (a fresh process), give the records and final displacements
    each gives alone on the plain path, to rounding."""
    lines = _on_two_cpu_devices(PER_DEVICE)
    for b in (0, 1):
        steps, steps_alone, diff, top, ddiff, dtop = (float(v) for v in lines[f"MEMBER{b}"].split())
        assert steps == steps_alone == 900
        assert top > 0 and diff <= 1e-12 * top
        assert dtop > 0 and ddiff <= 1e-12 * dtop


def test_padded_batch_matches_single_runs():
    """Two packings of different particle and bond counts (the second shipped 40 mm disk
    less its last particle: the genesis makes every seed of one size with as many
    particles), padded into one batch, step as each alone (same time step) to rounding:
    compared over the first 300 steps, before the contact dynamics amplify rounding
    differences (summation order) past 1e-7."""
    import jax.numpy as jnp

    from jaxdem.engine.loop import run, run_batch
    from jaxdem.labtests import Brazilian, Setup
    from jaxdem.labtests.brazilian import default_loading
    from jaxdem.labtests.runner import stage_scene
    from jaxdem.specimens.disks import pad

    second = _disk(1)
    disks = [_disk(0), second.subset(np.arange(second.n_particles) < second.n_particles - 1)]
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


def _spy_run_members(monkeypatch, sw) -> list:
    """Record the members ``sw.run_members`` is asked to run (and run them)."""
    asked = []
    real = sw.run_members

    def spy(ms, *a, **k):
        asked.extend(ms)
        return real(ms, *a, **k)

    monkeypatch.setattr(sw, "run_members", spy)
    return asked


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
    asked = _spy_run_members(monkeypatch, sw)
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
        100 * float(ds.dt.sel(beta=0.1, diameter=D40, seed=0)))  # the member's own step
    for key in ("Conventions", "history", "jaxdem_commit", "wall_friction",
                "seating_stress_pa", "wall_velocity_m_s"):
        assert key in ds.attrs


@pytest.mark.slow  # 85 s here: starting a Dask LocalCluster of two processes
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
    """Members of one diameter, two packings (seeds 0 and 1, different bonds) × two β, run
    one at a time: one neighbor setting and list shape for the bucket, so only the first
    compiles."""
    from jaxdem.studies import maps as sw
    adir = tmp_path / "disks"
    shutil.copytree(DISKS, adir)
    members = sw.plan(2, [math.inf, 0.1], [D40], [0, 1])
    datasets = sw.run_members(members, str(adir), _small_loading(), batch_size=1)
    compiles = [ds.attrs["compile_s"] for ds in datasets]
    assert sum(c > 0 for c in compiles) <= 1
    assert len({ds.attrs["n_bonds"] for ds in datasets}) == 2
    # each member at its own packing's step, the one of its disk alone (no ghosts), and the
    # map keeps it per member
    from jaxdem.labtests import Brazilian, Setup
    from jaxdem.labtests.runner import stage_scene
    alone = {s: float(stage_scene(Brazilian(), Setup(_disk(s), loading=_small_loading()))[0]
                      .params.dt) for s in (0, 1)}
    assert alone[0] != alone[1]
    for m, ds in zip(members, datasets, strict=True):
        assert ds.attrs["dt_s"] == alone[m.seed]
    mp = sw.combine(datasets, members)
    np.testing.assert_array_equal(mp["dt"].sel(diameter=D40).values,
                                  [[alone[0], alone[1]]] * 2)
    assert "dt_s" not in mp.attrs


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """One member (beta = inf, 40 mm, seed 0) run with ``_small_loading()``, as an earlier,
    interrupted sweep left it; and the disks folder."""
    from jaxdem.studies import maps as sw
    adir = tmp_path_factory.mktemp("resume") / "disks"
    shutil.copytree(DISKS, adir)
    member = sw.plan(2, [math.inf], [D40], [0])[0]
    return member, sw.run_members([member], str(adir), _small_loading())[0], str(adir)


def _save_part(out, member, ds):
    from jaxdem.common.netcdf import write_netcdf
    path = os.path.join(out + ".parts", member.key + ".nc")
    write_netcdf(ds, path)
    return path


class Stop(Exception):  # noqa: N818 (a sentinel, not an error)
    """Stops a sweep at its compute."""


def test_restart_with_other_settings_is_refused_before_compute(tmp_path, monkeypatch, finished):
    """A part run at 0.1 m/s is not mixed into a map asked at 0.025 m/s (or with another
    loading knob): refused in one line naming the setting and both values, before any run,
    the part untouched."""
    from jaxdem.studies import maps as sw
    member, ds, adir = finished
    out = str(tmp_path / "map.nc")
    path = _save_part(out, member, ds)
    before = (open(path, "rb").read(), os.stat(path).st_mtime_ns)
    asked = []
    monkeypatch.setattr(sw, "run_members", lambda ms, *a, **k: asked.extend(ms) or [])
    members = sw.plan(2, [math.inf, 0.1], [D40], [0])
    for change, said in (({"velocity": 0.025}, "velocity=0.1, this sweep asks for "
                                               "velocity=0.025"),
                         ({"max_steps": 2000}, "max_steps=3000, this sweep asks for "
                                               "max_steps=2000"),
                         ({"skin": 0.2}, "skin=None, this sweep asks for skin=0.2")):
        loading = dataclasses.replace(_small_loading(), **change)
        with pytest.raises(ValueError) as e:
            sw.sweep(members, out, adir, loading=loading)
        msg = str(e.value)
        assert said in msg and member.key in msg and "\n" not in msg
        assert "--out" in msg and "delete" in msg and out + ".parts" in msg
    with pytest.raises(ValueError, match="packing='genesis', this sweep asks for "
                                         "packing='pack'"):
        sw.sweep(members, out, adir, loading=_small_loading(), packing="pack")
    assert asked == []
    assert (open(path, "rb").read(), os.stat(path).st_mtime_ns) == before
    assert sorted(os.listdir(out + ".parts")) == [member.key + ".nc"]
    assert not os.path.exists(out)
    # a part that records no settings (an older jaxdem) is not taken for one of these
    legacy = ds.copy()
    legacy.attrs = {k: v for k, v in ds.attrs.items() if k != sw.SETTINGS_ATTR}
    _save_part(out, member, legacy)
    with pytest.raises(ValueError, match="records no settings"):
        sw.sweep(members, out, adir, loading=_small_loading())
    # a part of the old rule (the bucket's smallest step) records no member_time_step
    import json
    old_rule = ds.copy()
    stamp = json.loads(ds.attrs[sw.SETTINGS_ATTR])
    del stamp["member_time_step"]
    old_rule.attrs[sw.SETTINGS_ATTR] = json.dumps(stamp)
    _save_part(out, member, old_rule)
    with pytest.raises(ValueError, match=r"member_time_step=\(not recorded\), this sweep "
                                         "asks for member_time_step='own'"):
        sw.sweep(members, out, adir, loading=_small_loading())
    assert asked == []


def test_a_truncated_part_is_rerun(tmp_path, monkeypatch):
    """Garbage bytes in OUT.parts/<key>.nc (a write killed outside the atomic rename) are not
    kept and do not crash the map: the member is run again and its file rewritten."""
    from jaxdem.studies import maps as sw
    adir = tmp_path / "disks"
    shutil.copytree(DISKS, adir)
    out = str(tmp_path / "map.nc")
    members = sw.plan(2, [math.inf], [D40], [0])
    os.makedirs(out + ".parts")
    with open(os.path.join(out + ".parts", members[0].key + ".nc"), "wb") as f:
        f.write(b"\x89HDF\r\n\x1a\n" + os.urandom(3000))
    asked = _spy_run_members(monkeypatch, sw)
    ds = sw.sweep(members, out, str(adir), loading=_small_loading())
    assert asked == members
    assert ds.attrs["members_run"] == 1 and ds.attrs["members_resumed"] == 0
    assert np.isfinite(float(ds.bts_peak.sel(beta=math.inf, diameter=D40, seed=0)))


def test_empty_and_incomplete_parts_are_rerun(tmp_path, monkeypatch):
    """A zero-length part and a netCDF file without a member's variables are deleted and
    their members asked for again (no compute: the run is stopped at its call)."""
    import xarray as xr

    from jaxdem.studies import maps as sw
    out = str(tmp_path / "map.nc")
    members = sw.plan(2, [math.inf, 0.1], [D40], [0])
    parts = out + ".parts"
    os.makedirs(parts)
    open(os.path.join(parts, members[0].key + ".nc"), "wb").close()
    xr.Dataset({"step": ("record", np.arange(3))}).to_netcdf(
        os.path.join(parts, members[1].key + ".nc"), engine="netcdf4")
    asked = []

    def spy(ms, *a, **k):
        asked.extend(ms)
        assert os.listdir(parts) == []  # deleted before the runs
        raise Stop

    monkeypatch.setattr(sw, "run_members", spy)
    with pytest.raises(Stop):
        sw.sweep(members, out, str(tmp_path), loading=_small_loading())
    assert asked == members


def test_sigterm_stops_a_sweep_with_a_resume_hint(tmp_path, monkeypatch, finished):
    """SIGTERM during the runs: SweepInterrupted (exit status 143) whose one line says how many
    members are kept and how to resume; the finished part stays, no .partial file is left,
    and the previous SIGTERM handler is back."""
    from jaxdem.studies import maps as sw
    member, ds, adir = finished
    out = str(tmp_path / "map.nc")
    members = sw.plan(2, [math.inf, 0.1], [D40], [0])
    assert members[0] == member
    path = _save_part(out, member, ds)
    calls = []

    def spy(ms, *a, **k):
        calls.append(ms)
        # a write in progress beside the map and in the parts folder
        for where, name in ((out + ".parts", members[1].key + ".nc"), (str(tmp_path), "map.nc")):
            open(os.path.join(where, f".{name}.{os.getpid()}.partial"), "wb").close()
        os.kill(os.getpid(), signal.SIGTERM)
        raise Stop  # not reached: the handler raises first

    def guard(signum, frame):  # the code before the change would let SIGTERM kill pytest
        raise Stop("SIGTERM not handled by the sweep")

    monkeypatch.setattr(sw, "run_members", spy)
    previous = signal.signal(signal.SIGTERM, guard)
    try:
        with pytest.raises(sw.SweepInterrupted) as e:
            sw.sweep(members, out, adir, loading=_small_loading())
        assert signal.getsignal(signal.SIGTERM) is guard
    finally:
        signal.signal(signal.SIGTERM, previous)
    err = e.value
    assert isinstance(err, KeyboardInterrupt) and len(calls) == 1
    assert err.signum == signal.SIGTERM and err.exit_status == 143
    assert (err.kept, err.total, err.parts) == (1, 2, out + ".parts")
    msg = str(err)
    assert "\n" not in msg and "SIGTERM" in msg and "1 of 2 members" in msg
    assert out + ".parts" in msg and "same command" in msg and "resume" in msg
    assert os.path.exists(path) and not os.path.exists(out)
    assert not [f for _, _, fs in os.walk(tmp_path) for f in fs if f.endswith(".partial")]


def test_ctrl_c_stops_a_sweep_with_exit_status_130(tmp_path, monkeypatch):
    from jaxdem.studies import maps as sw
    out = str(tmp_path / "map.nc")
    members = sw.plan(2, [math.inf], [D40], [0])

    def spy(ms, *a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(sw, "run_members", spy)
    with pytest.raises(sw.SweepInterrupted) as e:
        sw.sweep(members, out, str(tmp_path), loading=_small_loading())
    assert e.value.signum == signal.SIGINT and e.value.exit_status == 130
    assert "SIGINT" in str(e.value) and "0 of 1 members" in str(e.value)


def test_stray_partial_files_are_removed_at_the_start(tmp_path, monkeypatch):
    """Temporary files of an earlier sweep's atomic writes (beside the map and in its parts
    folder) are gone before anything runs; other files' are left alone."""
    from jaxdem.studies import maps as sw
    out = str(tmp_path / "map.nc")
    members = sw.plan(2, [math.inf], [D40], [0])
    parts = out + ".parts"
    os.makedirs(parts)
    stray = [os.path.join(parts, f".{members[0].key}.nc.999.partial"),
             os.path.join(str(tmp_path), ".map.nc.999.partial")]
    other = os.path.join(str(tmp_path), ".other.nc.999.partial")
    for p in [*stray, other]:
        with open(p, "wb") as f:
            f.write(b"half a file")
    seen = []

    def spy(ms, *a, **k):
        seen.append([os.path.exists(p) for p in stray])
        raise Stop

    monkeypatch.setattr(sw, "run_members", spy)
    with pytest.raises(Stop):
        sw.sweep(members, out, str(tmp_path), loading=_small_loading())
    assert seen == [[False, False]]
    assert os.path.exists(other)


def test_the_process_running_members_picks_its_batch_size(tmp_path, monkeypatch):
    """batch_size None reaches the process that runs the members (a Dask worker on a GPU
    picks 64, not the client's 1): run_members resolves it there, and the Dask tasks are
    whole size buckets."""
    import xarray as xr

    from jaxdem.studies import maps as sw

    adir = tmp_path / "disks"
    shutil.copytree(DISKS, adir)
    members = sw.plan(2, [math.inf, 0.1], [D40], [0])
    seen = {}

    def fake_run_tests(test, setups, batch_size=None, on_done=None, **kw):
        seen["batch_size"] = batch_size
        for k in range(len(setups)):
            on_done(k, xr.Dataset())

    monkeypatch.setattr(sw, "default_batch_size", lambda: 7)
    monkeypatch.setattr(sw, "run_tests", fake_run_tests)
    sw.run_members(members, str(adir), _small_loading(), batch_size=None)
    assert seen["batch_size"] == 7
    tasks = sw._shares(members + sw.plan(2, [0.1], [0.08], [0]), 3)
    assert [len(t) for t in tasks] == [1, 2]  # biggest bucket first, each bucket its own
