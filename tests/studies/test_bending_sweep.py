"""jaxdem sweep bending (jaxdem.studies.bending_sweep): a tiny three-point bending sweep of two
members on the shipped 50 x 25 mm beam, stopped after its first member, refused when resumed
with other settings, then resumed from the command line; the dataset's read-outs against
Eq. 31 and the orientation histograms against the crack counts."""

import dataclasses
import math
import shutil

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from jaxdem.cli.main import main  # noqa: E402
from jaxdem.labtests.bending import default_loading  # noqa: E402
from jaxdem.specimens.assembly import Assembly, load, save  # noqa: E402
from jaxdem.specimens.beams import beam_file  # noqa: E402
from jaxdem.specimens.shipped import shipped_path  # noqa: E402
from jaxdem.studies import bending_sweep  # noqa: E402
from jaxdem.studies.maps import SweepInterrupted  # noqa: E402

LAM = 0.7  # S = 35 mm: the made length 49.8 mm fits the 50 mm beam
DEPTH = 0.025
STEPS = 4000


@pytest.fixture
def beams(tmp_path):
    """The shipped 25 x 50 mm rectangle turned on its side, kept as the made beam of seeds
    0 and 1 (one packing; the seeds differ in their bond strengths)."""
    a = load(shipped_path("rect2d_25x50mm_seed0.nc"))
    b = Assembly(a.position[:, ::-1].copy(), a.radius, a.bonds, a.density, dict(a.info))
    length = bending_sweep.beam_length("3pb-rebar", DEPTH, bending_sweep.Layout(lam=LAM))
    assert length < 0.05
    d = tmp_path / "beams"
    d.mkdir()
    for s in (0, 1):
        save(b, beam_file(d, length, DEPTH, s))
    return d


def test_plan_and_keys():
    m = bending_sweep.plan(["3pb-rebar", "4pb"], [0.05, 0.025], [math.inf, 0.1], [0])
    assert len(m) == 8 and len({x.key for x in m}) == 8
    assert m[0].key == "3pb-rebar_D50mm_betainf_seed0"
    with pytest.raises(ValueError, match="kind"):
        bending_sweep.plan(["3pb"], [0.05], [math.inf], [0])
    with pytest.raises(ValueError, match="depth"):
        bending_sweep.plan(["4pb"], [0.001], [math.inf], [0])
    lay = bending_sweep.Layout(lam=1.6)
    span, w, ws = bending_sweep.made_sizes("3pb-rebar", 0.05, lay)
    assert span == pytest.approx(0.16)  # the thesis' example, D = 50, S = 160 mm
    assert bending_sweep.made_sizes("4pb", 0.1, bending_sweep.Layout())[1] == 0.02
    assert bending_sweep.layout_problem_at("3pb-rebar", 0.05, lay) is None


def test_kinds_with_different_default_loadings_need_one_given(tmp_path):
    mixed = bending_sweep.plan(["3pb-rebar", "4pb"], [0.05], [math.inf], [0])
    with pytest.raises(ValueError, match="loading"):  # 0.3 and 0.7: refused before compute
        bending_sweep.sweep(mixed, str(tmp_path / "m.nc"), str(tmp_path))
    assert not any(tmp_path.iterdir())


