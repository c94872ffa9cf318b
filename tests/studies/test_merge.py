"""Merging maps run separately (jaxdem.studies.maps.merge_maps, ``jaxdem merge``), on the
shipped map
``results/brazilian_map_small.nc`` (β = 0.015, 0.1, ∞; D = 40, 80 mm; seed 0): no compute."""


import numpy as np
import pytest
import xarray as xr
from helpers import REPO

from jaxdem.cli.main import main
from jaxdem.studies.maps import Member, combine, merge_maps, open_map, with_stages

SMALL = REPO / "results" / "brazilian_map_small.nc"


@pytest.fixture(scope="module")
def small():
    with xr.open_dataset(SMALL, engine="netcdf4") as ds:
        return ds.load()


@pytest.fixture(scope="module")
def upgraded(small):
    """The shipped map (written before the nominal peak was read) as merge_maps reads it."""
    return with_stages(small)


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


def test_split_by_diameter_and_beta_merges_back(small, upgraded):
    by_d = [_trimmed(small.isel(diameter=[k])) for k in range(2)]
    assert by_d[0].sizes["record"] != by_d[1].sizes["record"]  # padding is exercised
    _same(merge_maps(by_d[::-1]), upgraded)
    by_beta = [_trimmed(small.isel(beta=[0, 2])), _trimmed(small.isel(beta=[1]))]
    merged = merge_maps(by_beta)
    _same(merged, upgraded)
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


def test_cli_merge_writes_one_map(tmp_path, small, upgraded, capsys):
    paths = []
    for k in range(2):
        p = tmp_path / f"d{k}.nc"
        _trimmed(small.isel(diameter=[k])).to_netcdf(p, engine="netcdf4")
        paths.append(str(p))
    out = tmp_path / "map.nc"
    assert main(["merge", *paths, "--out", str(out)]) == 0
    assert "6 members" in capsys.readouterr().out
    with xr.open_dataset(out, engine="netcdf4") as ds:
        _same(ds.load(), upgraded)
    with pytest.raises(SystemExit, match="no such map file"):
        main(["merge", str(tmp_path / "missing.nc"), "--out", str(out)])


def test_cli_plot_draws_a_map_file(tmp_path, small):
    path = tmp_path / "map.nc"
    small.to_netcdf(path, engine="netcdf4")
    assert main(["plot", str(path)]) == 0
    png = tmp_path / "map.png"
    assert png.exists() and png.stat().st_size > 10_000


def test_an_old_map_reads_its_three_strengths(tmp_path, small):
    """Issue 18: a map written before the nominal peak was read opens with ``bts_nominal``
    recomputed from its histories (with the initiation, from the same fit), initiation ≤
    nominal ≤ peak in every cell that has them; what a size-effect figure per strength
    reads is named in the attributes."""
    assert "bts_nominal" not in small
    up = open_map(str(SMALL))
    assert up.bts_nominal.dims == ("beta", "diameter", "seed")
    assert up.attrs["stages_recomputed"] == 6
    assert up.attrs["thesis_size_effect_strength"] == "bts_peak"
    assert up.attrs["size_effect_strengths"].split() == ["bts_initiation", "bts_nominal",
                                                         "bts_peak"]
    ini, nom, peak = (up[k].values for k in ("bts_initiation", "bts_nominal", "bts_peak"))
    ok = np.isfinite(ini)
    assert ok.sum() >= 5
    assert np.all(ini[ok] <= nom[ok]) and np.all(nom[ok] <= peak[ok])
    np.testing.assert_array_equal(up.bts_peak.values, small.bts_peak.values)
    assert with_stages(up) is up  # a map that has it is left as it is


def _member(small, beta, d):
    """One member's result Dataset, as a sweep part written before the nominal peak was read
    (no ``bts_nominal_pa``), rebuilt from a cell of the shipped map."""
    cell = small.sel(beta=beta, diameter=d, seed=0)
    rec = int(np.sum(np.isfinite(cell.force.values)))
    cr = max(int(np.sum(cell.crack_step.values >= 0)), 1)
    step = np.arange(rec) * int(small.attrs["record_every"])
    data = {h: ("record", cell[h].values[:rec], dict(small[h].attrs))
            for h in ("displacement", "force", "nominal_stress", "n_damaged", "n_broken")}
    data["time"] = ("record", step * float(small.attrs["dt_s"]))
    for c in ("crack_step", "crack_mode", "crack_energy"):
        data[c] = ("crack", cell[c].values[:cr])
    data["crack_position"] = (("crack", "axis"), cell.crack_position.values[:cr])
    attrs = {"bts_peak_pa": float(cell.bts_peak), "bts_initiation_pa": float(cell.bts_initiation),
             "scenario_f_centre": float(cell.f_centre), "scenario_f_wall": float(cell.f_wall),
             "n_particles": float(cell.n_particles), "steps": float(cell.steps),
             "n_broken_at_peak": float(cell.n_broken_at_peak),
             "stepping_time_s": float(cell.stepping_time), "scenario": str(cell.scenario.values),
             "stopped_by": "stop condition", "dim": 2}
    return xr.Dataset(data, coords={"step": ("record", step), "axis": ["x", "y"]}, attrs=attrs)


def test_combine_recomputes_the_nominal_peak_of_an_old_member(small, upgraded):
    members = [Member(2, 0.015, 0.04, 0), Member(2, float("inf"), 0.04, 0)]
    ds = combine([_member(small, m.beta, m.diameter) for m in members], members)
    assert ds.attrs["stages_recomputed"] == 2
    for m in members:
        got = ds.sel(beta=m.beta, diameter=m.diameter, seed=0)
        want = upgraded.sel(beta=m.beta, diameter=m.diameter, seed=0)
        assert float(got.bts_nominal) == pytest.approx(float(want.bts_nominal))
        assert float(got.bts_initiation) == pytest.approx(float(want.bts_initiation))
        assert float(got.bts_initiation) <= float(got.bts_nominal) <= float(got.bts_peak)
