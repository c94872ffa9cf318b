"""Figures for papers (issue 17 §3): the size effect on log–log axes against D/d̄ with
Bažant's law σ_N = B f_t / sqrt(1 + D/D_0) fitted per β, crack maps in mm with the specimen
outline and tension and shear cracks coloured apart, the volumetric-strain curve, legends
outside the data, the atomic figure writer, and the one decision of a file's kind."""

from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from jaxdem.cli.main import main  # noqa: E402
from jaxdem.common.kinds import describe_kind, file_kind  # noqa: E402
from jaxdem.plots import figures  # noqa: E402

BFT = {0.1: 9.5e6, np.inf: 6.0e6}  # B f_t [Pa] per β
D0 = {0.1: 0.06, np.inf: 0.15}  # D_0 [m] per β
DIAMS = np.array([0.04, 0.08, 0.16, 0.28])  # D [m]
DBAR = 2.4e-3  # mean particle diameter [m]


def size_map() -> xr.Dataset:
    """A map whose BTS follows Bažant's law exactly (both seeds), one member not run (NaN)."""
    betas = list(BFT)
    peak = np.array([[[figures.bazant_size_effect(d, BFT[b], D0[b])] * 2 for d in DIAMS]
                     for b in betas])  # [beta, diameter, seed]
    peak[0, -1, 1] = np.nan
    scen = np.full(peak.shape, "II", dtype=object)
    return xr.Dataset({"bts_peak": (("beta", "diameter", "seed"), peak, {"units": "Pa"}),
                       "bts_initiation": (("beta", "diameter", "seed"), 0.8 * peak),
                       "scenario": (("beta", "diameter", "seed"), scen)},
                      coords={"beta": betas, "diameter": DIAMS, "seed": [0, 1]},
                      attrs={"dim": 2})


def uniaxial_result(dim: int = 2, c: int = 30) -> xr.Dataset:
    """A small uniaxial compression result: curves over ``record`` and ``c`` cracks inside
    a 20 × 40 mm specimen centred at (12, 25) mm (every third a shear crack)."""
    rng = np.random.default_rng(3)
    centre = [0.012, 0.025] if dim == 2 else [0.012, 0.012, 0.025]
    pos = np.asarray(centre) + rng.uniform(-0.009, 0.009, (c, dim))
    nrm = rng.normal(size=(c, dim))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    ea = np.linspace(0.0, 4e-3, 41)
    el = 0.2 * ea + 150.0 * ea**2  # lateral expansion grows faster: the specimen dilates
    return xr.Dataset(
        {"axial_strain": ("record", ea), "lateral_strain": ("record", el),
         "axial_stress": ("record", 30e9 * ea * (1.0 - ea / 8e-3)),
         "crack_step": ("crack", np.arange(c) * 7),
         "crack_mode": ("crack", np.where(np.arange(c) % 3 == 0, 2, 1).astype(np.int8)),
         "crack_position": (("crack", "axis"), pos), "crack_normal": (("crack", "axis"), nrm),
         "crack_rbar": ("crack", np.full(c, 3e-4))},
        coords={"axis": list("xyz"[:dim])},
        attrs={"test": "uniaxial", "dim": dim, "beta": 0.1, "mode": "compression",
               "width_m": 0.02, "height_m": 0.04, "centre_m": centre})


def test_fit_bazant_recovers_b_ft_and_d0():
    for b in BFT:
        d = np.repeat(DIAMS, 3)
        bft, d0 = figures.fit_bazant(d, figures.bazant_size_effect(d, BFT[b], D0[b]))
        assert bft == pytest.approx(BFT[b], rel=1e-6) and d0 == pytest.approx(D0[b], rel=1e-6)
    # no fall with D: nothing for the law to fit, D_0 = inf and B f_t the mean
    assert figures.fit_bazant(DIAMS, np.full(4, 5e6)) == (pytest.approx(5e6), math.inf)
    with pytest.raises(ValueError, match="two diameters"):
        figures.fit_bazant([0.04, 0.04, 0.08], [5e6, 5e6, np.nan])


