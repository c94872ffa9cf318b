"""The YADE peer scene's jaxdem side, without YADE: reading a packing file, the cylinder cut,
the bonded pairs, the platen layers, the stop rule and the RESULT-line parser."""

from __future__ import annotations

import numpy as np
import pytest

from jaxdem.bench.peers import (
    QUICK,
    UcsSpec,
    bond_pairs,
    cylinder_assembly,
    first_stop,
    in_cylinder,
    jcfpm_stiffness,
    parse_result_line,
    platen_layers,
    read_spheres,
)

# x y z r [clump id] in m, as SpherePack.save writes them; a cylinder R = 10 mm, H = 20 mm
SPHERES = """\
# hand-written packing
0 0 0.005 0.001 -1
0 0 0.0069 0.001 -1
0.00205 0 0.005 0.001
0.0095 0 0.005 0.001 -1
0 0 0.0005 0.001 -1
0.0085 0 0.005 0.001 -1
0 0 0.0195 0.0004 -1
0 0 0.0012 0.001 -1
"""
# A, B (overlaps A by 0.1 mm), C (0.05 mm gap to A), D (sticks out of the side; touches F),
# E (sticks out of the bottom; touches H), F, G (top, alone), H (bottom)


@pytest.fixture
def packfile(tmp_path):
    p = tmp_path / "sample.spheres"
    p.write_text(SPHERES)
    return p


def test_read_cut_and_bond(packfile):
    x, r = read_spheres(packfile)
    assert x.shape == (8, 3) and r.shape == (8,)
    assert r[6] == pytest.approx(0.4e-3)
    keep = in_cylinder(x, r, 0.010, 0.020)
    np.testing.assert_array_equal(keep, [1, 1, 1, 0, 0, 1, 1, 1])
    spec = UcsSpec(radius_cyl=0.010, height=0.020)
    xc, rc, pairs, kept = cylinder_assembly(x, r, spec)
    assert len(rc) == 6
    np.testing.assert_array_equal(kept, keep)
    # touching only: A-B; D-F and E-H are gone with D and E
    np.testing.assert_array_equal(pairs, [[0, 1]])
    # interaction radius 1.1: A-C (gap 0.05 mm < 0.1 × 2 mm) as well, B-C not (2.80 mm)
    np.testing.assert_array_equal(bond_pairs(xc, rc, 1.1), [[0, 1], [0, 2]])
    # the cut kept A, B, C, F, G, H: H (index 5) is the bottom layer, G (index 4) the top one
    bottom, top = platen_layers(xc, rc, 2.2)
    np.testing.assert_array_equal(np.nonzero(bottom)[0], [5])
    np.testing.assert_array_equal(np.nonzero(top)[0], [4])


def test_bond_pairs_against_brute_force():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 0.01, (300, 3))
    r = rng.uniform(0.4e-3, 0.8e-3, 300)
    for intr in (1.0, 1.2):
        d = np.linalg.norm(x[:, None] - x[None], axis=-1)
        i, j = np.nonzero(np.triu(d <= intr * (r[:, None] + r[None]), 1))
        np.testing.assert_array_equal(bond_pairs(x, r, intr), np.stack([i, j], 1))


def test_jcfpm_stiffness_and_quick_spec():
    kn, ks = jcfpm_stiffness(np.array([1e-3]), np.array([1e-3]), 50e9, 0.4)
    assert kn[0] == pytest.approx(50e9 * 1e-3) and ks[0] == pytest.approx(0.4 * kn[0])
    env = QUICK.env()
    assert float(env["RADIUS_CYL"]) == 0.01 and float(env["HEIGHT"]) == 0.04
    assert env["INTR"] == "1.0" and int(env["NPERI"]) > 1300


def test_result_line_parser_and_stop_rule():
    out = ("Welcome to Yade 2023.02a\nN=5213 bonds=10965\n"
           'RESULT {"mode": "pack", "N": 1}\n'
           'RESULT {"mode": "ucs", "N": 5213, "bonds0": 10965, "peak_MPa": 14.5, '
           '"particle_steps_per_s": 1.47e6, "E50_GPa": null}\n')
    res = parse_result_line(out)
    assert res["mode"] == "ucs" and res["bonds0"] == 10965 and res["E50_GPa"] is None
    with pytest.raises(ValueError):
        parse_result_line("no result here\n")
    s = 1e6 * np.array([0, 5, 10, 14, 12, 11, 10, 9, 5])
    e = np.linspace(0, 1e-3, len(s))
    broken = np.array([0, 0, 1, 5, 20, 30, 40, 50, 60])
    # 80 % of 14 MPa is 11.2: record 5 (11 MPa) qualifies once 1 % of 1,000 bonds are broken
    assert first_stop(s, e, broken, 1000, 0.8) == (5, 3)
    assert first_stop(s, e, broken, 4000, 0.8) == (7, 3)  # needs more than 40 broken
    assert first_stop(s, e, np.zeros_like(broken), 1000, 0.8) == (None, 3)


def test_the_twin_steps_at_half_its_spectral_limit_with_the_spectral_rule():
    import jax

    jax.config.update("jax_enable_x64", True)
    from jaxdem.bench.peers import build_peer_scene

    r = 1e-3  # a simple-cubic stack of touching spheres, 3 x 3 x 6, inside R = 10, H = 12 mm
    g = np.arange(3) * 2 * r - 2 * r
    x = np.array([(a, b, r + 2 * r * k) for a in g for b in g for k in range(6)])
    spec = UcsSpec(radius_cyl=0.010, height=0.012)
    own = build_peer_scene((x, np.full(len(x), r)), spec, dt_rule="own")
    spectral = build_peer_scene((x, np.full(len(x), r)), spec, dt_rule="spectral")
    assert spectral.scene.dt_crit > own.scene.dt_crit  # PFC's estimate is a lower bound
    assert float(spectral.scene.params.dt) == pytest.approx(0.5 * spectral.scene.dt_crit,
                                                            rel=1e-12)
    with pytest.raises(ValueError, match="dt_rule must be one of"):
        build_peer_scene((x, np.full(len(x), r)), spec, dt_rule="yade")
