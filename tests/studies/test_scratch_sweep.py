"""jaxdem sweep scratch (jaxdem.studies.scratch_sweep): the window read-outs and the E–S fit
of the dataset on synthetic members with known answers; a tiny L-cutter sweep on the shipped
24 x 12 x 12 mm prism stopped after its first member, refused when resumed with other
settings, resumed from the command line, its member equal to the same cut run alone; and
(slow) batched box-cutter and L-cutter pairs of two depths against the same cuts run
alone."""

import dataclasses
import json
import math

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from jaxdem.analysis import cutting  # noqa: E402
from jaxdem.cli.main import main  # noqa: E402
from jaxdem.labtests.scratch import default_loading, scratch  # noqa: E402
from jaxdem.specimens.assembly import load  # noqa: E402
from jaxdem.specimens.layer import Layer  # noqa: E402
from jaxdem.specimens.shipped import shipped_path  # noqa: E402
from jaxdem.studies import scratch_sweep  # noqa: E402
from jaxdem.studies.maps import SweepInterrupted  # noqa: E402
from jaxdem.studies.scratch_samples import Sample  # noqa: E402

PRISM = shipped_path("prism3d_24x12x12mm_seed0.nc")
DISTANCE = 1e-3  # [m] the tiny cuts' length
WINDOW = (0.3e-3, 1e-3)  # [m]
HISTORY = ("distance", "force_h", "force_v", "force_c", "n_broken")


@pytest.fixture(scope="module")
def prism():
    return load(PRISM)


def test_plan_keys_and_cuts_that_do_not_fit():
    m = scratch_sweep.plan([5e-3, 10e-3], [10e-3, 25e-3], ["S1", "M2"], [0, 1])
    assert len(m) == 16 and len({x.key for x in m}) == 16
    assert m[0].key == "d5mm_w10mm_S1_seed0"
    with pytest.raises(ValueError, match="material"):
        scratch_sweep.plan([5e-3], [10e-3], ["S2"], [0])
    with pytest.raises(ValueError, match="depth"):
        scratch_sweep.plan([5e-3, 5e-3], [10e-3], ["S1"], [0])
    box = (0.024, 0.012, 0.012)
    one = scratch_sweep.plan([3e-3], [6e-3], ["S1"], [0])
    assert scratch_sweep.cut_problem(one, scratch_sweep.Cut(), box).startswith("the window")
    assert scratch_sweep.cut_problem(one, scratch_sweep.Cut(window=(0.0, 0.019)), box) is None
    deep = scratch_sweep.plan([12e-3], [6e-3], ["S1"], [0])
    assert "height" in scratch_sweep.cut_problem(deep, scratch_sweep.Cut(window=(0, 1e-3)),
                                                 box)
    with pytest.raises(ValueError, match="window"):
        scratch_sweep.Cut(window=(2e-3, 1e-3))


def test_samples_with_a_middle_layer_parse_name_and_refuse():
    """A sample is a prism material alone or with a Section 5.6 middle layer, 'S1+soft:20';
    its name, slug (file and attribute names) and order; bad names refused before compute."""
    smp = Sample.parse("S1+soft:20")
    assert (smp.material, smp.layer) == ("S1", "soft") and smp.thickness == pytest.approx(0.02)
    assert smp.name == "S1+soft:20" and smp.slug == "S1_soft-t20mm"
    assert Sample.parse(" M2 ").name == "M2"
    assert Sample.parse("S1+hard:8.0").name == "S1+hard:8"
    names = ["S1+soft:20", "M1", "S1", "S1+hard:8"]
    assert sorted(names, key=lambda k: Sample.parse(k).order()) == \
        ["S1", "S1+hard:8", "S1+soft:20", "M1"]
    for bad, match in (("S2+soft:20", "material must be one of"),
                       ("S1+clay:20", "a layer must be one of"),
                       ("S1+soft", "BASE\\+LAYER:T"), ("S1+soft:x", "BASE\\+LAYER:T"),
                       ("S1+soft:0", "layer thickness \\[mm\\]")):
        with pytest.raises(ValueError, match=match):
            Sample.parse(bad)
    m = scratch_sweep.plan([3e-3], [6e-3], ["S1", "S1+soft:4", "S1+soft:4.0"][:2], [0])
    assert [x.key for x in m] == ["d3mm_w6mm_S1_seed0", "d3mm_w6mm_S1_soft-t4mm_seed0"]
    with pytest.raises(ValueError, match="each material once"):
        scratch_sweep.plan([3e-3], [6e-3], ["S1+soft:4", "S1+soft:4.0"], [0])
    thick = scratch_sweep.plan([3e-3], [6e-3], ["S1+hard:30"], [0])
    assert "layer's thickness 30 mm must be below the prism's length 24 mm" in \
        scratch_sweep.cut_problem(thick, scratch_sweep.Cut(window=(0, 1e-3)),
                                  (0.024, 0.012, 0.012))
    with pytest.raises(SystemExit):
        main(["sweep", "scratch", "--assembly", str(PRISM), "--depth-mm", "3",
              "--width-mm", "6", "--material", "S1,S1+soft:-2", "--out", "x.nc"])


