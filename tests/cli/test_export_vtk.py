"""jaxdem export-vtk: ParaView files of an assembly and of a test result, with the CLI's
refusals (an existing file without --force, a map file)."""

from __future__ import annotations

import pytest
import xarray as xr
from helpers import REPO

from jaxdem.cli.main import main
from jaxdem.engine.records import crack_variables
from jaxdem.specimens.shipped import shipped_path

meshio = pytest.importorskip("meshio")


def test_export_vtk_of_an_assembly_writes_its_particles_and_bonds(tmp_path, capsys):
    rc = main(["export-vtk", str(shipped_path("rect2d_25x50mm_seed0.nc")), "--out-dir",
               str(tmp_path / "vtk")])
    assert rc == 0
    parts = meshio.read(tmp_path / "vtk" / "rect2d_25x50mm_seed0_particles.vtu")
    bonds = meshio.read(tmp_path / "vtk" / "rect2d_25x50mm_seed0_bonds.vtu")
    assert parts.points.shape == (212, 3) and abs(parts.points[:, 2]).max() == 0.0
    assert sum(len(c.data) for c in bonds.cells) == 377
    assert "wrote" in capsys.readouterr().out


def _result(path, n=3):
    import numpy as np

    cat = {"step": np.arange(n) * 10, "mode": np.ones(n), "position": np.full((n, 2), 0.01),
           "normal": np.tile([1.0, 0.0], (n, 1)), "rbar": np.full(n, 1e-3),
           "damage": np.ones(n), "energy": np.full(n, 1e-4)}
    ds = xr.Dataset(crack_variables(cat), coords={"axis": ["x", "y"]},
                    attrs={"test": "unconfined tension", "dt_s": 1e-7})
    ds.to_netcdf(path)


def test_export_vtk_of_a_result_writes_its_cracks_and_refuses_to_overwrite(tmp_path, capsys):
    res = tmp_path / "run.nc"
    _result(res)
    assert main(["export-vtk", str(res)]) == 0
    cracks = meshio.read(tmp_path / "run_cracks.vtu")
    assert sum(len(c.data) for c in cracks.cells) == 3
    with pytest.raises(SystemExit) as e:
        main(["export-vtk", str(res)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--force" in err[0]
    assert main(["export-vtk", str(res), "--force"]) == 0


def test_export_vtk_refuses_a_map_file_in_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["export-vtk", str(REPO / "results" / "brazilian_map_small.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "neither an assembly nor" in err[0]
