"""jaxdem sweep weibull-tension (jaxdem.studies.weibull_tension, Section 3.7.3): crops of the
shipped 60 x 120 mm rectangle as the parent, the bonds they keep, the Weibull strengths drawn,
the size-effect statistics on data with a known answer, and a tiny series of one width
stopped after its first member, refused with other settings, resumed from the command line,
its batched member against the same member run alone."""

import dataclasses
import math

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from jaxdem.cli.main import main  # noqa: E402
from jaxdem.labtests.runner import run_test, stage_scene  # noqa: E402
from jaxdem.labtests.setup import Setup  # noqa: E402
from jaxdem.labtests.uniaxial import Uniaxial, default_loading  # noqa: E402
from jaxdem.studies import weibull_tension as wt  # noqa: E402
from jaxdem.studies.maps import SweepInterrupted  # noqa: E402

STEPS = 1500  # the loading's first steps: enough to compare runs, far short of the peak


@pytest.fixture(scope="module")
def parent():
    return wt.cached_parent("unused", 0.06, 0.12, 0)  # the shipped specimen


def test_plan_keys_seeds_and_windows(parent):
    m = wt.plan([0.03, 0.02], 3)
    assert [x.key for x in m[:4]] == ["W20mm_sample0", "W20mm_sample1", "W20mm_sample2",
                                      "W30mm_sample0"]
    assert len({x.key for x in m}) == 6
    with pytest.raises(ValueError, match="width"):
        wt.plan([0.005], 2)
    with pytest.raises(ValueError, match="distinct"):
        wt.plan([0.02, 0.02], 2)
    with pytest.raises(ValueError, match="samples"):
        wt.plan([0.02], 0)
    seeds = [wt.sample_seeds(0, x) for x in m]
    assert seeds == [wt.sample_seeds(0, x) for x in m]  # reproducible
    assert len({s for pair in seeds for s in pair}) == 12  # every stream its own
    assert seeds != [wt.sample_seeds(1, x) for x in m]
    assert wt.window_problem((0.2, 0.4), 0.18) is None  # the thesis' largest
    assert "does not fit" in wt.window_problem((0.2, 0.4), 0.199)
    assert "does not fit" in wt.window_problem((0.06, 0.06), 0.03)  # 2W > H
    assert parent.info["file"] == "rect2d_60x120mm_seed0.nc"


def test_crops_lie_inside_the_parent_with_h_over_w_two(parent):
    plo, phi = parent.bounds()
    origins = []
    for m in wt.plan([0.02, 0.03], 3):
        a = wt.crop(parent, m, seed=0)
        lo, hi = np.asarray(a.info["lo"]), np.asarray(a.info["hi"])
        np.testing.assert_allclose(hi - lo, [m.width, 2 * m.width], rtol=1e-12)
        assert np.all(lo >= plo) and np.all(hi <= phi)
        assert np.all(a.position >= lo) and np.all(a.position <= hi)
        inside = np.all((parent.position >= lo) & (parent.position <= hi), axis=1)
        assert a.n_particles == inside.sum() > 50  # every parent particle in the window
        b = wt.crop(parent, m, seed=0)
        np.testing.assert_array_equal(a.position, b.position)  # the same crop again
        origins.append(tuple(lo))
    assert len(set(origins)) == 6  # each sample at its own position


def test_the_crop_keeps_exactly_the_bonds_between_kept_particles(parent):
    m = wt.WeibullMember(0.025, 1)
    a = wt.crop(parent, m, seed=0)
    lo, hi = np.asarray(a.info["lo"]), np.asarray(a.info["hi"])
    kept = np.flatnonzero(np.all((parent.position >= lo) & (parent.position <= hi), axis=1))
    # the sample's particles are the parent's, in order, untouched (the genesis' overlaps)
    np.testing.assert_array_equal(a.position, parent.position[kept])
    np.testing.assert_array_equal(a.radius, parent.radius[kept])
    both = np.isin(parent.bonds, kept).all(axis=1)
    want = {tuple(b) for b in parent.bonds[both]}
    got = {(int(kept[i]), int(kept[j])) for i, j in a.bonds}
    assert got == want and len(got) == a.n_bonds > 0
    assert np.isin(parent.bonds, kept).any(axis=1).sum() > both.sum()  # bonds were cut