def test_a_layered_sample_in_a_sweep_is_the_layered_cut_run_alone(prism, tmp_path, capsys):
    """A homogeneous and a layered sample (a 4 mm soft layer centred on the 24 mm prism) in one
    sweep, one member per call: the layered member is scratch() with that layer, record for
    record; the dataset holds the layer's particles and the valley read-out's variables."""
    members = scratch_sweep.plan([3e-3], [6e-3], ["S1+soft:4", "S1"], [0])
    cut = scratch_sweep.Cut("L", distance=DISTANCE, window=WINDOW)
    ds = scratch_sweep.sweep(members, str(tmp_path / "lay.nc"), prism=prism, cut=cut,
                             batch_size=1, devices=1)
    assert list(ds.material.values) == ["S1", "S1+soft:4"]
    alone = scratch(prism, cutter="L", depth=3e-3, width=6e-3, distance=DISTANCE,
                    layer=Layer.centred(0.012, 0.004), layer_material="soft")
    m = ds.sel(depth=3e-3, width=6e-3, material="S1+soft:4", seed=0)
    h = ds.sel(depth=3e-3, width=6e-3, material="S1", seed=0)
    n = alone.sizes["record"]
    assert int((m.step >= 0).sum()) == n and float(m.dt) == alone.attrs["dt_s"]
    for v in HISTORY:
        np.testing.assert_allclose(m[v].values[:n], alone[v].values, rtol=1e-12, atol=0,
                                   err_msg=v)
    assert int(m.n_layer_particles) == alone.attrs["n_layer_particles"] > 0
    assert int(m.n_layer_bonds) == alone.attrs["n_layer_bonds"] > 0
    assert float(m.layer_thickness) == pytest.approx(0.004)
    assert np.isnan(float(h.layer_thickness)) and np.isnan(float(h.n_layer_particles))
    # the soft layer's particles soften the scene: its own (larger) time step
    assert float(m.dt) > float(h.dt)
    assert "valley_dip" in ds and "mean_force_h_5_6" in ds


def _member(depth, width, material, fh, fv, n=200, ds_step=1e-5):
    """A member's result as the scratch test writes it, with constant forces."""
    s = np.arange(n) * ds_step
    f = np.full(n, float(fh))
    data = {"distance": ("record", s), "force_h": ("record", f),
            "force_v": ("record", np.full(n, float(fv))),
            "force_c": ("record", 0.9 * f), "n_broken": ("record", np.arange(n)),
            "kinetic_energy": ("record", np.zeros(n)),
            "crack_step": ("crack", np.array([10, 20])), "crack_mode": ("crack", [1, 2]),
            "crack_position": (("crack", "axis"), np.zeros((2, 3)))}
    attrs = dict(depth_m=depth, cutter_width_m=width, material_name=material, steps=n * 50,
                 dt_s=6e-8, stopped_by="stop condition", mean_diameter_m=2e-3,
                 peak_force_h_n=float(fh), cut_distance_m=s[-1], n_particles=405,
                 n_bonds=959, cutter="L", prism_length_m=0.024)
    return xr.Dataset(data, coords={"step": ("record", 50 * np.arange(1, n + 1))},
                      attrs=attrs)


