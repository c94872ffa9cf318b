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
