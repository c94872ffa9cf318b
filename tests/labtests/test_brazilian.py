"""The Brazilian test, its failure-mechanism read-outs, and batched β × D maps (issue 4)."""

import dataclasses
import math
import os
import shutil

import numpy as np
import pytest

from jaxdem.analysis.mechanisms import SCENARIOS, classify_scenario, crack_initiation
from jaxdem.specimens.assembly import load
from jaxdem.specimens.shipped import shipped_dir

DISKS = str(shipped_dir() / "disks")
D40 = 0.04


def _disk(seed: int):
    return load(os.path.join(DISKS, f"disk2d_D40mm_seed{seed}.nc"))


# --- the scenario rule on hand-made crack catalogs ------------------------------------------

def _catalog(first_xy, later_xy, d=0.28):
    """Cracks: the ``first_xy`` points break first, then ``later_xy`` (disk centred at 0)."""
    pos = np.vstack([first_xy, later_xy])
    step = np.arange(len(pos))
    return pos, step


RNG = np.random.default_rng(0)
D = 0.28


def _near(point, n, spread):
    return np.asarray(point) + RNG.normal(0.0, spread, (n, 2))


def test_scenario_I_centre_cracks_first():
    pos, step = _catalog(_near((0, 0), 30, 0.02), _near((0, 0.13), 270, 0.005))
    out = classify_scenario(pos, step, np.zeros(2), D)
    assert out["scenario"] == "I" and out["n_used"] == 30 and out["f_centre"] == 1.0


def test_scenario_II_wall_cracks_first_and_order_matters():
    walls = np.vstack([_near((0, 0.135), 15, 0.005), _near((0, -0.135), 15, 0.005)])
    pos, step = _catalog(walls, _near((0, 0), 270, 0.02))
    assert classify_scenario(pos, step, np.zeros(2), D)["scenario"] == "II"
    # the same cracks breaking in the opposite order make a Scenario I
    assert classify_scenario(pos, step[::-1], np.zeros(2), D)["scenario"] == "I"


def test_scenario_transition_and_undetermined():
    mixed = np.vstack([_near((0, 0), 15, 0.01), _near((0, 0.135), 15, 0.005)])
    pos, step = _catalog(mixed, _near((0.05, 0.05), 270, 0.001))
    out = classify_scenario(pos, step, np.zeros(2), D)
    assert out["scenario"] == "transition" and 0.4 < out["f_centre"] < 0.6
    few = classify_scenario(pos[:19], step[:19], np.zeros(2), D)
    assert few["scenario"] == "undetermined"
    assert set(SCENARIOS) == {"I", "II", "transition", "undetermined"}


# --- the crack-initiation detector on synthetic histories -----------------------------------

def test_initiation_at_the_change_of_slope_of_nb_over_nd():
    step = np.arange(0, 30000, 100.0)
    nd = 50 + step / 10.0
    knee = 18000.0
    ratio = np.where(step < knee, 0.02 + 1e-7 * step, 0.02 + 1e-7 * knee + 4e-6 * (step - knee))
    nb = ratio * nd
    nb[step < 3000] = 0.0
    stress = 1e6 * np.minimum(step / 1000.0, 25.0) + 1e3 * step / 30000  # peak at the end
    out = crack_initiation(step, nb, nd, stress)
    assert out["quantity"] == "N_b/N_d"
    assert abs(out["step"] - knee) <= 400
    assert out["stress"] == pytest.approx(stress[out["index"]])


def test_initiation_with_brittle_bonds_reads_nb_and_three_segments():
    step = np.arange(0, 20000, 50.0)
    # N_b: slow random breaks, then a kink at 8,000 (damage zones), then linear crack growth
    # from 14,000 to the peak
    nb = np.piecewise(step, [step < 8000, (step >= 8000) & (step < 14000), step >= 14000],
                      [lambda s: 1e-3 * s, lambda s: 8 + 5e-3 * (s - 8000),
                       lambda s: 38 + 3e-2 * (s - 14000)])
    nb = np.floor(nb)
    stress = step.copy()
    out = crack_initiation(step, nb, np.zeros_like(nb), stress)
    assert out["quantity"] == "N_b"
    assert out["segments"] >= 2
    assert abs(out["step"] - 14000) <= 500


def test_initiation_is_undefined_without_cracks_before_the_peak():
    step = np.arange(100.0)
    out = crack_initiation(step, np.zeros(100), np.zeros(100), np.sin(step / 30))
    assert out["index"] == -1 and math.isnan(out["stress"])


# --- runs on a 40 mm disk (171 disks) ---------------------------------------------------------