def test_dataset_readouts_and_es_fit_on_synthetic_members():
    """Constant forces give E = F_h/(w d), S = F_v/(w d), a zero scatter and one histogram
    bin; members placed on two friction lines per material through a known point give that
    cutting point back (Section 5.5.2)."""
    members, datasets = [], []
    e0 = {3e-3: 20e6, 5e-3: 60e6}  # [Pa] each depth's E_0; slopes from the common point
    point = {"S1": (40e6, 50e6), "M1": (10e6, 18.5e6)}  # (S*, E*) [Pa]
    d_s = {3e-3: 1.0, 5e-3: 1.3}
    for d in (3e-3, 5e-3):
        for w in (4e-3, 8e-3):
            for mat in ("S1", "M1"):
                s_star, e_star = point[mat]
                e_0 = e0[d] * (e_star / 50e6)
                mu = (e_star - e_0) / s_star
                s_val = s_star * (0.5 if w == 4e-3 else 1.5) * d_s[d]
                e_val = e_0 + mu * s_val
                members.append(scratch_sweep.ScratchMember(d, w, mat, 0))
                datasets.append(_member(d, w, mat, e_val * w * d, s_val * w * d))
    ds = scratch_sweep.combine(datasets, members, scratch_sweep.Cut(window=(5e-4, 1.5e-3)))
    assert dict(ds.sizes) == {"depth": 2, "width": 2, "material": 2, "seed": 1, "bin": 50,
                              "record": 200, "crack": 2, "axis": 3}
    sel = ds.sel(depth=5e-3, width=8e-3, material="S1", seed=0)
    np.testing.assert_allclose(sel.specific_energy, sel.mean_force_h / (8e-3 * 5e-3),
                               rtol=1e-12)
    np.testing.assert_allclose(sel.drilling_strength, sel.mean_force_v / (8e-3 * 5e-3),
                               rtol=1e-12)
    assert float(sel.force_h_std) == 0.0 and float(sel.force_h_cv) == 0.0
    assert int(sel.window_records) == 101  # s = 0.5 ... 1.5 mm in 0.01 mm steps
    assert float(sel.force_histogram.sum()) == pytest.approx(1.0)
    assert math.isnan(float(sel.spectral_exponent))  # a constant force has no spectrum
    assert int(sel.n_broken_end) == 199
    fits = json.loads(ds.attrs["es_fit_json"])
    for mat, (s_star, e_star) in point.items():
        assert fits[mat]["S_star"] == pytest.approx(s_star, rel=1e-9)
        assert ds.attrs[f"es_cutting_point_e_pa_{mat}"] == pytest.approx(e_star, rel=1e-9)
        assert len(fits[mat]["lines"]) == 2