def test_tiny_sweep_is_stopped_refused_with_other_settings_and_resumed(beams, tmp_path,
                                                                      monkeypatch, capsys):
    out = tmp_path / "sweep.nc"
    members = bending_sweep.plan(["3pb-rebar"], [DEPTH], [math.inf], [0, 1])
    loading = dataclasses.replace(default_loading("3pb-rebar"), max_steps=STEPS)
    layout = bending_sweep.Layout(lam=LAM)
    real = bending_sweep.run_tests
    calls = []

    def stop_after_first(*a, on_done=None, **k):  # Ctrl-C once the first batch is kept
        def done(i, ds):
            on_done(i, ds)
            calls.append(i)
            raise KeyboardInterrupt

        return real(*a, on_done=done, **k)

    monkeypatch.setattr(bending_sweep, "run_tests", stop_after_first)
    with pytest.raises(SweepInterrupted) as e:
        bending_sweep.sweep(members, str(out), str(beams), layout=layout, loading=loading,
                            batch_size=1, devices=1)
    assert calls == [0] and e.value.kept == 1 and e.value.exit_status == 130
    assert not out.exists()
    part = out.parent / "sweep.nc.parts" / (members[0].key + ".nc")
    assert part.exists()

    def boom(*a, **k):
        raise AssertionError("ran a member")

    monkeypatch.setattr(bending_sweep, "run_tests", boom)
    other = dataclasses.replace(loading, max_steps=2 * STEPS)
    with pytest.raises(ValueError, match="max_steps"):
        bending_sweep.sweep(members, str(out), str(beams), layout=layout, loading=other,
                            batch_size=1, devices=1)
    with pytest.raises(ValueError, match="lam"):
        bending_sweep.sweep(members, str(out), str(beams), loading=loading, batch_size=1,
                            devices=1)
    monkeypatch.setattr(bending_sweep, "run_tests", real)

    # the same sweep from the command line resumes it: one member kept, one run
    assert main(["sweep", "bending", "--kind", "3pb-rebar", "--lambda", str(LAM),
                 "--depth-mm", "25", "--seeds", "2", "--max-steps", str(STEPS),
                 "--cpu-devices", "1", "--batch-size", "1", "--assembly-dir", str(beams),
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "2 members" in printed and "(1 resumed)" in printed
    assert not part.parent.exists()  # the parts are gone once the dataset is written
    with xr.open_dataset(out, engine="netcdf4") as ds:
        ds = ds.load()
    assert dict(ds.sizes)["seed"] == 2 and ds.attrs["members_resumed"] == 1
    assert list(ds.kind.values) == ["3pb-rebar"] and ds.angle.size == 20
    s = ds.isel(kind=0, depth=0, beta=0)
    d = s.measured_depth.values
    np.testing.assert_allclose(s.nominal_strength, s.peak_load / (2 * d))  # Eq. 31, B = 1
    np.testing.assert_allclose(s.span, 2 * LAM * d)
    assert np.all(s.nominal_strength > 1e6) and np.all(s.steps == STEPS)
    assert np.all(s.rebar_spans_supports == 1)
    np.testing.assert_array_equal(s.orientation_tensile_at_peak.sum("angle"),
                                  s.n_tensile_at_peak)
    np.testing.assert_array_equal(s.orientation_shear_at_peak.sum("angle"),
                                  s.n_shear_at_peak)
    np.testing.assert_array_equal(s.orientation_tensile.sum("angle") +
                                  s.orientation_shear.sum("angle"),
                                  s.n_tensile + s.n_shear)
    # the histories: the load rises through the ramp on one beam of two bond-strength seeds
    load = s["load"].values
    assert np.all(np.nanmax(load, axis=1) == s.peak_load.values)
    shutil.rmtree(beams)


@pytest.mark.slow  # the per-member step is tested by default in test_member_time_step
def test_members_of_a_bucket_run_at_their_own_time_step_as_alone(tmp_path):
    """Two beams of one bucket whose solo time steps differ (the shipped beam and it 1.69
    times as dense: a PFC step 1.3 times as long) run as one batch, each at its own step:
    the sweep's dt, histories and nominal strength of each are those of ``bending()`` (the
    call of ``jaxdem bending``) on that beam alone, and each history's time is its steps ×
    its own dt."""
    from jaxdem.labtests.bending import bending

    a = load(shipped_path("rect2d_25x50mm_seed0.nc"))
    layout = bending_sweep.Layout(lam=LAM)
    length = bending_sweep.beam_length("3pb-rebar", DEPTH, layout)
    beams = {0: Assembly(a.position[:, ::-1].copy(), a.radius, a.bonds, a.density,
                         dict(a.info)),
             1: Assembly(a.position[:, ::-1].copy(), a.radius, a.bonds, 1.69 * a.density,
                         dict(a.info))}
    d = tmp_path / "beams"
    d.mkdir()
    for s, b in beams.items():
        save(b, beam_file(d, length, DEPTH, s))
    members = bending_sweep.plan(["3pb-rebar"], [DEPTH], [math.inf], [0, 1])
    loading = dataclasses.replace(default_loading("3pb-rebar"), max_steps=3000)
    runs = bending_sweep.run_members(members, str(d), loading, layout, batch_size=2)
    ds = bending_sweep.combine(runs, members).isel(kind=0, depth=0, beta=0)
    dt = ds["dt"].values
    assert dt[1] / dt[0] == pytest.approx(1.3, rel=1e-12)
    for k, m in enumerate(members):
        assert runs[k].attrs["batch_size"] == 2
        one = bending(beams[m.seed], "3pb-rebar", lam=LAM, seed=m.seed, loading=loading)
        assert dt[k] == one.attrs["dt_s"]
        np.testing.assert_array_equal(ds["step"].values[k], one["step"].values)
        np.testing.assert_allclose(ds["time"].values[k], one["step"].values * dt[k],
                                   rtol=1e-15)
        for v in ("load", "deflection"):
            top = float(np.max(np.abs(one[v].values)))
            np.testing.assert_allclose(ds[v].values[k], one[v].values, rtol=1e-9,
                                       atol=1e-9 * top)
        assert float(ds["nominal_strength"].values[k]) == pytest.approx(
            one.attrs["nominal_strength_pa"], rel=1e-9)


def test_bazant_fit_of_the_size_series_script():
    """sweeps/bending_size_effect_fit.py recovers the law's parameters from exact points,
    and says when D0 runs to a bound (no size effect; faster than LEFM's D^-1/2)."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "sweeps" / \
        "bending_size_effect_fit.py"
    spec = importlib.util.spec_from_file_location("bending_size_effect_fit", path)
    fit = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fit)
    d = np.array([0.025, 0.05, 0.1, 0.2])
    f = fit.fit_bazant(d, fit.bazant(d, 10e6, 0.08))
    assert f["bft_pa"] == pytest.approx(10e6, rel=1e-4)
    assert f["d0_m"] == pytest.approx(0.08, rel=1e-4) and f["bounded"] == 0
    assert fit.fit_bazant(d, np.full(4, 5e6))["bounded"] == 1  # no size effect
    assert fit.fit_bazant(d, 5e6 * (0.025 / d))["bounded"] == -1  # D^-1: past LEFM
    assert math.isnan(fit.fit_bazant(d[:2], np.ones(2))["d0_m"])  # two points: no fit