def test_size_effect_log_log_against_d_over_dbar_with_the_fit():
    ds = size_map()
    ax, fits = figures.bts_size_effect(ds, ax=plt.figure().gca(), normalise=False, log=True,
                                       fit=True, d_mean=DBAR)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_xlabel() == "D / d̄ (d̄ = 2.4 mm)" and ax.get_ylabel() == "BTS [MPa]"
    for b in BFT:  # the NaN member of β = 0.1 is left out of its fit
        assert fits[b]["bft_pa"] == pytest.approx(BFT[b], rel=1e-6)
        assert fits[b]["d0_m"] == pytest.approx(D0[b], rel=1e-6)
        assert fits[b]["d0_over_dmean"] == pytest.approx(D0[b] / DBAR, rel=1e-6)
    points = ax.containers[0].lines[0]  # β = 0.1: the seed means
    curve = [ln for ln in ax.lines if ln.get_label().startswith("Bažant")][0]  # its fit
    assert curve.get_label() == "Bažant: Bf_t = 9.5 MPa, D_0 = 25 d̄"
    np.testing.assert_allclose(points.get_xdata(), DIAMS / DBAR)
    np.testing.assert_allclose(points.get_ydata(),
                               ds.bts_peak.sel(beta=0.1).mean("seed").values / 1e6)
    x, y = np.asarray(curve.get_xdata()), np.asarray(curve.get_ydata())
    np.testing.assert_allclose(y, figures.bazant_size_effect(x * DBAR, BFT[0.1], D0[0.1]) / 1e6,
                               rtol=1e-6)
    assert curve.get_color() == points.get_color()
    plt.close(ax.figure)


def test_a_map_gives_its_own_mean_particle_diameter():
    """A map of this version records d̄ per member (NaN where a member did not run): the
    size-effect axis reads it without ``d_mean``."""
    ds = size_map()
    assert figures.mean_particle_diameter(ds) is None
    dp = np.full(ds.bts_peak.shape, DBAR)
    dp[0, -1, 1] = np.nan
    ds["mean_particle_diameter"] = (("beta", "diameter", "seed"), dp)
    assert figures.mean_particle_diameter(ds) == pytest.approx(DBAR, rel=1e-12)
    ax = figures.bts_size_effect(ds, ax=plt.figure().gca(), normalise=False, log=True)
    assert ax.get_xlabel() == "D / d̄ (d̄ = 2.4 mm)"
    plt.close(ax.figure)


def test_size_effect_old_call_returns_the_axes():
    ax = figures.bts_size_effect(size_map(), ax=plt.figure().gca())
    assert ax.get_xlabel() == "D [mm]" and ax.get_xscale() == "linear"
    points = ax.containers[0].lines[0]
    np.testing.assert_allclose(points.get_xdata(), DIAMS * 1e3)
    assert points.get_ydata()[-1] == pytest.approx(1.0)  # normalised at the largest D
    plt.close(ax.figure)


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_legends_do_not_cover_the_data():
    ds = size_map()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4))
    figures.bts_size_effect(ds, ax=a1, log=True, fit=True, d_mean=DBAR)
    figures.failure_map(ds, ax=a2)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    for ax in (a1, a2):  # right of the axes: no overlap with the data area
        assert not _overlap(ax.get_legend().get_window_extent(r), ax.get_window_extent(r))
    axv = figures.volumetric_figure(uniaxial_result())
    leg = axv.get_legend()
    assert leg.get_frame().get_alpha() == pytest.approx(0.8) and leg._loc == 0  # "best"
    plt.close("all")


@pytest.mark.parametrize("dim", [2, 3])
def test_volumetric_strain_closed_form(dim):
    ea = np.array([0.0, 1e-3, 2e-3, 3e-3])
    el = np.array([0.0, 2e-4, 1e-3, 3e-3])  # expansion positive, as a result file holds it
    ev = figures.volumetric_strain(ea, el, dim)
    np.testing.assert_allclose(ev, ea - (1.0 if dim == 2 else 2.0) * el, rtol=0, atol=0)
    ds = uniaxial_result(dim)
    ax = figures.volumetric_figure(ds)
    axial, lateral, vol, peak = ax.lines[:4]
    sig = ds.axial_stress.values / 1e6
    np.testing.assert_allclose(axial.get_xdata(), 100 * ds.axial_strain.values)
    np.testing.assert_allclose(lateral.get_xdata(), -100 * ds.lateral_strain.values)
    want = ds.axial_strain.values - (dim - 1) * ds.lateral_strain.values  # ε_a + (d−1) ε_l
    np.testing.assert_allclose(vol.get_xdata(), 100 * want, rtol=1e-12)
    np.testing.assert_allclose(vol.get_ydata(), sig)
    k = int(np.argmax(want))
    assert 0 < k < len(want) - 1  # the curve turns back: the specimen dilates
    assert peak.get_ydata()[0] == pytest.approx(sig[k])  # σ_cd at the largest ε_v
    assert ("ε_a + 2ε_l" if dim == 3 else "ε_a + ε_l") in vol.get_label()
    with pytest.raises(ValueError, match="dim"):
        figures.volumetric_strain(ea, el, 1)
    plt.close(ax.figure)


