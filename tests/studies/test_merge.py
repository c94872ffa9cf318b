"""Merging maps run separately (jaxdem.studies.maps.merge_maps, ``jaxdem merge``), on the
shipped map
``results/brazilian_map_small.nc`` (β = 0.015, 0.1, ∞; D = 40, 80 mm; seed 0): no compute."""


import numpy as np
import pytest
import xarray as xr
from helpers import REPO

from jaxdem.cli.main import main
from jaxdem.studies.maps import merge_maps

SMALL = REPO / "results" / "brazilian_map_small.nc"


@pytest.fixture(scope="module")
def small():
    with xr.open_dataset(SMALL, engine="netcdf4") as ds:
        return ds.load()


def _trimmed(part):
    """The part as its own sweep would have written it: histories and crack catalogs only as
    long as its longest member's."""
    rec = int(np.max(np.sum(np.isfinite(part["force"].values), axis=-1)))
    crack = int(np.max(np.sum(part["crack_step"].values >= 0, axis=-1)))
    return part.isel(record=slice(0, rec), crack=slice(0, max(crack, 1)))


def _same(a, b):
    assert list(a.beta.values) == list(b.beta.values)
    assert list(a.diameter.values) == list(b.diameter.values)
    for name in a.data_vars:
        x, y = a[name].values, b[name].values
        # the original may pad further than its longest member needs
        y = y[tuple(slice(0, n) for n in x.shape)]
        if x.dtype.kind in "OUS":
            assert (x == y).all(), name
        else:
            np.testing.assert_array_equal(x, y, err_msg=name)


def test_split_by_diameter_and_beta_merges_back(small):
    by_d = [_trimmed(small.isel(diameter=[k])) for k in range(2)]
    assert by_d[0].sizes["record"] != by_d[1].sizes["record"]  # padding is exercised
    _same(merge_maps(by_d[::-1]), small)
    by_beta = [_trimmed(small.isel(beta=[0, 2])), _trimmed(small.isel(beta=[1]))]
    merged = merge_maps(by_beta)
    _same(merged, small)
    assert merged.attrs["n_members"] == 6
    assert merged.attrs["wall_velocity_m_s"] == small.attrs["wall_velocity_m_s"]


def test_a_cell_no_map_ran_stays_empty(small):
    merged = merge_maps([small.isel(beta=[0], diameter=[0]), small.isel(beta=[2], diameter=[1])])
    assert merged.sizes["beta"] == 2 and merged.sizes["diameter"] == 2
    assert np.isnan(merged.bts_peak.sel(beta=0.015, diameter=0.08)).all()
    assert merged.scenario.sel(beta=0.015, diameter=0.08).values.tolist() == [""]
    assert (merged.crack_step.sel(beta=0.015, diameter=0.08).values == -1).all()
    assert merged.attrs["n_members"] == 2


def test_maps_of_different_tests_or_the_same_cell_are_refused(small):
    other = small.isel(diameter=[1]).assign_attrs(wall_velocity_m_s=0.6)
    with pytest.raises(ValueError, match="wall_velocity_m_s"):
        merge_maps([small.isel(diameter=[0]), other])
    with pytest.raises(ValueError, match="more than one map"):
        merge_maps([small, small.isel(beta=[1], diameter=[1])])
    with pytest.raises(ValueError, match="at least one"):
        merge_maps([])


def test_cli_merge_writes_one_map(tmp_path, small, capsys):
    paths = []
    for k in range(2):
        p = tmp_path / f"d{k}.nc"
        _trimmed(small.isel(diameter=[k])).to_netcdf(p, engine="netcdf4")
        paths.append(str(p))
    out = tmp_path / "map.nc"
    assert main(["merge", *paths, "--out", str(out)]) == 0
    assert "6 members" in capsys.readouterr().out
    with xr.open_dataset(out, engine="netcdf4") as ds:
        _same(ds.load(), small)
    with pytest.raises(SystemExit, match="no such map file"):
        main(["merge", str(tmp_path / "missing.nc"), "--out", str(out)])


def test_cli_plot_draws_a_map_file(tmp_path, small):
    path = tmp_path / "map.nc"
    small.to_netcdf(path, engine="netcdf4")
    assert main(["plot", str(path)]) == 0
    png = tmp_path / "map.png"
    assert png.exists() and png.stat().st_size > 10_000