def test_the_weibull_strengths_drawn_follow_eq_29(parent):
    normal, shear = wt.strengths(110e6, 1.5)
    assert (normal.kind, normal.a, normal.b) == ("weibull", 110e6, 1.5)
    assert (shear.kind, shear.a, shear.b) == ("gaussian", 320e6, 32e6)  # Table 2.2, beta inf
    x = normal.sample(np.random.default_rng(5), 200_000)
    assert x.mean() == pytest.approx(110e6 * math.gamma(1 + 1 / 1.5), rel=0.01)
    assert x.std() == pytest.approx(110e6 * math.sqrt(math.gamma(1 + 2 / 1.5)
                                                      - math.gamma(1 + 1 / 1.5) ** 2),
                                    rel=0.02)
    y = wt.strengths(50e6, 3.0)[0].sample(np.random.default_rng(5), 200_000)
    assert y.mean() == pytest.approx(50e6 * math.gamma(1 + 1 / 3.0), rel=0.01)
    # the scene of a member holds the draws of its own strength seed
    members = wt.plan([0.02], 2)
    setups, samples, _ = wt.member_setups(parent, members, default_loading("tension"),
                                          110e6, 1.5, seed=0)
    for m, s, a in zip(members, setups, samples, strict=True):
        assert s.seed == wt.sample_seeds(0, m)[1] and math.isinf(s.beta)
        sc, _ = stage_scene(Uniaxial("tension"), s)
        b = sc.params.bonds
        sigma = np.asarray(b.d1 * b.kn_a / b.area)[: a.n_bonds]
        want = normal.sample(np.random.default_rng(s.seed), a.n_bonds)
        np.testing.assert_allclose(sigma, want, rtol=1e-9)
        assert np.all(np.asarray(b.d1 * b.kn_a / b.area)[a.n_bonds:] >= 1e11)  # padding


def test_the_size_effect_statistics_on_data_with_a_known_answer():
    w = np.repeat([0.04, 0.08, 0.16], 4)
    # exact power law UTS = c W^-0.5: the slope to round-off, zero width interval
    r = wt.size_effect_test(w, 5e6 * w**-0.5)
    assert r["slope"] == pytest.approx(-0.5, abs=1e-12)
    assert r["slope_ci95_high"] - r["slope_ci95_low"] < 1e-9
    assert r["size_effect"] == "significant" and r["slope_p"] < 1e-6
    # one-way ANOVA by hand: groups {1, 2, 3} and {2, 3, 4}: SSB = 1.5 (1 dof), SSW = 4 (4
    # dof), F = 1.5, p = P(F(1, 4) > 1.5)
    from scipy import stats

    r = wt.size_effect_test(np.repeat([0.04, 0.08], 3), np.array([1.0, 2, 3, 2, 3, 4]))
    assert r["anova_f"] == pytest.approx(1.5) and r["n_samples"] == 6
    assert r["anova_p"] == pytest.approx(stats.f.sf(1.5, 1, 4))
    # the slope's interval by hand: b ± t(0.975, n - 2) s_b, s_b from the residuals
    x, y = np.log(np.repeat([0.04, 0.08], 3)), np.log([1.0, 2, 3, 2, 3, 4])
    b = np.polyfit(x, y, 1)[0]
    res = y - np.polyval(np.polyfit(x, y, 1), x)
    sb = math.sqrt(res @ res / 4 / ((x - x.mean()) @ (x - x.mean())))
    assert r["slope"] == pytest.approx(b)
    assert r["slope_ci95_low"] == pytest.approx(b - stats.t.ppf(0.975, 4) * sb)
    assert r["slope_ci95_high"] == pytest.approx(b + stats.t.ppf(0.975, 4) * sb)
    # no size effect: the same law at every width (seeded): the interval holds 0
    rng = np.random.default_rng(0)
    r = wt.size_effect_test(np.repeat([0.04, 0.08, 0.16, 0.32], 10),
                            rng.normal(10e6, 1e6, 40))
    assert r["slope_ci95_low"] < 0 < r["slope_ci95_high"]
    assert r["slope_p"] > 0.05 and r["anova_p"] > 0.05 and r["size_effect"] == "not significant"
    # NaN members are left out; one width decides nothing
    r = wt.size_effect_test(np.repeat([0.04], 3), np.array([1.0, np.nan, 2.0]))
    assert r["n_samples"] == 2 and r["size_effect"] == "undetermined"
    with pytest.raises(ValueError, match="one value per sample"):
        wt.size_effect_test(np.ones(3), np.ones(4))