@pytest.mark.parametrize("dim", [2, 3])
def test_result_crack_map_mm_outline_and_modes_by_colour(dim):
    ds = uniaxial_result(dim)
    ax = figures.result_crack_map(ds)
    tension, shear = [c for c in ax.collections if isinstance(c, LineCollection)]
    mode = ds.crack_mode.values
    assert len(tension.get_segments()) == int((mode == 1).sum()) == 20
    assert len(shear.get_segments()) == int((mode == 2).sum()) == 10
    assert tuple(tension.get_colors()[0]) != tuple(shear.get_colors()[0])
    np.testing.assert_allclose(tension.get_colors()[0], matplotlib.colors.to_rgba("tab:blue"))
    np.testing.assert_allclose(shear.get_colors()[0], matplotlib.colors.to_rgba("tab:red"))
    (box,) = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert box.get_xy() == pytest.approx((2.0, 5.0))  # centre − half sides, mm
    assert box.get_width() == pytest.approx(20.0) and box.get_height() == pytest.approx(40.0)
    assert ax.get_xlabel() == "x [mm]"
    assert ax.get_ylabel() == ("y [mm]" if dim == 2 else "z [mm]")
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["tension cracks (20)", "shear cracks (10)"]
    assert len(ax.figure.axes) == 1  # coloured by mode: no colorbar
    assert ax.get_title() == "30 micro-cracks"
    plt.close(ax.figure)
    old = ds.copy()
    del old.attrs["centre_m"]  # a result written before issue 17: no outline
    assert figures.specimen_outline(old.attrs) is None
    with pytest.raises(ValueError, match="color_by"):
        figures.crack_map(ds.crack_position.values, ds.crack_normal.values, 3e-4,
                          ds.crack_step.values, dim=dim, color_by="mode")


def test_save_figure_is_atomic(tmp_path, monkeypatch):
    fig = plt.figure()
    fig.gca().plot([0, 1], [0, 1])
    out = tmp_path / "fig.pdf"
    out.write_bytes(b"old")
    seen = []
    real = os.replace

    def spy(src, dst):  # at the rename: the whole figure in the temporary, the old file kept
        seen.append((src, open(src, "rb").read(5), open(dst, "rb").read()))
        real(src, dst)

    monkeypatch.setattr(os, "replace", spy)
    figures.save_figure(fig, out)
    ((src, head, before),) = seen
    assert os.path.dirname(src) == str(tmp_path) and head == b"%PDF-" and before == b"old"
    assert out.read_bytes()[:5] == b"%PDF-" and sorted(os.listdir(tmp_path)) == ["fig.pdf"]

    def fail(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(fig, "savefig", fail)
    with pytest.raises(RuntimeError):
        figures.save_figure(fig, tmp_path / "new.png")
    assert sorted(os.listdir(tmp_path)) == ["fig.pdf"]  # nothing half-written left
    plt.close(fig)


def test_cli_plots_the_paper_figures(tmp_path, capsys):
    size_map().to_netcdf(tmp_path / "map.nc", engine="netcdf4")
    assert main(["plot", str(tmp_path / "map.nc"), "--mean-diameter-mm", "2.4"]) == 0
    out = capsys.readouterr().out
    assert "beta = 0.1: Bazant B f_t = 9.5 MPa, D_0 = 60 mm" in out
    assert (tmp_path / "map.png").stat().st_size > 10_000
    uniaxial_result().to_netcdf(tmp_path / "ucs.nc", engine="netcdf4")
    assert main(["plot", str(tmp_path / "ucs.nc")]) == 0
    assert (tmp_path / "ucs.png").stat().st_size > 10_000
    with pytest.raises(SystemExit) as e:  # the flag applies to map files only
        main(["plot", str(tmp_path / "ucs.nc"), "--mean-diameter-mm", "2", "--force"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--mean-diameter-mm applies only to a map file" in err[0]
    plt.close("all")


def test_one_decision_of_a_file_kind():
    assert file_kind(size_map()) == "map" and describe_kind(size_map()).startswith("a map")
    res = uniaxial_result()
    assert file_kind(res) == "result"
    assert describe_kind(res) == "a result file of a uniaxial test"
    asm = xr.Dataset({"position": (("p", "axis"), np.zeros((2, 2))),
                      "radius": ("p", np.ones(2)), "bonds": (("b", "end"), [[0, 1]])})
    assert file_kind(asm) == "assembly"
    other = xr.Dataset({"force": ("record", np.zeros(3))})
    assert file_kind(other) == "other" and describe_kind(other) == "variables: force"