def test_tiny_L_sweep_is_stopped_refused_with_other_settings_resumed_and_equals_a_lone_cut(
        prism, tmp_path, monkeypatch, capsys):
    """Two depths of the L cutter (debris removed between chunks), one member per call; the
    resumed member equals scratch() of the same cut record for record."""
    out = tmp_path / "sweep.nc"
    members = scratch_sweep.plan([2e-3, 3e-3], [6e-3], ["S1"], [0])
    cut = scratch_sweep.Cut("L", distance=DISTANCE, window=WINDOW)
    real = scratch_sweep.run_tests
    calls = []

    def stop_after_first(*a, on_done=None, **k):  # Ctrl-C once the first member is kept
        def done(i, ds):
            on_done(i, ds)
            calls.append(i)
            raise KeyboardInterrupt

        return real(*a, on_done=done, **k)

    monkeypatch.setattr(scratch_sweep, "run_tests", stop_after_first)
    with pytest.raises(SweepInterrupted) as e:
        scratch_sweep.sweep(members, str(out), prism=prism, cut=cut, batch_size=1, devices=1)
    assert calls == [0] and e.value.kept == 1 and e.value.exit_status == 130
    assert not out.exists()
    part = out.parent / "sweep.nc.parts" / (members[0].key + ".nc")
    assert part.exists()

    def boom(*a, **k):
        raise AssertionError("ran a member")

    monkeypatch.setattr(scratch_sweep, "run_tests", boom)
    with pytest.raises(ValueError, match="max_steps"):
        scratch_sweep.sweep(members, str(out), prism=prism, cut=cut,
                            loading=dataclasses.replace(default_loading(), max_steps=10**6))
    with pytest.raises(ValueError, match="cutter"):
        scratch_sweep.sweep(members, str(out), prism=prism,
                            cut=dataclasses.replace(cut, cutter="box"))
    monkeypatch.setattr(scratch_sweep, "run_tests", real)

    # the same sweep from the command line resumes it: one member kept, one run
    assert main(["sweep", "scratch", "--assembly", str(PRISM), "--cutter", "L",
                 "--depth-mm", "2,3", "--width-mm", "6", "--distance-mm", "1",
                 "--window-mm", "0.3,1", "--cpu-devices", "1", "--batch-size", "1",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "2 members" in printed and "(1 resumed)" in printed
    assert "E-S diagram S1: no cutting point" in printed  # one width: no friction line
    assert not part.parent.exists()
    with xr.open_dataset(out, engine="netcdf4") as ds:
        ds = ds.load()
    assert {k: ds.sizes[k] for k in ("depth", "width", "material", "seed")} == \
        {"depth": 2, "width": 1, "material": 1, "seed": 1}
    assert ds.attrs["members_resumed"] == 1 and ds.attrs["cutter"] == "L"
    assert np.all(ds.n_particles == 405) and np.all(ds.stopped_by == "stop condition")
    assert np.all(ds.cut_distance >= DISTANCE)

    alone = scratch(prism, cutter="L", depth=3e-3, width=6e-3, velocity=5.0,
                    distance=DISTANCE)
    m = ds.sel(depth=3e-3, width=6e-3, material="S1", seed=0)
    n = alone.sizes["record"]
    assert int((m.step >= 0).sum()) == n and float(m.dt) == alone.attrs["dt_s"]
    assert alone.attrs["n_broken_at_peak"] > 0  # the cut broke bonds: a real comparison
    for v in HISTORY:
        np.testing.assert_allclose(m[v].values[:n], alone[v].values, rtol=1e-12, atol=0,
                                   err_msg=v)
    fh = cutting.window_mean(alone.distance.values, alone.force_h.values, WINDOW)
    assert float(m.mean_force_h) == pytest.approx(fh, rel=1e-12) and fh > 0
    assert float(m.specific_energy) == pytest.approx(fh / (6e-3 * 3e-3), rel=1e-12)


@pytest.mark.slow  # a batched (vmap) program of the 3D scene compiles for minutes on a CPU
def test_batched_box_cutters_of_two_depths_follow_the_cuts_run_alone(prism, tmp_path):
    """One batched program runs two depths of the box cutter (their walls' geometry traced):
    each member follows its own cut run alone up to the record where its cutter first
    touches the rock (the same record, the same force to 1e-5). The batched program sums in
    another order, and its round-off grows record by record through the packing's
    frictional contacts and, once the cutter bites, its breaking bonds (thresholds): the
    records after the first touch are not compared."""
    members = scratch_sweep.plan([2e-3, 3e-3], [6e-3], ["S1"], [0])
    cut = scratch_sweep.Cut("box", distance=0.4e-3, window=(0.1e-3, 0.4e-3))
    ds = scratch_sweep.sweep(members, str(tmp_path / "b.nc"), prism=prism, cut=cut,
                             batch_size=2, devices=1)
    for d in (2e-3, 3e-3):
        alone = scratch(prism, cutter="box", depth=d, width=6e-3, distance=0.4e-3)
        m = ds.sel(depth=d, width=6e-3, material="S1", seed=0)
        n = alone.sizes["record"]
        assert int((m.step >= 0).sum()) == n
        fh = alone.force_h.values
        k = int(np.argmax(fh > 0))
        assert fh[k] > 0 and k >= 5  # it touches, after a stretch of free travel
        for v in ("force_h", "force_v", "force_c"):
            np.testing.assert_allclose(m[v].values[:k + 1], alone[v].values[:k + 1],
                                       rtol=1e-5, atol=1e-9, err_msg=f"{v} at d = {d}")


@pytest.mark.slow  # a batched (vmap) program of the 3D scene compiles for minutes on a CPU
def test_batched_L_cutters_remove_debris_member_by_member(prism, tmp_path):
    """Two depths of the L cutter in one batched call, each member's debris removed between
    chunks with its own geometry (``run_batch``'s per-member edit): each follows its own cut
    run alone up to the record where its cutter first touches the rock, and both cut to the
    distance, breaking bonds."""
    members = scratch_sweep.plan([2e-3, 3e-3], [6e-3], ["S1"], [0])
    cut = scratch_sweep.Cut("L", distance=DISTANCE, window=WINDOW)
    ds = scratch_sweep.sweep(members, str(tmp_path / "l.nc"), prism=prism, cut=cut,
                             batch_size=2, devices=1)
    for d in (2e-3, 3e-3):
        alone = scratch(prism, cutter="L", depth=d, width=6e-3, distance=DISTANCE)
        m = ds.sel(depth=d, width=6e-3, material="S1", seed=0)
        assert float(m.cut_distance) >= DISTANCE and str(m.stopped_by.values) == \
            "stop condition"
        assert float(m.n_broken.max()) > 0
        fh = alone.force_h.values
        k = int(np.argmax(fh > 0))
        assert fh[k] > 0 and k >= 5
        for v in ("force_h", "force_v", "force_c"):
            np.testing.assert_allclose(m[v].values[:k + 1], alone[v].values[:k + 1],
                                       rtol=1e-5, atol=1e-9, err_msg=f"{v} at d = {d}")
