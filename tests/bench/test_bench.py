"""The benchmark's plumbing (not its figures: those are measured by ``jaxdem bench``)."""

import json

import pytest

from jaxdem.bench.throughput import markdown_table, run_bench, write_json


def test_unknown_part_is_refused_before_any_timing():
    with pytest.raises(ValueError, match="parts: unknown \\['nope'\\]; allowed: throughput"):
        run_bench(parts=("throughput", "nope"))


def _rec(**kw):
    base = dict(scene="s", state="intact", dtype="float64", batch=1, n_particles=1000,
                n_bonds=2000, steps_per_s=100.0, particle_steps_per_s=1e5,
                particle_steps_per_s_median=9e4, bond_steps_per_s=2e5, compile_s=1.5,
                free_contacts=7)
    base.update(kw)
    return base


def test_markdown_table_rows_and_peer_ratios(tmp_path):
    recs = [_rec(batch_speedup=1.0),
            _rec(specialisation="records", variant="off", saving=0.25),
            _rec(scene="yade-ucs", peer="yade", peer_particle_steps_per_s=4e4,
                 time_to_peak_speedup=0.5, peak_stress_ratio=1.02)]
    text = markdown_table(recs)
    assert "| s | intact | float64 | 1 | 1,000 | 2,000 | 100 | 1e+05 | 9e+04 | 1.00 |" in text
    assert "| records | off | 1 | 100 | 1e+05 | 25.0 % |" in text
    # jaxdem over the peer: 1e5 / 4e4
    assert "| yade | 4e+04 | 2.50 | 0.50 | 1.020 |" in text
    path = tmp_path / "b.json"
    write_json(recs, str(path))
    assert json.loads(path.read_text())[2]["peer"] == "yade"
    assert not (tmp_path / "b.json.tmp").exists()


def test_step_parts_times_every_piece_of_a_scene_with_free_contacts_and_walls():
    import numpy as np

    from jaxdem.bench.throughput import step_parts
    from jaxdem.engine.scene import build_scene, contact_pairs
    from jaxdem.physics.particles import make_particles
    from jaxdem.physics.walls import Wall

    g = np.arange(6) * 2e-3
    x = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2) + 1e-3
    r = np.full(len(x), 1e-3)
    bonds = contact_pairs(x, r, 1e-6)[::2]  # every other pair: the rest are free contacts
    walls = [Wall.plane((0.0, 0.0), (0.0, 1.0)),
             Wall.plane((0.0, 12e-3), (0.0, -1.0), velocity=(0.0, -0.01))]
    sc = build_scene(make_particles(x, r), bonds, walls=walls)
    parts = step_parts(sc, repeats=1, calls=1)
    assert set(parts) == {"step", "bonds", "bond_scatter", "free", "free_scatter", "rebuild",
                          "rebuild_test", "walls", "integrate"}
    assert all(np.isfinite(v) for v in parts.values()) and parts["step"] > 0


def test_default_parts_leave_out_the_map_and_the_cli_agrees():
    from jaxdem.bench.throughput import DEFAULT_PARTS, PARTS
    from jaxdem.cli.options import BENCH_DEFAULT_PARTS, BENCH_PARTS

    assert "map" in PARTS and "map" not in DEFAULT_PARTS
    assert (PARTS, DEFAULT_PARTS) == (BENCH_PARTS, BENCH_DEFAULT_PARTS)


def test_the_map_is_fig_3_3s_and_its_command_is_one_the_cli_accepts(tmp_path):
    import math

    from jaxdem.bench.map_time import map_spec, sweep_command
    from jaxdem.cli.checks import check
    from jaxdem.cli.main import parser
    from jaxdem.cli.options import fill_defaults

    full = map_spec(quick=False)
    assert full.members == 7 * 8 * 3 == 168
    assert full.betas[0] == 0.015 and math.isinf(full.betas[-1])
    assert full.diameters_mm == tuple(40.0 * k for k in range(1, 9))
    cmd = sweep_command(full, str(tmp_path / "disks"), str(tmp_path / "m.nc"), devices=2)
    assert cmd[1:3] == ["-m", "jaxdem.cli.main"]
    args = parser().parse_args(cmd[3:])
    fill_defaults(args)
    check(args)
    assert args.test == "brazilian" and args.loading == "thesis" and args.cpu_devices == 2
    assert args.beta == list(full.betas) and args.seeds == [0, 1, 2]
    assert [round(d, 9) for d in args.diameter_mm] == list(full.diameters_mm)
    quick = map_spec(quick=True)
    one = sweep_command(quick, "d", "m.nc", devices=1)
    assert "--cpu-devices" not in one and quick.members == 4


def test_map_row_sums_the_members_particle_steps_and_tables_them():
    import math

    import numpy as np
    import xarray as xr

    from jaxdem.bench.map_time import map_row, map_spec

    spec = map_spec(quick=True)  # 2 beta x 2 D x 1 seed
    dims = ("beta", "diameter", "seed")
    shape = (2, 2, 1)
    n = np.array([214.0, 854.0]).reshape(1, 2, 1) * np.ones(shape)
    steps = np.array([[1000.0, 2000.0], [3000.0, 4000.0]]).reshape(shape)
    ds = xr.Dataset({"n_particles": (dims, n), "steps": (dims, steps),
                     "stepping_time": (dims, np.full(shape, 2.5)),
                     "kinetic_fraction_at_peak": (dims, np.array([1e-3, 4e-3, 2e-3, 3e-3])
                                                  .reshape(shape))})
    r = map_row(spec, ds, wall_s=100.0, genesis_s=0.0, made=0, devices=2)
    want = 214 * 1000 + 854 * 2000 + 214 * 3000 + 854 * 4000
    assert r["particle_steps"] == want and math.isclose(r["particle_steps_per_s"], want / 100)
    assert r["member_stepping_s"] == 10.0 and r["largest_particles"] == 854
    assert r["kinetic_fraction_at_peak_max"] == 4e-3 and r["meets_goal"]
    assert not map_row(spec, ds, 7201.0, 0.0, 0, 2)["meets_goal"]
    text = markdown_table([_rec(), r])
    assert "| brazilian2d | thesis | 2 | 40–80 | 1 | 4 | 2 | 100 | 7200 |" in text


def test_make_disks_makes_only_the_disks_found_neither_in_the_folder_nor_shipped(tmp_path,
                                                                                 monkeypatch):
    import jaxdem.specimens.disks as disks
    from jaxdem.bench.map_time import MapSpec, make_disks

    shipped = disks.found_disk(tmp_path, 2, 0.04, 0)
    assert shipped is not None and str(tmp_path) not in shipped  # the shipped 40 mm disk
    assert disks.found_disk(tmp_path, 2, 0.037, 0) is None
    (tmp_path / "disk2d_D37mm_seed0.nc").write_bytes(b"")  # a kept disk is found first
    assert disks.found_disk(tmp_path, 2, 0.037, 0) == str(tmp_path / "disk2d_D37mm_seed0.nc")
    made = []
    monkeypatch.setattr(disks, "cached_disk", lambda d, dim, dia, s, p: made.append((dia, s)))
    _, n = make_disks(MapSpec((0.1,), (37.0, 40.0), 3), str(tmp_path))
    # 37 mm seed 0 is kept, the 40 mm seeds 0 and 1 are shipped
    assert n == 3 and sorted(made) == [(0.037, 1), (0.037, 2), (0.04, 2)]
