"""The genesis (PFC procedure: porosity, coordination, bonds at contacts, determinism) and the
assembly netCDF round trip and carving, on small boxes."""

from __future__ import annotations

import numpy as np
import pytest

from jaxdem.engine.scene import contact_pairs
from jaxdem.specimens.assembly import (
    carve_box,
    carve_cylinder,
    load,
    porosity,
    random_crop,
    save,
)
from jaxdem.specimens.genesis import make_assembly


@pytest.fixture(scope="module")
def genesis_pair():
    return (make_assembly((0.03, 0.03), seed=1),
            make_assembly((0.03, 0.03), seed=1),
            make_assembly((0.03, 0.03), seed=2))


def test_genesis_porosity_coordination_and_bonds_at_contacts(genesis_pair):
    """PFC's procedure (issue 16): the isotropic stress installed at static equilibrium, no
    floater left and none removed, the porosity and coordination of a dense frictionless
    packing, bonds exactly at the contacts."""
    a, _, _ = genesis_pair
    info = a.info
    assert info["equilibrium_reached"]
    assert info["isotropic_stress_reached_pa"] == pytest.approx(0.5e6, rel=1e-3)
    assert info["floaters_left"] == 0 and info["floaters_removed"] == 0
    assert info["floaters_before"] > 0  # there were floaters to grow
    # the interior, one mean diameter in from the walls (a 30 mm box has few particles)
    assert abs(porosity(a, margin=2.5e-3) - 0.16) < 0.015
    assert info["mechanical_coordination"] > 3.8
    # bonds only where particles touch (gap within 1e-6 mean radius), and at every contact
    tol = 1e-6 * a.radius.mean()
    i, j = a.bonds[:, 0], a.bonds[:, 1]
    gap = np.linalg.norm(a.position[j] - a.position[i], axis=1) - a.radius[i] - a.radius[j]
    assert np.all(gap <= tol)
    np.testing.assert_array_equal(a.bonds, contact_pairs(a.position, a.radius, tol))
    # the locked-in overlaps are those of 0.5 MPa on 50 GPa contacts: about 1e-5 R̄
    assert 1e-6 < info["overlap_mean_rel"] < 1e-4
    # radii stay in the Table 2.1 range, up to the isotropic-stress scaling and the growth of
    # floaters
    assert a.radius.min() > 0.75e-3 and a.radius.max() < 2.2e-3


def test_relax_square_lattice_closed_form():
    """m × m equal disks filling a box side by side: under radius scaling every contact (and
    wall contact) overlaps by δ = σL/(mK), so the factor is f = (L + (m + 1)δ)/(2mr) and each
    wall carries σ."""
    from jaxdem.specimens.relax import relax

    m, r, kn, sigma = 6, 1e-3, 5e10, 0.5e6
    side = 2 * m * r
    g = (np.arange(m) + 0.5) * 2 * r
    x = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    res = relax(x, np.full(m * m, r), (side, side), "box", sigma, kn, np.full(m * m, kn),
                force_tol=1e-6, stress_tol=1e-6)
    delta = sigma * side / (m * kn)
    assert res.converged
    assert res.factor - 1 == pytest.approx((side + (m + 1) * delta) / (2 * m * r) - 1,
                                           rel=1e-4)
    np.testing.assert_allclose(res.wall_stress, sigma, rtol=1e-4)


@pytest.mark.slow
def test_one_material_at_every_size(genesis_pair):
    """The interior of a 30 mm and a 60 mm box: porosity, coordination and the overlap
    histogram at contact agree (the wall layers excluded); the fast 'round' disk, which bonds
    across open gaps, does not pass: its bonded pairs have gaps."""
    from jaxdem.specimens.disks import disk_specimen
    from jaxdem.specimens.fabric import overlap_histogram, packing_report

    small = genesis_pair[0]
    large = make_assembly((0.06, 0.06), seed=1)
    rs, rl = packing_report(small, margin=2.5e-3), packing_report(large, margin=2.5e-3)
    assert abs(rs["porosity"] - rl["porosity"]) < 0.015
    assert abs(rs["mechanical_coordination"] - rl["mechanical_coordination"]) < 0.15
    assert rs["gap_fraction"] == rl["gap_fraction"] == 0.0
    edges = np.linspace(0.0, 1e-4, 6)
    hs = overlap_histogram(small, edges, margin=2.5e-3)
    hl = overlap_histogram(large, edges, margin=2.5e-3)
    assert np.abs(hs - hl).max() < 0.25 * hl.max()
    rnd = disk_specimen(0.04, packing="round", seed=1)
    i, j = rnd.bonds[:, 0], rnd.bonds[:, 1]
    gap = np.linalg.norm(rnd.position[j] - rnd.position[i], axis=1) - rnd.radius[i] \
        - rnd.radius[j]
    assert np.mean(gap > 1e-6 * rnd.radius.mean()) > 0.5


def test_genesis_is_deterministic_by_seed(genesis_pair):
    a, b, c = genesis_pair
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.bonds, b.bonds)
    assert a.n_particles != c.n_particles or not np.allclose(a.position, c.position)


def test_netcdf_round_trip_and_carving(tmp_path, genesis_pair):
    a, _, _ = genesis_pair
    path = tmp_path / "a.nc"
    save(a, path)
    b = load(path)
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.bonds, b.bonds)
    assert b.info["seed"] == 1 and not list(tmp_path.glob("*.partial"))
    disk = carve_cylinder(a, (0.0125, 0.0125), 0.008)
    assert np.all(np.linalg.norm(disk.position - 0.0125, axis=1) <= 0.008)
    box = carve_box(a, (0.005, 0.005), (0.02, 0.015))
    assert np.all((box.position >= (0.005, 0.005)) & (box.position <= (0.02, 0.015)))
    # every carved bond is a parent bond between the same two particles
    parent = {tuple(np.round(np.r_[a.position[i], a.position[j]], 12)) for i, j in a.bonds}
    for i, j in disk.bonds:
        assert tuple(np.round(np.r_[disk.position[i], disk.position[j]], 12)) in parent
    crop = random_crop(a, (0.01, 0.01), seed=1)
    lo, hi = crop.bounds()
    assert np.all(hi - lo <= 0.01 + 2 * a.radius.max())
    with pytest.raises(ValueError, match="does not fit"):
        random_crop(a, (0.05, 0.01), seed=1)


@pytest.mark.slow
def test_genesis_3d_cylinder_series_contacts():
    """3D inside a cylindrical wall (as the 3D specimens are made): the isotropic stress at
    equilibrium on the series contacts (K_n = 4E_c R_A R_B/(R_A + R_B)), no floater left, a
    3D jammed packing's porosity, bonds exactly at the contacts."""
    a = make_assembly((0.016, 0.016, 0.016), seed=0, container="disk")
    info = a.info
    assert info["equilibrium_reached"] and info["contact_3d"] == "series"
    assert info["isotropic_stress_reached_pa"] == pytest.approx(0.5e6, rel=1e-3)
    assert info["floaters_left"] == 0
    # the whole cylinder (walls included) is looser than a jammed interior (about 0.36)
    assert 0.33 < porosity(a, margin=0.0, region="disk") < 0.45
    tol = 1e-6 * a.radius.mean()
    np.testing.assert_array_equal(a.bonds, contact_pairs(a.position, a.radius, tol))
    assert a.coordination() > 4.5