@pytest.fixture(scope="module")
def runs():
    from jaxdem.labtests.brazilian import brazilian

    a = _disk(0)
    return {b: brazilian(a, beta=b) for b in (0.015, math.inf)}


def test_brazilian_readouts(runs):
    for beta, ds in runs.items():
        at = ds.attrs
        d, t = at["diameter_m"], at["thickness_m"]
        assert d == pytest.approx(D40, rel=0.02) and t == 1.0
        np.testing.assert_allclose(ds.nominal_stress, 2 * ds.force / (math.pi * d * t))
        k = at["peak_index"]
        assert at["bts_peak_pa"] == pytest.approx(float(ds.nominal_stress.max()))
        assert float(ds.nominal_stress[-1]) < 0.7 * at["bts_peak_pa"]  # ran past the peak
        assert at["stopped_by"] == "stop condition"
        assert at["scenario"] in SCENARIOS
        assert int(ds.n_broken[-1]) == ds.sizes["crack"] > 0
        assert np.all(np.diff(ds.displacement.values[:k]) >= -1e-9)  # walls approach
        if beta == math.inf:
            assert int(ds.n_damaged.max()) == 0  # brittle bonds never soften
        # seated first: the loading starts from the seating stress, 0.02 MPa (±25 %)
        assert at["seating_steps"] > 0 and at["seating_stress_pa"] == 0.02e6
        assert float(ds.nominal_stress[0]) == pytest.approx(0.02e6, rel=0.3)


def test_bts_rises_as_beta_falls(runs):
    """Section 3.3.2: BTS increases as β decreases (13.13 > 6.45 MPa at D = 280 mm)."""
    assert runs[0.015].attrs["bts_peak_pa"] > 1.5 * runs[math.inf].attrs["bts_peak_pa"]
    assert int(runs[0.015].n_damaged.max()) > 0


def test_frictionless_walls_let_the_disk_spin_and_lose_its_load():
    """Why the loading walls have friction (brazilian.default_loading): between frictionless
    walls the 40 mm disk spins up and its load falls far below what it carried, with no
    bond broken; with friction 0.5 the same disk fails by cracking."""
    from jaxdem.labtests.brazilian import brazilian, default_loading

    a = _disk(0)
    free = brazilian(a, beta=math.inf, loading=dataclasses.replace(default_loading(),
                                                                    wall_friction=0.0))
    assert int(free.n_broken[-1]) == 0
    assert float(free.nominal_stress[-1]) < 0.35 * free.attrs["bts_peak_pa"]


def test_packed_disk_is_bonded_round_and_reproducible():
    from jaxdem.specimens.disks import disk_geometry, disk_specimen

    a = disk_specimen(D40, packing="pack", seed=3)
    b = disk_specimen(D40, packing="pack", seed=3)
    np.testing.assert_array_equal(a.position, b.position)
    deg = np.bincount(a.bonds.ravel(), minlength=a.n_particles)
    assert deg.min() >= 2 and a.coordination() > 3.5
    g = disk_geometry(a)
    rho = np.linalg.norm(a.position - g.centre, axis=1) + a.radius
    assert rho.max() <= 0.5 * D40 * (1 + 1e-9) and g.diameter > 0.95 * D40
    assert 0.15 < a.info["porosity"] < 0.3
    with pytest.raises(ValueError, match="packing"):
        disk_specimen(D40, packing="hexagonal")


def _rim_roughness(a) -> float:
    """Mean depth [m] of the rim below the disk's circle: along 360 rays from the centre,
    how far inside the circle the outermost particle surface on the ray lies."""
    from jaxdem.specimens.disks import disk_geometry

    g = disk_geometry(a)
    d = a.position[:, :2] - g.centre[:2]
    phi = np.linspace(0.0, 2.0 * np.pi, 360, endpoint=False)
    e = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    along = d @ e.T  # [n, rays]
    across = np.abs(d[:, :1] * e[:, 1] - d[:, 1:] * e[:, 0])
    hit = across < a.radius[:, None]
    reach = np.where(hit, along + np.sqrt(np.maximum(a.radius[:, None] ** 2 - across**2, 0)),
                     -np.inf)
    return float(np.mean(0.5 * g.diameter - reach.max(axis=0)))


