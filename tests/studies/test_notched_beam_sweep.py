"""jaxdem sweep notched-beam (jaxdem.studies.notched_beam_sweep): a two-member sweep (two
strength ratios) of the tiny notched beam (the shipped 25 x 50 mm rectangle on its side) run
as one batch, stopped after its first member, refused with other settings, resumed from the
command line; the batched member against the same member run alone by notched_beam(); the
stage rule on a made-up load curve."""

import dataclasses
import math

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from helpers import SMALL_2D  # noqa: E402

from jaxdem.cli.main import main  # noqa: E402
from jaxdem.labtests.notched_beam import default_loading, notched_beam  # noqa: E402
from jaxdem.specimens.assembly import Assembly, load, save  # noqa: E402
from jaxdem.studies import notched_beam_sweep as nbs  # noqa: E402
from jaxdem.studies.maps import SweepInterrupted  # noqa: E402

STEPS = 9000  # past the tiny beam's first damage (its peak is near step 8,000)
SPAN = 0.04
CRACK = 0.0025


@pytest.fixture(scope="module")
def beam() -> Assembly:
    a = load(SMALL_2D)
    return Assembly(a.position[:, ::-1].copy(), a.radius, a.bonds, a.density, dict(a.info))


def test_plan_keys_and_stages():
    m = nbs.plan([0.004, 0.006], [0.0], [0.1, math.inf], [5e6], [10.0, 64.0], [0, 1])
    assert len(m) == 16 and len({x.key for x in m}) == 16
    assert m[0].key == "a4mm_w0mm_beta0.1_sn5MPa_ratio10_seed0"
    assert len({nbs._bucket(x) for x in m}) == 4  # notch depth x finite beta
    with pytest.raises(ValueError, match="strength_ratio"):
        nbs.plan([0.004], [0.0], [0.1], [5e6], [0.0], [0])
    with pytest.raises(ValueError, match="notch_depth"):
        nbs.plan([0.0], [0.0], [0.1], [5e6], [1.0], [0])
    s = nbs.strengths(m[0], 0.01)
    assert (s[0].a, s[0].b) == (5e6, 5e4) and s[1].a == pytest.approx(50e6)
    # a load rising 0..10 over records 0..10, falling to 6 by record 14; first break at 8
    load_curve = np.r_[np.arange(11.0), 9.5, 8.5, 7.5, 6.0]
    broken = (np.arange(15) >= 8).astype(int)
    r = nbs.stage_records(load_curve, broken)
    assert r == {"A": 5, "B": 7, "C": 8, "D": 9, "E": 8, "F": 10, "G": 12, "H": 13}


def test_tiny_sweep_batched_member_equals_a_lone_run_and_resumes(beam, tmp_path, monkeypatch,
                                                                capsys):
    out = tmp_path / "nb.nc"
    members = nbs.plan([CRACK], [0.0], [0.1], [5e6], [10.0, 64.0], [0])
    loading = dataclasses.replace(default_loading(), max_steps=STEPS)
    layout = nbs.Layout(span=SPAN)
    path = tmp_path / "beam.nc"
    save(beam, path)
    beams = nbs.Beams(assembly=load(path))
    real = nbs.run_watched

    def stop_after_first(*a, on_done=None, **k):  # Ctrl-C once the first member is kept
        def done(i, *rest):
            on_done(i, *rest)
            raise KeyboardInterrupt

        return real(*a, on_done=done, **k)

    monkeypatch.setattr(nbs, "run_watched", stop_after_first)
    with pytest.raises(SweepInterrupted) as e:
        nbs.sweep(members, str(out), beams, layout=layout, loading=loading, batch_size=2,
                  devices=1)
    assert e.value.kept == 1 and not out.exists()
    part = tmp_path / "nb.nc.parts" / (members[0].key + ".nc")
    with xr.open_dataset(part, engine="netcdf4") as f:
        kept = f.load()
    assert kept.attrs["batch_members"] == 2  # it ran in a batch of two

    def boom(*a, **k):
        raise AssertionError("ran a member")

    monkeypatch.setattr(nbs, "run_watched", boom)
    with pytest.raises(ValueError, match="max_steps"):
        nbs.sweep(members, str(out), beams, layout=layout,
                  loading=dataclasses.replace(loading, max_steps=2 * STEPS), devices=1)
    with pytest.raises(ValueError, match="layout_span"):
        nbs.sweep(members, str(out), beams, loading=loading, devices=1)
    monkeypatch.setattr(nbs, "run_watched", real)

    # the same sweep from the command line resumes it: one member kept, one run
    assert main(["sweep", "notched-beam", "--assembly", str(path), "--span-mm", "40",
                 "--notch-depth-mm", "2.5", "--beta", "0.1", "--strength-ratio", "10,64",
                 "--refine-level", "0", "--max-steps", str(STEPS), "--cpu-devices", "1",
                 "--batch-size", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "2 members" in printed and "(1 resumed)" in printed
    assert not part.parent.exists()
    with xr.open_dataset(out, engine="netcdf4") as f:
        ds = f.load()
    assert ds.peak_load.dims == nbs.DIMS and dict(ds.sizes)["strength_ratio"] == 2
    assert ds.sizes["stage"] == len(nbs.STAGES) and ds.attrs["members_resumed"] == 1
    assert ds.ae_energy.dims == nbs.DIMS + ("event",)
    assert ds.ae_position.dims == nbs.DIMS + ("event", "axis")
    assert np.all(ds.steps == STEPS) and np.all(ds.ae_total_count > 0)

    # the batched member against the same member run alone at the sweep's time step
    sel = ds.isel(notch_depth=0, notch_width=0, beta=0, normal_strength=0, strength_ratio=0,
                  seed=0)
    one = notched_beam(beam, beta=0.1, span=SPAN, crack_depth=CRACK,
                       strengths=nbs.strengths(members[0], 0.01), seed=0, loading=loading,
                       dt=float(sel.dt))
    n = one.sizes["record"]
    assert int((sel.step >= 0).sum()) == n
    for v in ("load", "cmod", "deflection"):
        np.testing.assert_allclose(sel[v].values[:n], one[v].values, rtol=1e-9,
                                   atol=1e-12 * float(np.abs(one[v]).max()))
    np.testing.assert_array_equal(sel.n_broken.values[:n], one.n_broken.values)
    e = one.sizes["event"]
    assert e == int(sel.ae_total_count) > 0
    np.testing.assert_array_equal(sel.ae_step.values[:e], one.ae_step.values)
    np.testing.assert_allclose(sel.ae_energy.values[:e], one.ae_energy.values, rtol=1e-9)
    for name in ("peak_fpz_width", "peak_fpz_length", "cmod_at_peak", "ae_total_energy",
                 "peak_zone_width", "peak_zone_length"):
        key = {"ae_total_energy": "ae_total_energy_j"}.get(name, name + "_m")
        assert float(sel[name]) == pytest.approx(one.attrs[key], rel=1e-9), name
    assert float(sel.peak_load) == pytest.approx(one.attrs["peak_load_n_per_m"], rel=1e-9)
    assert int(sel.peak_n_events) == one.attrs["peak_n_events"]
    # the stage FPZ at the peak reads the end catalog's events dated up to the peak record
    f = list(nbs.STAGES).index("F")
    assert int(sel.stage_step.values[f]) == int(one.step.values[one.attrs["peak_index"]])
    assert float(sel.stage_cmod.values[f]) == pytest.approx(one.attrs["cmod_at_peak_m"])