def test_tiny_series_stopped_refused_resumed_and_a_member_alone(parent, tmp_path,
                                                               monkeypatch, capsys):
    out = tmp_path / "weibull.nc"
    members = wt.plan([0.02], 2)
    loading = dataclasses.replace(default_loading("tension"), max_steps=STEPS, ramp_steps=500)
    real = wt.run_tests
    batched = {}

    def stop_after_first(test, setups, on_done=None, **k):  # Ctrl-C with one member kept
        def keep(i, ds):
            batched[i] = ds
            if i == 0:
                on_done(i, ds)

        real(test, setups, on_done=keep, **k)
        raise KeyboardInterrupt

    monkeypatch.setattr(wt, "run_tests", stop_after_first)
    with pytest.raises(SweepInterrupted) as e:
        wt.sweep(members, str(out), parent, loading=loading, batch_size=2, devices=1)
    assert e.value.kept == 1 and len(batched) == 2 and not out.exists()
    assert batched[0].attrs["batch_size"] == 2

    def boom(*a, **k):
        raise AssertionError("ran a member")

    monkeypatch.setattr(wt, "run_tests", boom)
    with pytest.raises(ValueError, match="weibull_shape"):
        wt.sweep(members, str(out), parent, shape=2.0, loading=loading, batch_size=2,
                 devices=1)
    monkeypatch.setattr(wt, "run_tests", real)

    # the same series from the command line resumes it: one member kept, one run alone
    assert main(["sweep", "weibull-tension", "--widths-mm", "20", "--samples", "2",
                 "--parent-width-mm", "60", "--parent-height-mm", "120", "--max-steps",
                 str(STEPS), "--ramp-steps", "500", "--cpu-devices", "1", "--batch-size", "2",
                 "--assembly-dir", str(tmp_path / "parents"), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "2 members" in printed and "(1 resumed)" in printed and "W=20 mm: UTS" in printed
    assert not (tmp_path / "weibull.nc.parts").exists()
    assert not (tmp_path / "parents").exists()  # the shipped parent was used
    with xr.open_dataset(out, engine="netcdf4") as ds:
        ds = ds.load()
    assert dict(ds.sizes)["width"] == 1 and dict(ds.sizes)["sample"] == 2
    assert ds.attrs["members_resumed"] == 1 and ds.attrs["parent"] == parent.info["file"]
    assert np.all(ds.steps.values == STEPS) and np.all(ds.stopped_by.values == "steps")
    for k, m in enumerate(members):
        a = wt.crop(parent, m, seed=0)
        np.testing.assert_allclose(ds.origin.values[0, k], a.info["lo"])
        assert ds.n_particles.values[0, k] == a.n_particles
        assert ds.n_bonds.values[0, k] == a.n_bonds
    np.testing.assert_allclose(ds.uts.values[0], np.nanmax(-ds.axial_stress.values[0], axis=1))
    assert ds.uts_mean.values[0] == pytest.approx(ds.uts.values[0].mean())
    assert ds.uts_cv.values[0] == pytest.approx(ds.uts.values[0].std(ddof=1)
                                                / ds.uts.values[0].mean())
    assert ds.attrs["size_effect"] == "undetermined"  # one width
    # sample 1: in the batch of two (padded), resumed alone (padded), and run alone unpadded
    # on its own crop at the batch's time step give one history
    m = members[1]
    a = wt.crop(parent, m, seed=0)
    alone = run_test(Uniaxial("tension"), Setup(a, strengths=wt.strengths(), loading=loading,
                                                seed=wt.sample_seeds(0, m)[1],
                                                dt=float(ds.dt.values[0, 1])))
    stress = ds.axial_stress.values[0, 1][: alone.sizes["record"]]
    for other in (alone.axial_stress.values, batched[1].axial_stress.values):
        np.testing.assert_allclose(stress, other, rtol=1e-7, atol=1e-7 * np.abs(other).max())
    assert alone.attrs["n_particles"] == batched[1].attrs["n_particles"] == a.n_particles
    setups, _, _ = wt.member_setups(parent, members, loading, 110e6, 1.5, seed=0)
    assert setups[1].ghosts > 0  # it was padded
    assert alone.attrs["width_m"] == pytest.approx(batched[1].attrs["width_m"])