def test_round_packing_has_a_smooth_rim():
    """'round' packs inside the rim: its edge lies closer to the circle than a carved disk's,
    with the same bonding rules, the same porosity range and about as many particles."""
    from jaxdem.specimens.disks import disk_specimen
    from jaxdem.specimens.genesis import pack_box

    carved = disk_specimen(D40, packing="pack", seed=3)
    rnd = disk_specimen(D40, packing="round", seed=3)
    assert rnd.info["packing"] == "round"
    deg = np.bincount(rnd.bonds.ravel(), minlength=rnd.n_particles)
    assert deg.min() >= 2 and rnd.coordination() > 3.5
    assert 0.15 < rnd.info["porosity"] < 0.3
    assert 0.85 < rnd.n_particles / carved.n_particles < 1.25
    assert _rim_roughness(rnd) < 0.5 * _rim_roughness(carved)
    with pytest.raises(ValueError, match="container"):
        pack_box((0.04, 0.05), container="disk")
    with pytest.raises(ValueError, match="container"):
        pack_box((0.04, 0.04), container="ring")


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


# --- batched, padded members; resume; Dask ---------------------------------------------------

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


def test_3d_disk_between_plane_strain_walls():
    """3D: a 10 mm slice (310 spheres) between the loading walls and the frictionless front
    and back walls: the Eq. 13 read-out with t = 10 mm, cracks located in 3D."""
    from jaxdem.labtests.brazilian import brazilian, default_loading

    a = load(os.path.join(DISKS, "disk3d_D24mm_t10mm_seed0.nc"))
    ds = brazilian(a, beta=math.inf, loading=dataclasses.replace(
        default_loading(), max_steps=20_000, record_every=200))
    at = ds.attrs
    assert at["dim"] == 3 and at["thickness_m"] == pytest.approx(0.01, rel=0.01)
    assert ds.crack_position.shape[-1] == 3
    assert float(ds.nominal_stress.max()) > 0.1e6
    np.testing.assert_allclose(ds.nominal_stress,
                               2 * ds.force / (math.pi * at["diameter_m"] * at["thickness_m"]))
    assert at["steps"] == 20_000 and at["stopped_by"] == "steps"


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


def test_cli_brazilian_writes_the_attributes_users_read(tmp_path):
    import xarray as xr

    from jaxdem.cli.main import main

    out = tmp_path / "disk.nc"
    rc = main(["brazilian", "--dim", "2", "--beta", "inf", "--assembly",
               os.path.join(DISKS, "disk2d_D40mm_seed0.nc"), "--max-steps", "3000",
               "--wall-speed-m-per-s", "0.1", "--out", str(out)])
    assert rc == 0
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.attrs["scenario"] in SCENARIOS
        assert ds.attrs["bts_peak_pa"] > 0 and "bts_initiation_pa" in ds.attrs
        assert {"displacement", "force", "nominal_stress", "n_damaged", "n_broken"} <= set(ds)
    with pytest.raises(SystemExit):
        main(["sweep", "brazilian", "--beta", "0.1,x", "--out", str(tmp_path / "m.nc")])


def _lattice_disk(dim: int, diameter: float, r: float, layers: int = 4):
    """Equal particles of radius r touching on a lattice (2D triangular, 3D simple cubic in
    ``layers`` layers), cut to a disk of ``diameter``."""
    from jaxdem.specimens.assembly import Assembly

    n = int(diameter / (2 * r)) + 2
    if dim == 2:
        ii, jj = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
        xy = np.stack([2 * r * (ii + 0.5 * (jj % 2)), np.sqrt(3) * r * jj], -1).reshape(-1, 2)
        x = xy
    else:
        ii, jj, kk = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), np.arange(layers),
                                 indexing="ij")
        x = np.stack([2 * r * ii, 2 * r * jj, r + 2 * r * kk], -1).reshape(-1, 3)
    keep = np.linalg.norm(x[:, :2], axis=1) + r <= 0.5 * diameter
    x = x[keep]
    return Assembly(x, np.full(len(x), r), np.zeros((0, 2), np.int64), 2630.0, {})


def test_disk_porosity_of_lattices_against_closed_form():
    """A disk of touching equal disks on a triangular lattice has porosity 1 − π/(2√3) =
    0.0931; a slice of a simple cubic lattice of spheres 1 − π/6 = 0.4764. The bounding-box
    measure counts the empty corners outside the rim."""
    from jaxdem.specimens.assembly import porosity

    # large enough that the lattice's rows cut by the square's edges weigh little (at
    # D = 0.1 m the counted centres give 0.064)
    flat = _lattice_disk(2, 0.4, 1e-3)
    assert porosity(flat, region="disk") == pytest.approx(1 - np.pi / (2 * np.sqrt(3)), abs=0.01)
    assert porosity(flat) > 0.2
    slab = _lattice_disk(3, 0.2, 1e-3)
    assert porosity(slab, region="disk") == pytest.approx(1 - np.pi / 6, abs=0.01)
    with pytest.raises(ValueError, match="margin"):
        porosity(flat, margin=0.2, region="disk")
    with pytest.raises(ValueError, match="region"):
        porosity(flat, region="ring")
