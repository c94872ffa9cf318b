"""The command line: a short tension run written to netCDF, its plot, and refused input."""

from __future__ import annotations

import pytest
import xarray as xr

from jaxdem.cli.main import main
from jaxdem.specimens.shipped import shipped_dir

DATA = shipped_dir()


def test_uniaxial_writes_a_result_file_and_plot_draws_it(tmp_path):
    out = tmp_path / "uts.nc"
    rc = main(["uniaxial", "--assembly", str(DATA / "rect2d_25x50mm_seed0.nc"), "--mode",
               "tension", "--beta", "inf", "--max-steps", "4000", "--out", str(out)])
    assert rc == 0 and out.exists()
    with xr.open_dataset(out) as ds:
        assert {"axial_strain", "lateral_strain", "axial_stress", "n_softening",
                "n_broken"} <= set(ds.data_vars)
        for key in ("peak_stress_pa", "young_modulus_pa", "poisson_ratio", "n_particles",
                    "n_bonds", "steps", "wall_time_s", "jaxdem_version",
                    "material_contact_modulus"):
            assert key in ds.attrs
        assert ds.attrs["n_particles"] == 212 and ds.attrs["steps"] == 4000
        assert ds.attrs["mode"] == "tension" and ds.axial_stress.min() < 0  # tension < 0
        # the file says how to make it again: the command line, conventions, commit
        assert ds.attrs["history"].endswith("jaxdem uniaxial --assembly "
                                            f"{DATA / 'rect2d_25x50mm_seed0.nc'} --mode tension "
                                            f"--beta inf --max-steps 4000 --out {out}")
        assert ds.attrs["Conventions"].startswith("CF-") and ds.attrs["jaxdem_commit"]
        assert list(ds.step.dims) == ["record"] and "step" in ds.coords
        assert int(ds.step[-1]) == 4000
    fig = tmp_path / "uts.png"
    assert main(["plot", str(out), "--out", str(fig)]) == 0
    assert fig.stat().st_size > 10_000
    assert not list(tmp_path.glob("*.partial")) and not list(tmp_path.glob("*.tmp*"))


@pytest.mark.parametrize("argv", [["uniaxial", "--beta", "-1"],
                                  ["uniaxial", "--beta", "nan"],
                                  ["triaxial", "--confining-mpa", "0"],
                                  ["uniaxial", "--confining-mpa", "-5"],
                                  ["uniaxial", "--mode", "shear"]])
def test_bad_arguments_are_refused(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert ("--beta" in err or "--confining-mpa" in err or "--mode" in err)


def test_bending_runs_from_the_command_line_and_writes_its_result(tmp_path):
    """``jaxdem bending`` end to end on the shipped 25 x 50 mm rectangle laid on its side (a
    50 mm beam, 25 mm deep): three-point bending, a few hundred steps, the result file."""
    from jaxdem.specimens.assembly import Assembly, load, save

    a = load(DATA / "rect2d_25x50mm_seed0.nc")
    beam = tmp_path / "beam.nc"
    save(Assembly(a.position[:, ::-1].copy(), a.radius, a.bonds, a.density, dict(a.info)), beam)
    out = tmp_path / "b.nc"
    assert main(["bending", "--assembly", str(beam), "--time-step", "pfc", "--max-steps", "600",
                 "--out", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["kind"] == "3pb-rebar" and ds.attrs["steps"] == 600
        assert ds.attrs["span_m"] == pytest.approx(2 * 0.8 * ds.attrs["depth_m"])
        assert ds["load"].max() > 0  # the stripe pushed on the beam


def test_scratch_writes_its_result_to_out(tmp_path, monkeypatch):
    """``jaxdem scratch --out`` writes the cut's dataset (the run replaced by a stand-in that
    records what it was asked: the command's job here is the flags, the units and the file),
    an existing file is refused without --force, and --layer-* give the middle layer."""
    import numpy as np

    import jaxdem.labtests.scratch as lab

    asked = {}

    def fake_scratch(a, **kw):
        asked.update(kw, n=a.n_particles)
        attrs = dict(cutter=kw["cutter"], material_name=kw["material"], depth_m=kw["depth"],
                     cutter_width_m=kw["width"], cutter_velocity_m_s=5.0,
                     cut_distance_m=kw["distance"], mean_force_h_5_3_n=np.nan,
                     specific_energy_5_3_pa=np.nan, drilling_strength_5_3_pa=np.nan,
                     peak_force_h_n=1.5e3, n_particles=a.n_particles, steps=100,
                     wall_time_s=1.0, stopped_by="stop condition")
        if "layer" in kw:
            lay = kw["layer"]
            attrs.update(layer_material=kw["layer_material"], layer_lo_m=lay.lo,
                         layer_hi_m=lay.hi, n_layer_particles=10, n_layer_bonds=20,
                         mean_force_h_5_6_n=np.nan, valley_cutoff_m=3e-3,
                         valley_dip_n=np.nan, valley_length_m=np.nan)
        return xr.Dataset({"force_h": ("record", np.array([0.0, 1.5e3]))}, attrs=attrs)

    monkeypatch.setattr(lab, "scratch", fake_scratch)
    out = tmp_path / "cut.nc"
    argv = ["scratch", "--assembly", str(DATA / "prism3d_24x12x12mm_seed0.nc"), "--depth-mm",
            "3", "--width-mm", "6", "--distance-mm", "2", "--out", str(out)]
    assert main(argv) == 0
    assert asked["depth"] == pytest.approx(3e-3) and asked["width"] == pytest.approx(6e-3)
    assert asked["distance"] == pytest.approx(2e-3) and asked["n"] == 405
    with xr.open_dataset(out) as ds:
        assert ds.attrs["cutter"] == "L" and float(ds["force_h"].max()) == 1.5e3
    assert "layer" not in asked and asked["contact_3d"] == "series"
    assert asked["kn_factor"] == 100.0  # Section 5.2's two orders of magnitude
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    layered = [*argv[:-1], str(tmp_path / "layered.nc"), "--layer-material", "soft",
               "--layer-thickness-mm", "6", "--contact-3d", "literal",
               "--cutter-stiffness-factor", "10"]
    assert main(layered) == 0
    assert asked["layer_material"] == "soft" and asked["contact_3d"] == "literal"
    assert asked["kn_factor"] == 10.0
    # the layer is centred on the prism's length, 24 mm
    assert (asked["layer"].lo, asked["layer"].hi) == pytest.approx((9e-3, 15e-3))
