"""``jaxdem plot`` draws what each file holds (issue 17 §3): an assembly (particles as circles
of their true radii, bonds as lines, in mm), a β-sweep summary (UCS, UTS and UCS/UTS against
β with β = ∞ at the right end), an envelope (σ1 against σ3 and the Hoek–Brown curve of
Eq. 12), and crack maps in mm with tension and shear told apart, the 3D Brazilian slice drawn
in its disk's x–y plane."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402

from jaxdem.cli.main import main  # noqa: E402
from jaxdem.plots import figures  # noqa: E402
from jaxdem.specimens import assembly as asm  # noqa: E402

R = 0.5e-3  # lattice radius [m]


def lattice(dim: int, n: int = 6, nz: int = 1) -> asm.Assembly:
    """A square (2D) or cubic (3D, ``nz`` layers) lattice of touching particles, bonded to
    their lattice neighbours."""
    axes = [np.arange(n)] * 2 + ([np.arange(nz)] if dim == 3 else [])
    idx = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    pos = idx * 2.0 * R + R
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    i, j = np.nonzero(np.triu(np.isclose(d, 2.0 * R), 1))
    return asm.Assembly(pos, np.full(len(pos), R), np.stack([i, j], 1), 2630.0,
                        {"porosity": 0.2146, "seed": 0})


def beta_sweep_summary() -> xr.Dataset:
    rng = np.random.default_rng(0)
    betas = [0.015, 0.1, 1.0, np.inf]
    ucs = np.array([60.0, 45.0, 30.0, 25.0])[:, None] * 1e6 * rng.uniform(0.9, 1.1, (4, 2))
    uts = np.array([8.0, 7.0, 6.5, 6.0])[:, None] * 1e6 * rng.uniform(0.9, 1.1, (4, 2))
    peak = np.stack([ucs, uts])
    ds = xr.Dataset({"peak_stress": (("mode", "beta", "seed"), peak, {"units": "Pa"}),
                     "young_modulus": (("mode", "beta", "seed"), np.full(peak.shape, 30e9)),
                     "poisson_ratio": (("mode", "beta", "seed"), np.full(peak.shape, 0.2))},
                    coords={"mode": ["compression", "tension"], "beta": betas, "seed": [0, 1]},
                    attrs={"n_particles": 100, "n_bonds": 200})
    ds["strength_ratio"] = ds.peak_stress.sel(mode="compression") / ds.peak_stress.sel(
        mode="tension")
    return ds


SC, M, S, ST = 40e6, 9.0, 1.0, 4.2e6


def envelope() -> xr.Dataset:
    from jaxdem.analysis.hoek_brown import hoek_brown

    s3 = np.array([0.0, 2e6, 5e6, 10e6, -ST, -ST])
    s1 = np.array([SC, hoek_brown(2e6, SC, M, S), hoek_brown(5e6, SC, M, S),
                   hoek_brown(10e6, SC, M, S), 0.0, 0.0])
    s3[4:], s1[4:] = [-ST, -ST * 0.9], [0.0, 1e6]
    return xr.Dataset({"sigma3": ("test", s3, {"units": "Pa"}),
                       "sigma1": ("test", s1, {"units": "Pa"}),
                       "mode": ("test", np.array(["compression"] * 4 + ["tension"] * 2)),
                       "confining": ("test", np.maximum(s3, 0.0))},
                      attrs={"beta": 0.1, "seed": 0, "hb_m": M, "hb_s": S,
                             "hb_sigma_c_pa": SC, "sigma_t_pa": ST, "strength_ratio": SC / ST})


def brazilian3d_result(c: int = 40) -> xr.Dataset:
    """A 3D Brazilian result (slice along z): cracks inside the disk, normals in x–y."""
    rng = np.random.default_rng(1)
    r, th = 0.01 * np.sqrt(rng.uniform(0, 1, c)), rng.uniform(0, 2 * np.pi, c)
    pos = np.stack([0.012 + r * np.cos(th), 0.012 + r * np.sin(th),
                    rng.uniform(0.0, 0.005, c)], 1)
    nrm = np.stack([np.ones(c), rng.normal(0, 0.3, c), rng.normal(0, 0.1, c)], 1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    rec = np.linspace(0, 1, 50)
    return xr.Dataset(
        {"displacement": ("record", rec * 1e-4), "nominal_stress": ("record", 5e6 * rec),
         "crack_step": ("crack", np.arange(c) * 10),
         "crack_mode": ("crack", (1 + (np.arange(c) % 3 == 0)).astype(np.int8)),
         "crack_position": (("crack", "axis"), pos), "crack_normal": (("crack", "axis"), nrm),
         "crack_rbar": ("crack", np.full(c, 4e-4))},
        attrs={"test": "brazilian", "dim": 3, "beta": 0.1, "scenario": "II",
               "diameter_m": 0.024, "thickness_m": 0.005, "centre_m": [0.012, 0.012, 0.0025]})


def notched_result(n: int = 30) -> xr.Dataset:
    """A notched beam's result: a load-CMOD curve and an AE cloud above a notch at x = 40 mm
    (mouth at y = 0, a = 6 mm), a third of the events broken."""
    rng = np.random.default_rng(2)
    pos = np.stack([0.040 + rng.normal(0, 0.002, n), 0.006 + rng.uniform(0, 0.02, n)], 1)
    rec = np.linspace(0, 1, 40)
    return xr.Dataset(
        {"cmod": ("record", rec * 1e-4), "load": ("record", 2e5 * np.sin(np.pi * rec)),
         "ae_position": (("event", "axis"), pos), "ae_step": ("event", np.arange(n) * 100),
         "ae_break_step": ("event", np.where(np.arange(n) % 3 == 0, np.arange(n) * 100, -1)),
         "ae_damage": ("event", rng.uniform(0, 1, n)),
         "ae_energy": ("event", 10 ** rng.uniform(-5, -3, n))},
        attrs={"test": "notched three-point bending", "dim": 2, "beta": 0.1,
               "peak_index": 20, "crack_x_m": 0.040, "crack_depth_m": 0.006,
               "mouth_y_m": 0.0})


def _plot(tmp_path, path):
    png = tmp_path / (path.stem + ".png")
    assert main(["plot", str(path), "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000
    plt.close("all")


@pytest.mark.parametrize("dim", [2, 3])
def test_cli_plots_an_assembly(tmp_path, dim):
    nc = tmp_path / "a.nc"
    asm.save(lattice(dim, nz=3), nc)
    _plot(tmp_path, nc)


def test_cli_plots_a_beta_sweep_and_an_envelope(tmp_path):
    for name, ds in (("sweep.nc", beta_sweep_summary()), ("env.nc", envelope())):
        ds.to_netcdf(tmp_path / name, engine="netcdf4")
        _plot(tmp_path, tmp_path / name)
    assert (tmp_path / "sweep.png").exists() and (tmp_path / "env.png").exists()


def test_cli_plots_a_3d_brazilian_result(tmp_path):
    brazilian3d_result().to_netcdf(tmp_path / "b.nc", engine="netcdf4")
    _plot(tmp_path, tmp_path / "b.nc")


def test_assembly_figure_circles_and_bonds():
    a = lattice(2)
    ds = asm.to_dataset(a)
    ax = figures.assembly_figure(ds)
    (circles,) = [c for c in ax.collections if isinstance(c, EllipseCollection)]
    (lines,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(circles.get_offsets()) == a.n_particles
    np.testing.assert_allclose(circles.get_offsets(), a.position * 1e3)
    np.testing.assert_allclose(circles.get_widths(), 2 * R * 1e3)  # true diameters, mm
    assert len(lines.get_segments()) == a.n_bonds
    title = ax.get_title()
    assert f"{a.n_particles} particles" in title and f"{a.n_bonds} bonds" in title
    assert "porosity 0.215" in title and ax.get_xlabel() == "x [mm]"
    plt.close(ax.figure)


def test_assembly_plane_thin_slice_and_cylinder():
    slab = lattice(3, n=8, nz=2).position  # thin along z: its x–y plane
    assert figures.assembly_plane(slab) == (0, 1)
    thin_y = slab[:, [0, 2, 1]]  # thin along y: x–z
    assert figures.assembly_plane(thin_y) == (0, 2)
    cube = lattice(3, n=4, nz=4).position  # not thin: x–z
    assert figures.assembly_plane(cube) == (0, 2)


def test_beta_sweep_figure_inf_at_the_right_end():
    ds = beta_sweep_summary()
    ax1, ax2 = figures.beta_sweep_figure(ds)
    assert ax1.get_xscale() == "log" and ax2.get_xscale() == "log"
    labels = [t.get_text() for t in ax1.get_xticklabels()]
    assert labels[-1] == "∞" and labels[0] == "0.015"
    ticks = ax1.get_xticks()
    assert ticks[-1] > ticks[-2]  # ∞ drawn right of every finite β
    ucs_line = ax1.lines[0]
    np.testing.assert_allclose(ucs_line.get_ydata(),
                               ds.peak_stress.sel(mode="compression").mean("seed") / 1e6)
    np.testing.assert_allclose(ax2.lines[0].get_ydata(), ds.strength_ratio.mean("seed"))
    assert len(ax1.get_legend().get_texts()) == 2
    plt.close(ax1.figure)


def test_envelope_figure_hoek_brown_curve():
    ds = envelope()
    ax = figures.envelope_figure(ds)
    curve = ax.lines[0]
    x, y = np.asarray(curve.get_xdata()), np.asarray(curve.get_ydata())
    assert x[0] == pytest.approx(-ST / 1e6) and x[-1] == pytest.approx(10.0)
    k = int(np.flatnonzero(x == 0.0)[0])
    assert y[k] == pytest.approx(SC * np.sqrt(S) / 1e6)  # σ1 = σc √s at σ3 = 0
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("m = 9" in t and "s = 1" in t for t in legend)
    points = np.concatenate([ln.get_xdata() for ln in ax.lines[1:3]])
    assert points.size == ds.sizes["test"]
    assert ax.get_xlabel() == "σ3 [MPa]" and ax.get_ylabel() == "σ1 [MPa]"
    plt.close(ax.figure)


def test_crack_map_mm_modes_and_slice_plane():
    ds = brazilian3d_result()
    c = np.asarray(ds.attrs["centre_m"])
    ax = figures.crack_map(ds.crack_position.values, ds.crack_normal.values,
                           ds.crack_rbar.values, ds.crack_step.values, dim=3, plane=(0, 1),
                           units="mm", mode=ds.crack_mode.values,
                           disk=(c[0], c[1], 0.012))
    tension, shear = ax.collections
    mode = ds.crack_mode.values
    assert len(tension.get_segments()) == int((mode == 1).sum())
    assert len(shear.get_segments()) == int((mode == 2).sum())
    assert tension.get_linestyle() != shear.get_linestyle()
    seg = np.concatenate([np.asarray(tension.get_segments()), np.asarray(shear.get_segments())])
    pos = np.concatenate([ds.crack_position.values[mode == 1],
                          ds.crack_position.values[mode == 2]])
    np.testing.assert_allclose(seg.mean(axis=1), pos[:, :2] * 1e3, rtol=1e-12)  # x–y, mm
    (disk,) = ax.patches
    assert disk.get_radius() == pytest.approx(12.0)
    assert ax.get_xlabel() == "x [mm]" and ax.get_ylabel() == "y [mm]"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[0].startswith("tension") and legend[1].startswith("shear")
    plt.close(ax.figure)


def test_notched_beam_figures(tmp_path):
    """`jaxdem plot` draws a notched beam's result (force-CMOD, the AE cloud, the energy
    histogram); the cloud has one dot per event and the notch from the mouth to its tip, in
    mm, and refuses an unknown colouring."""
    from jaxdem.plots.figures import ae_cloud, ae_energy_histogram

    ds = notched_result()
    ds.to_netcdf(tmp_path / "nb.nc", engine="netcdf4")
    _plot(tmp_path, tmp_path / "nb.nc")
    ax = ae_cloud(ds, color_by="damage")
    dots = ax.collections[0].get_offsets()
    assert len(dots) == 30 and float(np.min(dots[:, 1])) >= 6.0
    (notch,) = [ln for ln in ax.get_lines() if ln.get_label() == "notch"]
    np.testing.assert_allclose(notch.get_xydata(), [[40.0, 0.0], [40.0, 6.0]])
    assert ax.get_title() == "30 AE events"
    h = ae_energy_histogram(ds)
    assert sum(p.get_height() for p in h.patches) == 30
    with pytest.raises(ValueError, match="color_by"):
        ae_cloud(ds, color_by="energy")
    plt.close("all")


def scratch_result(layer: bool = False) -> xr.Dataset:
    """A scratch result on 0–80 mm in 0.02 mm steps: F_h a random walk about 20 kN (brown
    noise, β_s ≈ 2 below Nyquist) with a 3 kN dip over the layer at 40–60 mm, F_v = F_h/2,
    and a crack catalog of 5 cracks."""
    rng = np.random.default_rng(3)
    s = np.arange(0.0, 0.080, 2e-5)
    walk = np.cumsum(rng.normal(0.0, 20.0, s.size))
    fh = 20e3 + walk - walk.mean() - np.where((s > 0.04) & (s < 0.06), 3e3, 0.0)
    attrs = dict(test="scratch", dim=3, window_5_3_m=[0.010, 0.070], depth_m=0.01,
                 mean_diameter_m=2.13e-3)
    if layer:
        attrs.update(layer_material="soft", layer_lo_m=0.04, layer_hi_m=0.06,
                     valley_cutoff_m=0.01)
    k = 5
    return xr.Dataset(
        {"distance": ("record", s), "force_h": ("record", fh), "force_v": ("record", fh / 2),
         "crack_position": (("crack", "axis"), rng.uniform(0.0, 0.02, (k, 3))),
         "crack_normal": (("crack", "axis"), np.tile([0.0, 0.0, 1.0], (k, 1))),
         "crack_rbar": ("crack", np.full(k, 1e-3)), "crack_step": ("crack", np.arange(k)),
         "crack_mode": ("crack", np.array([1, 2, 1, 1, 2]))}, attrs=attrs)


@pytest.mark.parametrize("layer", [False, True])
def test_scratch_figure(tmp_path, layer):
    """`jaxdem plot` draws a scratch result; the figure's mean F_h is the window's mean, the
    histogram's fractions sum to 1, the spectrum's fitted exponent of the random walk is
    near 2, and a layered cut shades its layer and draws the low-passed F_h."""
    ds = scratch_result(layer)
    ds.to_netcdf(tmp_path / "cut.nc", engine="netcdf4")
    _plot(tmp_path, tmp_path / "cut.nc")
    axes = figures.scratch_figure(ds)
    s, fh = ds["distance"].values, ds["force_h"].values
    m = (s >= 0.010) & (s <= 0.070)
    labels = [ln.get_label() for ln in axes[0].get_lines()]
    assert f"mean F_h {np.mean(fh[m]) / 1e3:.3g} kN" in labels
    assert ("F_h low-passed (10 mm)" in labels) == layer
    assert any(str(p.get_label()) == "layer (soft)" for p in axes[0].patches) == layer
    assert sum(p.get_height() for p in axes[1].patches) == pytest.approx(1.0)
    beta = float(axes[2].get_legend().get_texts()[0].get_text().split()[2])
    assert 1.7 < beta < 2.3
    assert axes[3].get_title() == "5 micro-cracks"
    plt.close("all")
