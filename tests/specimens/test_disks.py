"""Brazilian disks: packed and round-rim disks (bonded, round, reproducible, smooth rim) and the
disk porosity against lattice closed forms."""

import numpy as np
import pytest
from helpers import D40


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
