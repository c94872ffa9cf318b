"""The Brazilian test, its failure-mechanism read-outs, and batched β × D maps (issue 4)."""

import dataclasses
import math
import os

import numpy as np
import pytest

from jaxdem.analysis.mechanisms import SCENARIOS
from jaxdem.specimens.assembly import load
from jaxdem.specimens.shipped import shipped_dir

DISKS = str(shipped_dir() / "disks")
D40 = 0.04


def _disk(seed: int):
    return load(os.path.join(DISKS, f"disk2d_D40mm_seed{seed}.nc"))


# --- the scenario rule on hand-made crack catalogs ------------------------------------------


# --- the crack-initiation detector on synthetic histories -----------------------------------


# --- runs on a 40 mm disk (171 disks) ---------------------------------------------------------

@pytest.fixture(scope="module")
def runs():
    from jaxdem.labtests.brazilian import brazilian

    a = _disk(0)
    return {b: brazilian(a, beta=b) for b in (0.015, math.inf)}


def test_brazilian_readouts(runs):
    for beta, ds in runs.items():
        at = ds.attrs
        d, t = at["diameter_m"], at["thickness_m"]
        assert d == pytest.approx(D40, rel=0.02) and t == 1.0
        np.testing.assert_allclose(ds.nominal_stress, 2 * ds.force / (math.pi * d * t))
        k = at["peak_index"]
        assert at["bts_peak_pa"] == pytest.approx(float(ds.nominal_stress.max()))
        assert float(ds.nominal_stress[-1]) < 0.7 * at["bts_peak_pa"]  # ran past the peak
        assert at["stopped_by"] == "stop condition"
        assert at["scenario"] in SCENARIOS
        assert int(ds.n_broken[-1]) == ds.sizes["crack"] > 0
        assert np.all(np.diff(ds.displacement.values[:k]) >= -1e-9)  # walls approach
        if beta == math.inf:
            assert int(ds.n_damaged.max()) == 0  # brittle bonds never soften
        # seated first: the loading starts from the seating stress, 0.02 MPa (±25 %)
        assert at["seating_steps"] > 0 and at["seating_stress_pa"] == 0.02e6
        assert float(ds.nominal_stress[0]) == pytest.approx(0.02e6, rel=0.3)


def test_bts_rises_as_beta_falls(runs):
    """Section 3.3.2: BTS increases as β decreases (13.13 > 6.45 MPa at D = 280 mm)."""
    assert runs[0.015].attrs["bts_peak_pa"] > 1.5 * runs[math.inf].attrs["bts_peak_pa"]
    assert int(runs[0.015].n_damaged.max()) > 0


def test_three_stresses_in_order_and_written(runs, tmp_path):
    """Section 3.6.1: crack initiation (D_3) ≤ nominal peak (A_3) ≤ apparent peak, on the
    40 mm disk at β = 0.015 (and at β = ∞ when its disk cracked over enough records before
    the peak to read segments); the three are attributes of the written result file."""
    import xarray as xr

    from jaxdem.common.netcdf import write_netcdf

    for beta, ds in runs.items():
        at = ds.attrs
        if beta == math.inf and at["nominal_index"] < 0:
            # fewer than 8 records from the first crack to the peak: no segments to read
            assert math.isnan(at["bts_nominal_pa"]) and math.isnan(at["bts_initiation_pa"])
            continue
        assert at["bts_initiation_pa"] <= at["bts_nominal_pa"] <= at["bts_peak_pa"]
        assert at["initiation_index"] <= at["nominal_index"] <= at["peak_index"]
        print(beta, at["bts_initiation_pa"], at["bts_nominal_pa"], at["bts_peak_pa"])
    write_netcdf(runs[0.015], str(tmp_path / "disk.nc"))
    with xr.open_dataset(tmp_path / "disk.nc", engine="netcdf4") as ds:
        for k in ("bts_initiation_pa", "bts_nominal_pa", "bts_peak_pa"):
            assert ds.attrs[k] == pytest.approx(runs[0.015].attrs[k])


# --- batched, padded members; resume; Dask ---------------------------------------------------


@pytest.mark.slow  # the 3D slice; the 2D disk is tested by default
def test_3d_disk_between_plane_strain_walls():
    """3D: a 10 mm slice (310 spheres) between the loading walls and the frictionless front
    and back walls: the Eq. 13 read-out with t = 10 mm, cracks located in 3D."""
    from jaxdem.labtests.brazilian import brazilian, default_loading

    a = load(os.path.join(DISKS, "disk3d_D24mm_t10mm_seed0.nc"))
    ds = brazilian(a, beta=math.inf, loading=dataclasses.replace(
        default_loading(), max_steps=20_000, record_every=200))
    at = ds.attrs
    assert at["dim"] == 3 and at["thickness_m"] == pytest.approx(0.01, rel=0.01)
    assert ds.crack_position.shape[-1] == 3
    assert float(ds.nominal_stress.max()) > 0.1e6
    np.testing.assert_allclose(ds.nominal_stress,
                               2 * ds.force / (math.pi * at["diameter_m"] * at["thickness_m"]))
    assert at["steps"] == 20_000 and at["stopped_by"] == "steps"


def test_cli_brazilian_writes_the_attributes_users_read(tmp_path):
    import xarray as xr

    from jaxdem.cli.main import main

    out = tmp_path / "disk.nc"
    rc = main(["brazilian", "--dim", "2", "--beta", "inf", "--assembly",
               os.path.join(DISKS, "disk2d_D40mm_seed0.nc"), "--max-steps", "3000",
               "--wall-speed-m-per-s", "0.1", "--out", str(out)])
    assert rc == 0
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.attrs["scenario"] in SCENARIOS
        assert ds.attrs["bts_peak_pa"] > 0 and "bts_initiation_pa" in ds.attrs
        assert "bts_nominal_pa" in ds.attrs
        assert {"displacement", "force", "nominal_stress", "n_damaged", "n_broken"} <= set(ds)
    with pytest.raises(SystemExit):
        main(["sweep", "brazilian", "--beta", "0.1,x", "--out", str(tmp_path / "m.nc")])




