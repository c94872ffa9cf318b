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
    kw = dict(round_steps=2000)
    return (make_assembly((0.025, 0.025), seed=3, **kw),
            make_assembly((0.025, 0.025), seed=3, **kw),
            make_assembly((0.025, 0.025), seed=4, **kw))


def test_genesis_porosity_coordination_and_bonds_at_contacts(genesis_pair):
    a, _, _ = genesis_pair
    assert a.info["equilibrium_reached"]
    # the isotropic stress was installed within the tolerance
    assert a.info["isotropic_stress_reached_pa"] == pytest.approx(0.5e6, rel=0.05)
    assert 0.10 < porosity(a) < 0.25
    assert 3.0 < a.coordination() < 4.5
    # bonds only where particles touch (gap within 1e-6 mean radius), and at every contact
    tol = 1e-6 * a.radius.mean()
    i, j = a.bonds[:, 0], a.bonds[:, 1]
    gap = np.linalg.norm(a.position[j] - a.position[i], axis=1) - a.radius[i] - a.radius[j]
    assert np.all(gap <= tol)
    np.testing.assert_array_equal(a.bonds, contact_pairs(a.position, a.radius, tol))
    # radii stay in the Table 2.1 range, up to the small isotropic-stress scaling and the
    # growth of floaters
    assert a.radius.min() > 0.75e-3 and a.radius.max() < 1.9e-3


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
    assert b.info["seed"] == 3 and not list(tmp_path.glob("*.partial"))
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
