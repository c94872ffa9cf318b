"""ParaView export (jaxdem.plots.vtk): an assembly's particles and bonds, a test's cracks, read
back with meshio; 2D padded with z = 0; one-line errors, the missing-meshio message."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import xarray as xr

from jaxdem.common.netcdf import write_netcdf
from jaxdem.engine.records import crack_variables
from jaxdem.plots import vtk
from jaxdem.specimens.assembly import Assembly, save


@pytest.fixture
def meshio():
    return pytest.importorskip("meshio")


def lattice(dim: int, n: int = 4, r: float = 1e-3) -> Assembly:
    """A square (cubic) lattice of n^dim touching particles with slightly varied radii, bonded
    to the neighbours along each axis."""
    idx = np.stack(np.meshgrid(*[np.arange(n)] * dim, indexing="ij"), -1).reshape(-1, dim)
    pos = 2.0 * r * idx + 0.01
    rad = r * (1.0 + 0.01 * np.arange(len(pos)))
    flat = {tuple(p): k for k, p in enumerate(idx)}
    bonds = [(k, flat[q]) for k, p in enumerate(idx) for ax in range(dim)
             if (q := tuple(p + np.eye(dim, dtype=int)[ax])) in flat]
    return Assembly(pos, rad, np.array(bonds, np.int64), info={"seed": 0})


def result_file(path, dim: int, c: int = 9, dt: float = 2e-7):
    """A result-like file holding a crack catalog (as jaxdem.labtests.result writes it)."""
    rng = np.random.default_rng(dim)
    nrm = rng.normal(size=(c, dim))
    nrm[:1] = 0.0  # a degenerate normal still gives a cell
    cat = dict(step=np.sort(rng.integers(100, 5000, c)), mode=rng.integers(1, 3, c),
               position=rng.uniform(0.0, 0.05, (c, dim)), normal=nrm,
               rbar=rng.uniform(0.5e-3, 1.5e-3, c), damage=rng.uniform(0.0, 1.0, c),
               energy=rng.uniform(1e-6, 1e-4, c))
    ds = xr.Dataset(crack_variables(cat), coords={"axis": list("xyz"[:dim])},
                    attrs={"test": "uniaxial", "dim": dim, "dt_s": dt})
    write_netcdf(ds, path)
    return cat


def only_outputs(folder, names):
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)  # no .partial left


@pytest.mark.parametrize("dim", [2, 3])
def test_assembly_particles_and_bonds(tmp_path, meshio, dim):
    a = lattice(dim)
    src = tmp_path / "lat.nc"
    save(a, src)
    out = tmp_path / "vtk"
    r = vtk.export_vtk(src, out)
    assert r.kind == "assembly" and list(r) == [str(out / "lat_particles.vtu"),
                                                str(out / "lat_bonds.vtu")]
    assert len(r) == 2 and f"{a.n_particles} particles" in r.note
    only_outputs(out, ["lat_particles.vtu", "lat_bonds.vtu"])
    part, bond = meshio.read(r[0]), meshio.read(r[1])
    for m in (part, bond):
        assert m.points.shape == (a.n_particles, 3)
        np.testing.assert_array_equal(m.points[:, :dim], a.position)
        np.testing.assert_array_equal(m.point_data["radius"], a.radius)
    if dim == 2:
        assert np.all(part.points[:, 2] == 0.0)
    (cb,) = part.cells
    assert cb.type == "vertex"
    np.testing.assert_array_equal(cb.data.ravel(), np.arange(a.n_particles))
    (cb,) = bond.cells
    assert cb.type == "line" and len(cb.data) == a.n_bonds
    np.testing.assert_array_equal(cb.data, a.bonds)


def test_assembly_default_folder_and_overwrite(tmp_path, meshio):
    src = tmp_path / "lat.nc"
    save(lattice(2), src)
    assert vtk.vtk_paths(src) == [str(tmp_path / "lat_particles.vtu"),
                                  str(tmp_path / "lat_bonds.vtu")]
    r = vtk.export_vtk(src)
    assert list(r) == vtk.vtk_paths(src)
    with pytest.raises(FileExistsError, match="lat_particles.vtu: exists"):
        vtk.export_vtk(src, overwrite=False)
    assert list(vtk.export_vtk(src, overwrite=True)) == list(r)


def test_result_cracks_2d_segments(tmp_path, meshio):
    src = tmp_path / "run.nc"
    cat = result_file(src, 2, dt=2e-7)
    r = vtk.export_vtk(src, tmp_path / "out")
    assert r.kind == "result" and [p.rsplit("/", 1)[1] for p in r] == ["run_cracks.vtu"]
    assert "cracks only" in r.note and "no particle positions" in r.note
    only_outputs(tmp_path / "out", ["run_cracks.vtu"])
    m = meshio.read(r[0])
    (cb,) = m.cells
    c = len(cat["step"])
    assert cb.type == "line" and cb.data.shape == (c, 2) and m.points.shape == (2 * c, 3)
    assert np.all(m.points[:, 2] == 0.0)
    seg = m.points[cb.data][:, :, :2]  # [c, 2, 2]
    np.testing.assert_allclose(seg.mean(axis=1), cat["position"], rtol=0, atol=1e-15)
    d = seg[:, 1] - seg[:, 0]
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 2 * cat["rbar"], rtol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", d, cat["normal"]), 0.0, atol=1e-15)
    cd = {k: v[0] for k, v in m.cell_data.items()}
    np.testing.assert_array_equal(cd["step"], cat["step"])
    np.testing.assert_array_equal(cd["mode"], cat["mode"])
    np.testing.assert_array_equal(cd["energy"], cat["energy"])
    np.testing.assert_array_equal(cd["damage"], cat["damage"])
    np.testing.assert_array_equal(cd["rbar"], cat["rbar"])
    np.testing.assert_allclose(cd["time"], cat["step"] * 2e-7, rtol=1e-15)
    np.testing.assert_array_equal(cd["normal"][:, :2], cat["normal"])
    assert np.all(cd["normal"][:, 2] == 0.0)


def test_result_cracks_3d_polygons(tmp_path, meshio):
    src = tmp_path / "run3.nc"
    cat = result_file(src, 3)
    r = vtk.export_vtk(src, tmp_path, disk_sides=8)
    m = meshio.read(r[0])
    (cb,) = m.cells
    c = len(cat["step"])
    assert cb.type == "polygon" and cb.data.shape == (c, 8)
    ring = m.points[cb.data]  # [c, 8, 3]
    np.testing.assert_allclose(ring.mean(axis=1), cat["position"], rtol=0, atol=1e-15)
    arm = ring - cat["position"][:, None, :]
    np.testing.assert_allclose(np.linalg.norm(arm, axis=2),
                               np.broadcast_to(cat["rbar"][:, None], (c, 8)), rtol=1e-12)
    nrm = cat["normal"].copy()
    nrm[0] = (0.0, 0.0, 1.0)  # the degenerate normal's disk lies in the x-y plane
    np.testing.assert_allclose(np.einsum("cki,ci->ck", arm, nrm), 0.0, atol=1e-15)
    np.testing.assert_array_equal(m.cell_data["step"][0], cat["step"])
    np.testing.assert_array_equal(m.cell_data["mode"][0], cat["mode"])


def test_result_cracks_as_vertices(tmp_path, meshio):
    src = tmp_path / "run.nc"
    cat = result_file(src, 2)
    m = meshio.read(vtk.export_vtk(src, tmp_path, crack_cells_as="vertex")[0])
    (cb,) = m.cells
    assert cb.type == "vertex" and len(cb.data) == len(cat["step"])
    np.testing.assert_array_equal(m.points[cb.data.ravel(), :2], cat["position"])
    assert np.all(m.points[:, 2] == 0.0)


def test_result_without_cracks_writes_nothing(tmp_path, meshio):
    src = tmp_path / "quiet.nc"
    result_file(src, 2, c=0)
    r = vtk.export_vtk(src, tmp_path / "out")
    assert list(r) == [] and "no cracks" in r.note and "nothing written" in r.note


def test_refusals(tmp_path, meshio):
    with pytest.raises(FileNotFoundError, match="no such file"):
        vtk.export_vtk(tmp_path / "absent.nc", tmp_path)
    with pytest.raises(IsADirectoryError, match="is a directory"):
        vtk.export_vtk(tmp_path, tmp_path)
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    with pytest.raises(ValueError, match="not a readable netCDF file"):
        vtk.export_vtk(junk, tmp_path)
    other = tmp_path / "other.nc"
    write_netcdf(xr.Dataset({"force": ("record", np.zeros(3))}), other)
    with pytest.raises(ValueError, match="neither an assembly .* nor a test result"):
        vtk.export_vtk(other, tmp_path)
    sweep = tmp_path / "map.nc"  # crack catalogs over (seed, crack): a map, not one test
    v = crack_variables(dict(step=np.zeros(2), mode=np.ones(2), position=np.zeros((2, 2)),
                             normal=np.ones((2, 2)), rbar=np.ones(2), damage=np.ones(2),
                             energy=np.ones(2)))
    write_netcdf(xr.Dataset({k: (("seed",) + (t[0] if isinstance(t[0], tuple) else (t[0],)),
                                 t[1][None]) for k, t in v.items()}), sweep)
    with pytest.raises(ValueError, match="one test's result file"):
        vtk.export_vtk(sweep, tmp_path)
    src = tmp_path / "lat.nc"
    save(lattice(2), src)
    with pytest.raises(ValueError, match="crack_cells_as"):
        vtk.export_vtk(src, tmp_path, crack_cells_as="disk")
    with pytest.raises(ValueError, match="disk_sides"):
        vtk.export_vtk(src, tmp_path, disk_sides=2)
    with pytest.raises(NotADirectoryError, match="not a directory"):
        vtk.export_vtk(src, junk)
    only_outputs(tmp_path, ["junk.nc", "other.nc", "map.nc", "lat.nc"])  # nothing written


def test_meshio_missing(tmp_path, monkeypatch):
    src = tmp_path / "lat.nc"
    save(lattice(2), src)
    monkeypatch.setitem(sys.modules, "meshio", None)
    with pytest.raises(ImportError) as e:
        vtk.export_vtk(src, tmp_path)
    assert str(e.value) == "export_vtk needs meshio: pip install 'jaxdem[vtk]'"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lat.nc"]