def test_a_specimen_that_is_not_a_disk_is_refused():
    """A rectangle, an ellipse, a notched disk (12 mm wide, 10 mm deep) and a failed genesis
    are refused before any compute (a rectangle was read as a disk of its diagonal); the
    shipped disks pass. Notches narrower than about three particle diameters pass the rim
    check (its sectors are two diameters long)."""
    from jaxdem.labtests import Brazilian, Setup, brazilian
    from jaxdem.specimens.assembly import Assembly
    from jaxdem.specimens.shipped import shipped_path

    test = Brazilian()
    disk = load(shipped_path("disks/disk2d_D80mm_seed0.nc"))
    for name in ("disks/disk2d_D40mm_seed0.nc", "disks/disk2d_D80mm_seed0.nc",
                 "disks/disk3d_D24mm_t10mm_seed0.nc"):
        test.check(Setup(load(shipped_path(name))))
    rect = load(shipped_path("rect2d_25x50mm_seed0.nc"))
    with pytest.raises(ValueError, match="not a disk"):
        brazilian(rect)
    centre = disk.position.mean(0)
    squeezed = centre + (disk.position - centre) * np.array([1.0, 0.8])
    with pytest.raises(ValueError, match="not a disk"):
        test.check(Setup(Assembly(squeezed, disk.radius, disk.bonds)))
    notch = ~((np.abs(disk.position[:, 0] - centre[0]) < 6e-3)
              & (disk.position[:, 1] > centre[1] + 0.03))
    with pytest.raises(ValueError, match="not a disk"):
        test.check(Setup(disk.subset(notch)))
    failed = Assembly(disk.position, disk.radius, disk.bonds,
                      info={**disk.info, "equilibrium_reached": 0})
    with pytest.raises(ValueError, match="equilibrium"):
        brazilian(failed)


def _history(load, approach):
    """Records of a 2D disk (D = 40 mm) whose walls have approached by ``approach`` [m]
    under the mean wall load ``load`` [N/m], with 100 bonds broken throughout."""
    from jaxdem.specimens.disks import DiskGeometry

    g = DiskGeometry(dim=2, centre=np.zeros(2), diameter=0.04, thickness=1.0, lo=-0.02,
                     hi=0.02)
    load, u = np.asarray(load, float), np.asarray(approach, float)
    pos = np.zeros((len(u), 2, 2))
    pos[:, 0, 1] = -0.02 + u / 2
    pos[:, 1, 1] = 0.02 - u / 2
    rec = {"wall_load": np.stack([load, load], 1), "wall_position": pos,
           "bond_counts": np.tile([0, 200, 100], (len(u), 1))}
    return g, rec


def test_stop_rule_waits_an_approach_window_after_the_fall():
    """A load that falls to 60 % of its peak when the disk splits and rises again while the
    halves are crushed (A_3 → B_3) is not ended by a few records below 70 %: the fall must
    last 10 % of the approach at the peak; once it has, the test stops, at any record
    interval."""
    from jaxdem.labtests.brazilian import stop_condition

    up = list(np.linspace(0.0, 1e6, 11))           # peak 1 MN/m at approach 1 mm
    u_up = list(np.linspace(0.0, 1e-3, 11))
    # four records below 70 % spanning 0.04 mm (4 % of the peak's approach): not yet
    g, rec = _history(up + [6e5] * 4, u_up + list(1e-3 + 1e-5 * np.arange(1, 5)))
    cond = stop_condition(g, 0.7, n_bonds=1000)
    assert not cond(rec)
    # the same fall lasting 0.12 mm (12 %): stop
    g, rec = _history(up + [6e5] * 4, u_up + list(1e-3 + 4e-5 * np.arange(0, 4) + 1e-5))
    assert cond(rec)
    # a fall interrupted by a rise back above 70 %: only the records after the rise count
    g, rec = _history(up + [6e5] * 6 + [8e5] + [6e5] * 3,
                      u_up + list(1e-3 + 2e-5 * np.arange(1, 11)))
    assert not cond(rec)


def test_the_thesis_loading_protocol():
    """V_P of Section 5.2's formula, the thesis' rate (V = 2.36e-4 V_P of Table 2.2's 2D
    material: each wall at 0.644 m/s) and its constant-strain-rate form (speed ∝ D)."""
    from jaxdem.labtests.brazilian import (
        default_loading,
        p_wave_speed,
        thesis_loading,
        wall_speed,
    )

    # a textbook case: E = 70 GPa, ν = 0.25, ρ = 2700 kg/m³ -> √(E·0.75/(ρ·1.25·0.5))
    assert p_wave_speed(70e9, 0.25, 2700.0) == pytest.approx(5577.6, rel=1e-4)
    v = thesis_loading().velocity
    assert v == pytest.approx(0.5 * 0.5 / 2120.8 * p_wave_speed(49.38e9, 0.297, 2209.2),
                              rel=1e-12)
    assert v == pytest.approx(0.644, abs=5e-4)
    rate = thesis_loading(constant_strain_rate=True)
    assert wall_speed(rate, 0.28) == pytest.approx(v, rel=1e-12)
    assert wall_speed(rate, 0.04) == pytest.approx(v / 7, rel=1e-12)
    assert wall_speed(thesis_loading(), 0.04) == v
    assert wall_speed(default_loading(), 0.16) == 0.025
