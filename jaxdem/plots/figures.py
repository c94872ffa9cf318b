"""Figures of the numerical laboratory tests: stress–strain curves and micro-crack maps
(MODEL.md §14.1 "micro-crack visualisation", §14.2), and an atomic figure writer.

matplotlib's Agg backend is selected when a figure is created and no backend has been chosen
yet (a backend set by the user, ``MPLBACKEND`` or a notebook is left alone).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle


def _new_axes() -> Axes:
    """A fresh figure and axes, choosing Agg first if no backend is set."""
    if matplotlib.get_backend(auto_select=False) is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, ax = plt.subplots()
    return ax


def stress_strain(ds_or_dict: Any, ax: Axes | None = None, label: str | None = None) -> Axes:
    """Axial stress [MPa] against axial strain [%] (solid) and against lateral strain [%]
    (dashed, drawn as −ε_lat on the negative side as in the thesis figures).

    ``ds_or_dict``: an xarray Dataset or a mapping with ``axial_strain``, ``lateral_strain``
    (positive = lateral expansion) and ``axial_stress`` [Pa]. Returns the Axes.
    """
    if not isinstance(ds_or_dict, Mapping) and not hasattr(ds_or_dict, "data_vars"):
        raise TypeError("ds_or_dict: expected an xarray Dataset or a mapping of arrays")
    ea = np.asarray(ds_or_dict["axial_strain"], dtype=float)
    el = np.asarray(ds_or_dict["lateral_strain"], dtype=float)
    sig = np.asarray(ds_or_dict["axial_stress"], dtype=float) / 1e6
    ax = _new_axes() if ax is None else ax
    (line,) = ax.plot(100.0 * ea, sig, "-", label=label)
    ax.plot(-100.0 * el, sig, "--", color=line.get_color(),
            label=None if label is None else f"{label} (lateral)")
    ax.set_xlabel("strain [%] (lateral < 0 < axial)")
    ax.set_ylabel("axial stress [MPa]")
    if label is not None:
        ax.legend()
    return ax


def crack_segments(positions: np.ndarray, normals: np.ndarray,
                   rbar: np.ndarray | float) -> np.ndarray:
    """Segments [c, 2, 2] of length 2·R̄, centred at the crack positions and perpendicular to
    the bond normal. 3D input ([c, 3]) is projected on the x–z plane: the segment is then the
    major axis of the projected crack disk, perpendicular to the projected normal (along x
    where the normal is along y)."""
    p = np.asarray(positions, dtype=float)
    n = np.asarray(normals, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3) or n.shape != p.shape:
        raise ValueError(f"positions, normals: need matching [c, 2] or [c, 3] arrays, got "
                         f"{p.shape}, {n.shape}")
    if p.shape[1] == 3:
        p, n = p[:, [0, 2]], n[:, [0, 2]]
    length = np.linalg.norm(n, axis=1)
    deg = length < 1e-12
    t = np.stack([-n[:, 1], n[:, 0]], axis=1) / np.where(deg, 1.0, length)[:, None]
    t[deg] = (1.0, 0.0)
    r = np.broadcast_to(np.asarray(rbar, dtype=float), (p.shape[0],))[:, None]
    return np.stack([p - r * t, p + r * t], axis=1)


def crack_map(positions: np.ndarray, normals: np.ndarray, rbar: np.ndarray | float,
              break_step: np.ndarray, ax: Axes | None = None, dim: int = 2,
              cmap: str = "jet",
              outline: tuple[float, float, float, float] | None = None) -> Axes:
    """Micro-crack map (MODEL.md §14.1): each broken bond a segment of length 2·R̄ centred at
    its position and perpendicular to its normal (see :func:`crack_segments`), coloured by the
    normalised time of breaking (break_step − min)/(max − min) in a LineCollection, with a
    colorbar. ``dim = 3`` (or [c, 3] input) projects on the x–z plane (cylinder axis z).
    ``outline = (xmin, xmax, ymin, ymax)`` [m] draws the specimen rectangle. Equal aspect,
    coordinates in m. Returns the Axes."""
    p = np.asarray(positions, dtype=float)
    if dim not in (2, 3) or (p.ndim == 2 and p.shape[1] != dim):
        raise ValueError(f"dim: {dim} does not match positions of shape {p.shape}")
    step = np.asarray(break_step, dtype=float).ravel()
    if step.size != p.shape[0]:
        raise ValueError(f"break_step: {step.size} values for {p.shape[0]} cracks")
    seg = crack_segments(p, normals, rbar)
    span = step.max() - step.min() if step.size else 0.0
    t = (step - step.min()) / span if span > 0 else np.zeros_like(step)
    ax = _new_axes() if ax is None else ax
    lc = LineCollection(seg, cmap=cmap, norm=Normalize(0.0, 1.0))
    lc.set_array(t)
    ax.add_collection(lc)
    if outline is not None:
        x0, x1, y0, y1 = outline
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color="k", lw=1.0))
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]" if dim == 2 else "z [m]")
    ax.figure.colorbar(lc, ax=ax, label="normalised time of breaking")
    return ax


def save_figure(fig: Figure, path: str | os.PathLike) -> None:
    """Write ``fig`` atomically: save to ``path + ".tmp.png"`` in the same directory (in the
    format of ``path``'s suffix, png if none), then ``os.replace`` onto ``path``."""
    path = os.fspath(path)
    tmp = path + ".tmp.png"
    fmt = os.path.splitext(path)[1].lstrip(".").lower() or "png"
    try:
        fig.savefig(tmp, format=fmt)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


SCENARIO_MARKERS = {"I": ("o", "tab:blue"), "II": ("s", "tab:red"),
                    "transition": ("^", "tab:purple"), "undetermined": ("x", "0.5")}


def bts_size_effect(ds, ax=None, normalise: bool = True):
    """BTS against D for each β of a map (Figures 3.14–3.17): the seed mean with its range,
    normalised by the value at the largest D (the asymptote's estimate) when ``normalise``."""
    import matplotlib.pyplot as plt

    ax = ax or plt.gca()
    d_mm = ds.diameter.values * 1e3
    for b in ds.beta.values:
        v = ds.bts_peak.sel(beta=b).values / 1e6  # [diameter, seed]
        mean = np.nanmean(v, axis=1)
        ref = mean[-1] if normalise else 1.0
        ax.errorbar(d_mm, mean / ref, yerr=[(mean - np.nanmin(v, 1)) / ref,
                                            (np.nanmax(v, 1) - mean) / ref],
                    marker="o", capsize=3, label=f"β = {b:g}")
    ax.set_xlabel("D [mm]")
    ax.set_ylabel("BTS / BTS(largest D)" if normalise else "BTS [MPa]")
    ax.legend()
    return ax


def failure_map(ds, ax=None):
    """The failure-mechanism map in the β–D plane (Figure 3.3): one marker per member."""
    import matplotlib.pyplot as plt

    ax = ax or plt.gca()
    betas = ds.beta.values
    ypos = np.arange(len(betas))
    seen = set()
    for i in range(len(betas)):
        for j, d in enumerate(ds.diameter.values):
            for k in range(ds.sizes["seed"]):
                scen = str(ds.scenario.values[i, j, k])
                m, c = SCENARIO_MARKERS.get(scen, ("x", "0.5"))
                ax.scatter(d * 1e3 * (1 + 0.03 * (k - 0.5 * (ds.sizes["seed"] - 1))),
                           ypos[i], marker=m, color=c,
                           label=None if scen in seen else f"Scenario {scen}")
                seen.add(scen)
    ax.set_yticks(ypos, [f"{b:g}" for b in betas])
    ax.set_xscale("log")
    ax.set_xlabel("D [mm]")
    ax.set_ylabel("β")
    ax.legend(loc="upper left", fontsize="small")
    return ax


def bts_over_uts(ds, uts: dict, ax=None):
    """BTS/UTS against β (Figure 3.43) at each D, peak (solid) and crack initiation (dashed);
    ``uts`` maps β to the simulated uniaxial tensile strength [Pa]."""
    import matplotlib.pyplot as plt

    ax = ax or plt.gca()
    betas = [b for b in ds.beta.values if b in uts]
    x = np.array([b if np.isfinite(b) else 1e3 for b in betas])
    for d in ds.diameter.values:
        sel = ds.sel(diameter=d)
        peak = [float(sel.bts_peak.sel(beta=b).mean()) / uts[b] for b in betas]
        ini = [float(sel.bts_initiation.sel(beta=b).mean()) / uts[b] for b in betas]
        line, = ax.plot(x, peak, marker="o", label=f"peak, D = {d * 1e3:g} mm")
        ax.plot(x, ini, marker="s", ls="--", color=line.get_color(),
                label=f"initiation, D = {d * 1e3:g} mm")
    ax.set_xscale("log")
    ax.set_xlabel("β (∞ drawn at 10³)")
    ax.set_ylabel("BTS / UTS")
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.legend(fontsize="small")
    return ax
