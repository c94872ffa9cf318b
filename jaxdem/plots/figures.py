"""Figures of the numerical laboratory tests: stress–strain curves and micro-crack maps
(MODEL.md §14.1 "micro-crack visualisation", §14.2), assemblies (particles and bonds), β-sweep
summaries, failure envelopes with their Hoek–Brown curve, and an atomic figure writer.

matplotlib's Agg backend is selected when a figure is created and no backend has been chosen
yet (a backend set by the user, ``MPLBACKEND`` or a notebook is left alone).
"""

from __future__ import annotations

import math
import os
import warnings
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
        ax.legend(loc="best", framealpha=0.8, fontsize="small")
    return ax


def volumetric_strain(axial_strain: np.ndarray, lateral_strain: np.ndarray,
                      dim: int) -> np.ndarray:
    """Volumetric strain, compaction positive: ε_v = ε_a + 2ε_l (3D) or ε_a + ε_l (2D) with
    ε_l = −``lateral_strain`` (the lateral strain in the compression-positive convention).

    Args:
        axial_strain: [record] axial strain, compression positive [1].
        lateral_strain: [record] lateral strain, expansion positive (as a result file
            holds it) [1].
        dim: 2 (disks: one lateral direction) or 3 (spheres: two).

    Returns:
        [record] ε_v [1]; negative once the specimen dilates past its initial volume.
    """
    if dim not in (2, 3):
        raise ValueError(f"dim: must be 2 or 3, got {dim!r}")
    ea = np.asarray(axial_strain, dtype=float)
    el = np.asarray(lateral_strain, dtype=float)
    if ea.shape != el.shape:
        raise ValueError(f"axial_strain {ea.shape} and lateral_strain {el.shape} differ")
    return ea - (dim - 1) * el


def volumetric_figure(ds: Any, ax: Axes | None = None, dim: int | None = None) -> Axes:
    """Axial stress [MPa] against axial, lateral and volumetric strain [%] as rock-mechanics
    papers draw them: ε_a (solid) and ε_v (:func:`volumetric_strain`, dash-dot) to the right,
    the lateral strain ε_l = −``lateral_strain`` (dashed) to the left, and the stress where
    ε_v is largest (the crack-damage threshold σ_cd, where dilatancy takes over) marked.

    Args:
        ds: an xarray Dataset or mapping with ``axial_strain``, ``lateral_strain`` [1]
            ([record], expansion positive) and ``axial_stress`` [Pa] (compression positive);
            a uniaxial or triaxial result.
        ax: the Axes to draw on (a new figure when None).
        dim: 2 or 3; default ``ds.attrs['dim']``, else the size of ``axis``, else 2.

    Returns:
        The Axes; its legend at loc="best" with a translucent frame.
    """
    attrs = getattr(ds, "attrs", {})
    if dim is None:
        sizes = getattr(ds, "sizes", {})
        dim = int(attrs.get("dim", sizes.get("axis", 2)))
    ea = np.asarray(ds["axial_strain"], dtype=float)
    el = np.asarray(ds["lateral_strain"], dtype=float)
    sig = np.asarray(ds["axial_stress"], dtype=float) / 1e6
    ev = volumetric_strain(ea, el, dim)
    ax = _new_axes() if ax is None else ax
    ax.plot(100.0 * ea, sig, "-", color="tab:blue", label="axial ε_a")
    ax.plot(-100.0 * el, sig, "--", color="tab:orange", label="lateral ε_l")
    form = "ε_a + 2ε_l" if dim == 3 else "ε_a + ε_l"
    ax.plot(100.0 * ev, sig, "-.", color="tab:green", label=f"volumetric ε_v = {form}")
    if ev.size and np.isfinite(ev).any():
        k = int(np.nanargmax(ev))
        ax.plot(100.0 * ev[k], sig[k], "o", color="tab:green", mfc="none",
                label=f"max ε_v at {sig[k]:.3g} MPa (σ_cd)")
    ax.axvline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("strain [%] (compression positive)")
    ax.set_ylabel("axial stress [MPa]")
    ax.legend(loc="best", framealpha=0.8, fontsize="small")
    return ax


def crack_segments(positions: np.ndarray, normals: np.ndarray,
                   rbar: np.ndarray | float,
                   plane: tuple[int, int] | None = None) -> np.ndarray:
    """Segments [c, 2, 2] of length 2·R̄, centred at the crack positions and perpendicular to
    the bond normal. 3D input ([c, 3]) is projected on the plane of the axes ``plane``
    (default ``(0, 2)``, the x–z plane; ``(0, 1)`` the x–y plane of a Brazilian slice along z):
    the segment is then the major axis of the projected crack disk, perpendicular to the
    projected normal (along x where the normal is along the dropped axis)."""
    p = np.asarray(positions, dtype=float)
    n = np.asarray(normals, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3) or n.shape != p.shape:
        raise ValueError(f"positions, normals: need matching [c, 2] or [c, 3] arrays, got "
                         f"{p.shape}, {n.shape}")
    if p.shape[1] == 3:
        ij = list((0, 2) if plane is None else plane)
        p, n = p[:, ij], n[:, ij]
    length = np.linalg.norm(n, axis=1)
    deg = length < 1e-12
    t = np.stack([-n[:, 1], n[:, 0]], axis=1) / np.where(deg, 1.0, length)[:, None]
    t[deg] = (1.0, 0.0)
    r = np.broadcast_to(np.asarray(rbar, dtype=float), (p.shape[0],))[:, None]
    return np.stack([p - r * t, p + r * t], axis=1)


_UNITS = {"m": 1.0, "mm": 1e3}
CRACK_STYLES = {1: ("tension", "-", 1.2), 2: ("shear", ":", 2.0)}
CRACK_COLOURS = {1: "tab:blue", 2: "tab:red"}


def crack_map(positions: np.ndarray, normals: np.ndarray, rbar: np.ndarray | float,
              break_step: np.ndarray, ax: Axes | None = None, dim: int = 2,
              cmap: str = "jet",
              outline: tuple[float, float, float, float] | None = None,
              plane: tuple[int, int] | None = None, units: str = "m",
              mode: np.ndarray | None = None,
              disk: tuple[float, float, float] | None = None,
              color_by: str = "time") -> Axes:
    """Micro-crack map (MODEL.md §14.1): each broken bond a segment of length 2·R̄ centred at
    its position and perpendicular to its normal (see :func:`crack_segments`), coloured by the
    normalised time of breaking (break_step − min)/(max − min) in a LineCollection, with a
    colorbar. ``dim = 3`` (or [c, 3] input) projects on the plane of the axes ``plane``
    (default x–z, the cylinder axis z; ``(0, 1)`` for a Brazilian slice along z).
    ``outline = (xmin, xmax, ymin, ymax)`` [m] draws the specimen rectangle, ``disk = (cx, cy,
    r)`` [m] the specimen circle. ``units``: 'm' or 'mm' for the axes. ``mode`` (1 tension,
    2 shear, per crack): tension cracks solid, shear cracks dotted, one LineCollection each,
    with a legend under the axes. ``color_by = 'mode'`` (needs ``mode``) colours them by mode
    instead (:data:`CRACK_COLOURS`: tension blue, shear red) with no colorbar. Equal aspect.
    Returns the Axes."""
    p = np.asarray(positions, dtype=float)
    if dim not in (2, 3) or (p.ndim == 2 and p.shape[1] != dim):
        raise ValueError(f"dim: {dim} does not match positions of shape {p.shape}")
    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {units!r}")
    if color_by not in ("time", "mode") or (color_by == "mode" and mode is None):
        raise ValueError(f"color_by: 'time', or 'mode' with a mode per crack; got "
                         f"{color_by!r}" + (" without mode" if color_by == "mode" else ""))
    k = _UNITS[units]
    step = np.asarray(break_step, dtype=float).ravel()
    if step.size != p.shape[0]:
        raise ValueError(f"break_step: {step.size} values for {p.shape[0]} cracks")
    seg = crack_segments(p, normals, rbar, plane) * k
    span = step.max() - step.min() if step.size else 0.0
    t = (step - step.min()) / span if span > 0 else np.zeros_like(step)
    ax = _new_axes() if ax is None else ax
    norm = Normalize(0.0, 1.0)
    if mode is None:
        lc = LineCollection(seg, cmap=cmap, norm=norm)
        lc.set_array(t)
        ax.add_collection(lc)
    else:
        from matplotlib.lines import Line2D

        m = np.asarray(mode).ravel()
        if m.size != p.shape[0]:
            raise ValueError(f"mode: {m.size} values for {p.shape[0]} cracks")
        lc, handles = None, []
        for code, (name, ls, lw) in CRACK_STYLES.items():
            sel = m == code
            if color_by == "mode":
                colour = CRACK_COLOURS[code]
                c = LineCollection(seg[sel], colors=colour, linestyles=ls, linewidths=lw,
                                   label=f"{name} ({int(sel.sum())})")
            else:
                colour = "k"
                c = LineCollection(seg[sel], cmap=cmap, norm=norm, linestyles=ls,
                                   linewidths=lw, label=f"{name} ({int(sel.sum())})")
                c.set_array(t[sel])
            ax.add_collection(c)
            lc = lc or c
            handles.append(Line2D([], [], color=colour, ls=ls, lw=lw,
                                  label=f"{name} cracks ({int(sel.sum())})"))
        # outside, under the x label: a crack map has data everywhere inside the specimen
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2,
                  fontsize="small", frameon=False)
    if outline is not None:
        x0, x1, y0, y1 = (k * v for v in outline)
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color="k", lw=1.0))
    if disk is not None:
        from matplotlib.patches import Circle

        cx, cy, r = (k * v for v in disk)
        ax.add_patch(Circle((cx, cy), r, fill=False, color="k", lw=1.0))
    ax.autoscale_view()
    ax.set_aspect("equal")
    names = "xyz"
    ij = (0, 1) if dim == 2 else ((0, 2) if plane is None else plane)
    ax.set_xlabel(f"{names[ij[0]]} [{units}]")
    ax.set_ylabel(f"{names[ij[1]]} [{units}]")
    if color_by == "time":
        ax.figure.colorbar(lc, ax=ax, label="normalised time of breaking")
    return ax


def specimen_outline(attrs: Mapping) -> tuple[str, tuple[float, ...]] | None:
    """The specimen's outline in its crack map's plane, from a result's attributes.

    Args:
        attrs: a result file's attributes: a Brazilian disk's ``diameter_m`` and
            ``centre_m``; a uniaxial or triaxial specimen's ``width_m`` (2D width, 3D
            diameter), ``height_m`` and ``centre_m`` (written since issue 17).

    Returns:
        ``('disk', (cx, cy, r))`` or ``('rectangle', (xmin, xmax, ymin, ymax))`` [m] (a 3D
        cylinder's x–z projection), or None when the attributes do not place the specimen.
    """
    if "centre_m" not in attrs:
        return None
    c = np.ravel(np.asarray(attrs["centre_m"], dtype=float))
    if attrs.get("test") == "brazilian":
        if "diameter_m" not in attrs:
            return None
        return "disk", (float(c[0]), float(c[1]), 0.5 * float(attrs["diameter_m"]))
    if "width_m" not in attrs or "height_m" not in attrs or c.size not in (2, 3):
        return None
    w, h = 0.5 * float(attrs["width_m"]), 0.5 * float(attrs["height_m"])
    return "rectangle", (c[0] - w, c[0] + w, c[-1] - h, c[-1] + h)


def result_crack_map(ds: Any, ax: Axes | None = None, color_by: str = "mode") -> Axes:
    """The crack map of one test's result file, for papers: in mm, tension and shear cracks
    told apart (``color_by='mode'``: colour, line style and a legend under the axes; 'time':
    coloured by the time of breaking) and the specimen's outline (:func:`specimen_outline`).
    A 3D Brazilian slice is drawn in its disk's x–y plane, a 3D cylinder in x–z.

    Args:
        ds: a result Dataset with the crack catalog (``crack_position`` [crack, axis] [m],
            ``crack_normal``, ``crack_rbar`` [m], ``crack_step``, optionally ``crack_mode``).
        ax: the Axes to draw on (a new figure when None).
        color_by: 'mode' (falls back to 'time' when the file has no ``crack_mode``) or
            'time'.

    Returns:
        The Axes, titled with the number of micro-cracks.
    """
    attrs = getattr(ds, "attrs", {})
    dim = int(attrs.get("dim", ds.sizes.get("axis", 2)))
    mode = ds["crack_mode"].values if "crack_mode" in ds.variables else None
    outline = specimen_outline(attrs)
    brazilian = attrs.get("test") == "brazilian"
    ax = _new_axes() if ax is None else ax
    crack_map(ds["crack_position"].values.reshape(-1, dim),
              ds["crack_normal"].values.reshape(-1, dim), ds["crack_rbar"].values,
              ds["crack_step"].values, ax=ax, dim=dim, plane=(0, 1) if brazilian else None,
              units="mm", mode=mode, color_by=color_by if mode is not None else "time",
              outline=outline[1] if outline and outline[0] == "rectangle" else None,
              disk=outline[1] if outline and outline[0] == "disk" else None)
    ax.set_title(f"{ds.sizes.get('crack', 0)} micro-cracks")
    return ax


NOTCHED_BEAM = "notched three-point bending"  # labtests.notched_beam.NotchedBeam.name


def ae_cloud(ds: Any, ax: Axes | None = None, color_by: str = "time") -> Axes:
    """The damaged-bond cloud of a notched beam's result (its AE catalog at the end) in the
    beam's x–y plane, in mm: one dot per event (a bond softened or broken), broken bonds
    ringed, coloured by the step it became a source (``color_by='time'``) or by its damage ξ
    at the end ('damage'); the notch drawn from the mouth to its tip (Appendix A, Figs. A.4,
    A.13, A.20(c)).

    Args:
        ds: a result Dataset with ``ae_position`` [event, axis] [m], ``ae_step``,
            ``ae_break_step``, ``ae_damage`` and the attributes ``crack_x_m``,
            ``crack_depth_m`` and ``mouth_y_m`` (the notch, drawn when all are there); a 3D
            beam is projected on x–y.
        ax: the Axes to draw on (a new figure when None).
        color_by: 'time' or 'damage'.

    Returns:
        The Axes, titled with the number of events.
    """
    if color_by not in ("time", "damage"):
        raise ValueError(f"color_by must be 'time' or 'damage', got {color_by!r}")
    ax = _new_axes() if ax is None else ax
    n = ds.sizes.get("event", 0)
    at = getattr(ds, "attrs", {})
    pos = np.asarray(ds["ae_position"].values, float).reshape(n, -1) if n else np.zeros((0, 2))
    if n:
        c = (np.asarray(ds["ae_step"].values, float) if color_by == "time"
             else np.asarray(ds["ae_damage"].values, float))
        sc = ax.scatter(pos[:, 0] * 1e3, pos[:, 1] * 1e3, c=c, s=10, cmap="viridis",
                        linewidths=0)
        broken = np.asarray(ds["ae_break_step"].values) >= 0
        ax.scatter(pos[broken, 0] * 1e3, pos[broken, 1] * 1e3, s=22, facecolors="none",
                   edgecolors="k", linewidths=0.6, label="broken")
        ax.figure.colorbar(sc, ax=ax, label="step of onset" if color_by == "time"
                           else "damage xi at the end")
        if broken.any():
            ax.legend(loc="upper right", fontsize="small", framealpha=0.8)
    if all(k in at for k in ("crack_x_m", "crack_depth_m", "mouth_y_m")):
        y0, x = float(at["mouth_y_m"]), float(at["crack_x_m"]) * 1e3
        ax.plot([x, x], [y0 * 1e3, (y0 + float(at["crack_depth_m"])) * 1e3], "r-", lw=2,
                label="notch")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{n} AE events")
    return ax


def ae_energy_histogram(ds: Any, ax: Axes | None = None, bins: int = 30) -> Axes:
    """The events' energies (Eq. 40) as a histogram of log10 E [J], the classes' bounds E₁
    and E₂ of Section A.4.2 marked."""
    from jaxdem.analysis.acoustic_emission import E1, E2

    ax = _new_axes() if ax is None else ax
    e = np.asarray(ds["ae_energy"].values, float) if ds.sizes.get("event", 0) else np.zeros(0)
    e = e[np.isfinite(e) & (e > 0)]
    if len(e):
        ax.hist(np.log10(e), bins=bins, color="0.5")
    for v, name in ((E1, "E1"), (E2, "E2")):
        ax.axvline(np.log10(v), color="r", ls="--", lw=1)
        ax.annotate(name, (np.log10(v), 1), xycoords=("data", "axes fraction"),
                    va="top", ha="left", fontsize="small")
    ax.set_xlabel("log10 E [J]")
    ax.set_ylabel("events")
    ax.set_title(f"{len(e)} events with E > 0")
    return ax


def notched_beam_figure(ds: Any, axes=None):
    """A notched beam's result: force against CMOD (the peak marked), the damaged-bond cloud
    coloured by onset (:func:`ae_cloud`) and the energy histogram
    (:func:`ae_energy_histogram`).

    Returns:
        The three Axes.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(17, 5))
    at = getattr(ds, "attrs", {})
    dim = int(at.get("dim", 2))
    scale, unit = (1e-3, "kN/m") if dim == 2 else (1.0, "N")
    cmod, load = ds["cmod"].values * 1e3, ds["load"].values * scale
    axes[0].plot(cmod, load, "k-", lw=1)
    k = int(at.get("peak_index", int(np.argmax(load)) if len(load) else 0))
    if len(load):
        axes[0].plot(cmod[k], load[k], "ro", label=f"peak {load[k]:.4g} {unit}")
        axes[0].legend(loc="best", fontsize="small")
    axes[0].set_xlabel("CMOD [mm]")
    axes[0].set_ylabel(f"load P [{unit}]")
    ae_cloud(ds, ax=axes[1])
    ae_energy_histogram(ds, ax=axes[2])
    return axes


def assembly_plane(position: np.ndarray) -> tuple[int, int]:
    """The plane an assembly is drawn in: x–y in 2D; in 3D x–z, or for a thin slice (its
    smallest extent under half the next one) the plane of its two largest extents."""
    p = np.asarray(position, dtype=float)
    if p.shape[1] == 2:
        return (0, 1)
    ext = np.ptp(p, axis=0) if len(p) else np.ones(3)
    order = np.argsort(ext)
    if ext[order[0]] < 0.5 * ext[order[1]]:
        return tuple(sorted(int(i) for i in order[1:]))
    return (0, 2)


def assembly_figure(ds: Any, ax: Axes | None = None,
                    plane: tuple[int, int] | None = None) -> Axes:
    """An assembly (``position`` [particle, axis], ``radius``, ``bonds`` [bond, end]; an
    xarray Dataset or a mapping): the particles as circles of their true radii
    (an EllipseCollection) and the bonds as a LineCollection between centres, in mm; 3D
    projected on ``plane`` (default :func:`assembly_plane`). Title: particle and bond counts
    and the porosity when the attributes hold it. Returns the Axes."""
    from matplotlib.collections import EllipseCollection

    pos = np.asarray(ds["position"], dtype=float)
    rad = np.asarray(ds["radius"], dtype=float).ravel()
    bonds = np.asarray(ds["bonds"], dtype=np.int64).reshape(-1, 2)
    if pos.ndim != 2 or pos.shape[1] not in (2, 3) or rad.size != pos.shape[0]:
        raise ValueError(f"position {pos.shape}, radius {rad.shape}: not an assembly")
    ij = list(assembly_plane(pos) if plane is None else plane)
    xy = pos[:, ij] * 1e3
    ax = _new_axes() if ax is None else ax
    d = 2e3 * rad
    circles = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=xy,
                                offset_transform=ax.transData, facecolors="0.85",
                                edgecolors="0.35", linewidths=0.4)
    ax.add_collection(circles)
    ax.add_collection(LineCollection(xy[bonds], colors="tab:red", linewidths=0.6))
    if len(xy):
        lo, hi = (xy - d[:, None] / 2).min(0), (xy + d[:, None] / 2).max(0)
        pad = 0.02 * float((hi - lo).max())
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{'xyz'[ij[0]]} [mm]")
    ax.set_ylabel(f"{'xyz'[ij[1]]} [mm]")
    attrs = getattr(ds, "attrs", {})
    title = f"{len(rad)} particles, {len(bonds)} bonds"
    if "porosity" in attrs:
        title += f", porosity {float(attrs['porosity']):.3f}"
    if pos.shape[1] == 3:
        title += f" (projection on {'xyz'[ij[0]]}–{'xyz'[ij[1]]})"
    ax.set_title(title)
    return ax


def _beta_positions(betas: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """x positions of β on a log axis (β = ∞ one decade right of the largest finite β) and
    their tick labels."""
    b = np.asarray(betas, dtype=float)
    fin = b[np.isfinite(b)]
    at_inf = 10.0 * fin.max() if fin.size else 1.0
    x = np.where(np.isfinite(b), b, at_inf)
    return x, ["∞" if np.isinf(v) else f"{v:g}" for v in b]


def _mean_range(ax: Axes, x: np.ndarray, v: np.ndarray, **kw):
    """Seed mean (over the last axis) with its min–max range as error bars."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN members
        mean = np.nanmean(v, axis=-1)
        lo, hi = np.nanmin(v, axis=-1), np.nanmax(v, axis=-1)
    return ax.errorbar(x, mean, yerr=[mean - lo, hi - mean], capsize=3, **kw)


def beta_sweep_figure(ds: Any, axes: tuple[Axes, Axes] | None = None) -> tuple[Axes, Axes]:
    """A β-sweep summary (``jaxdem beta-sweep``): UCS and UTS [MPa] against β (seed mean and
    range, log x axis, β = ∞ at the right end labelled '∞') and the strength ratio UCS/UTS
    against β (Fig. 2.13; drawn when the file holds ``strength_ratio``). Returns both Axes."""
    if axes is None:
        if matplotlib.get_backend(auto_select=False) is None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    ax1, ax2 = axes
    betas = np.asarray(ds["beta"].values, dtype=float)
    x, labels = _beta_positions(betas)
    modes = [str(m) for m in ds["mode"].values]
    for mode, name, mk in (("compression", "UCS", "o"), ("tension", "UTS", "s")):
        if mode in modes:
            v = np.asarray(ds["peak_stress"].sel(mode=mode).values, dtype=float) / 1e6
            _mean_range(ax1, x, v, marker=mk, label=f"{name} (seed mean and range)")
    ax1.set_ylabel("peak stress [MPa]")
    ax1.set_title("strength against β")
    ax1.legend(loc="best", fontsize="small")
    if "strength_ratio" in ds.variables:
        v = np.asarray(ds["strength_ratio"].transpose("beta", "seed").values, dtype=float)
        _mean_range(ax2, x, v, marker="o", color="tab:green", label="UCS/UTS")
        ax2.legend(loc="best", fontsize="small")
    else:
        ax2.text(0.5, 0.5, "no strength ratio (the sweep ran one mode)", ha="center",
                 va="center", transform=ax2.transAxes)
    ax2.set_ylabel("strength ratio UCS/UTS")
    ax2.set_title("strength ratio (Fig. 2.13)")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xticks(x, labels)
        ax.minorticks_off()
        ax.set_xlabel("β")
        if len(x):
            ax.set_xlim(x.min() / 2.0, x.max() * 2.0)
    return ax1, ax2


def envelope_figure(ds: Any, ax: Axes | None = None) -> Axes:
    """A failure envelope (``jaxdem envelope``): the tests' σ1 against σ3 [MPa] and the
    Hoek–Brown curve of Eq. 12 (:func:`jaxdem.analysis.hoek_brown.hoek_brown` with the file's
    ``hb_sigma_c_pa``, ``hb_m``, ``hb_s``) from σ3 = −σt (``sigma_t_pa``) to the largest σ3,
    σ3 = 0 among its points. Returns the Axes."""
    from jaxdem.analysis.hoek_brown import hoek_brown

    at = ds.attrs
    s3 = np.asarray(ds["sigma3"], dtype=float)
    s1 = np.asarray(ds["sigma1"], dtype=float)
    sc, m, s = float(at["hb_sigma_c_pa"]), float(at["hb_m"]), float(at["hb_s"])
    st = float(at.get("sigma_t_pa", 0.0))
    ax = _new_axes() if ax is None else ax
    grid = np.union1d(np.linspace(-abs(st), max(float(np.nanmax(s3)), 0.0), 300), [0.0])
    curve = hoek_brown(grid, sc, m, s)
    ax.plot(grid / 1e6, np.asarray(curve) / 1e6, "-", color="k",
            label=f"Hoek–Brown (Eq. 12): m = {m:.3g}, s = {s:.3g}, σc = {sc / 1e6:.3g} MPa")
    modes = (np.asarray(ds["mode"].values).astype(str) if "mode" in ds.variables
             else np.full(s3.shape, "test"))
    for mode, mk, c in (("compression", "o", "tab:blue"), ("tension", "s", "tab:red"),
                        ("test", "o", "tab:blue")):
        sel = modes == mode
        if sel.any():
            ax.plot(s3[sel] / 1e6, s1[sel] / 1e6, mk, color=c, ls="none",
                    label=f"{mode} tests" if mode != "test" else "tests")
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.axvline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("σ3 [MPa]")
    ax.set_ylabel("σ1 [MPa]")
    ax.set_title(f"failure envelope, β = {at.get('beta', '?')}")
    ax.legend(loc="best", fontsize="small")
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


def _legend_outside(ax: Axes, **kw):
    """The legend right of the axes (upper left corner at the axes' top right): it never
    covers data."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     fontsize="small", **kw)


def bazant_size_effect(diameter: np.ndarray | float, bft: float, d0: float) -> np.ndarray:
    """Bažant's size-effect law σ_N = B f_t / sqrt(1 + D/D_0)
    (:func:`jaxdem.analysis.size_effect.bazant`).

    Args:
        diameter: D [m], any shape.
        bft: B f_t, the strength of a vanishing specimen [Pa].
        d0: D_0, the transitional size [m] (inf: no size effect).

    Returns:
        σ_N [Pa], the shape of ``diameter``.
    """
    from jaxdem.analysis.size_effect import bazant

    return bazant(diameter, bft, d0)


def fit_bazant(diameter: np.ndarray, strength: np.ndarray) -> tuple[float, float]:
    """Least-squares fit of :func:`bazant_size_effect` (scipy.optimize.curve_fit, started
    from the straight line 1/σ_N² = 1/(B f_t)² + D/((B f_t)² D_0)).

    Args:
        diameter: D [m], one per strength (any shape, flattened).
        strength: σ_N [Pa], the shape of ``diameter``; NaN entries (members not run) are
            left out.

    Returns:
        (B f_t [Pa], D_0 [m]); D_0 = inf and B f_t the mean strength when σ_N does not fall
        with D (nothing for the law to fit).

    Raises:
        ValueError: fewer than two distinct diameters with a finite, positive strength, or a
            strength falling as fast as D^-1/2 or faster (B f_t → ∞, D_0 → 0).
    """
    from scipy.optimize import curve_fit

    d = np.asarray(diameter, dtype=float).ravel()
    s = np.asarray(strength, dtype=float).ravel()
    if d.shape != s.shape:
        raise ValueError(f"diameter {d.shape} and strength {s.shape} differ")
    ok = np.isfinite(d) & np.isfinite(s) & (s > 0) & (d > 0)
    d, s = d[ok], s[ok]
    if np.unique(d).size < 2:
        raise ValueError(f"fit_bazant: needs finite strengths at two diameters or more, got "
                         f"{np.unique(d).size}")
    c0, c1 = np.linalg.lstsq(np.stack([np.ones_like(d), d], 1), s**-2.0, rcond=None)[0]
    if c1 * float(np.max(d)) <= 1e-9 * abs(c0):  # flat (to rounding) or rising
        return float(np.mean(s)), math.inf
    start = c0 > 0.0
    if not start:  # falls as fast as D^-1/2 or faster: start near the LEFM limit
        c0 = 1e-3 * float(np.min(s**-2.0))
    ds_, ss = float(np.max(d)), float(np.max(s))  # scaled to order one for the optimiser

    def law(x, bft, d0):
        return bft / np.sqrt(1.0 + x / d0)

    p0 = (1.0 / math.sqrt(c0) / ss, c0 / c1 / ds_)
    try:
        p, _ = curve_fit(law, d / ds_, s / ss, p0=p0, bounds=(0.0, np.inf), method="trf",
                         xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2_000)
    except RuntimeError:  # the optimiser ran out of evaluations
        if not start:
            raise ValueError("fit_bazant: the strength falls as fast as D^-1/2 or faster: "
                             "the law has no finite B f_t, D_0 for it") from None
        p = p0  # the straight line's values
    return float(p[0] * ss), float(p[1] * ds_)


def mean_particle_diameter(ds: Any) -> float | None:
    """The mean particle diameter d̄ [m] a file records: a map's ``mean_particle_diameter``
    (over β, D, seed: their finite mean), else a ``mean_particle_diameter_m`` attribute; None
    where neither is there (a map written before it was recorded: give it to
    :func:`bts_size_effect` as ``d_mean`` or to ``jaxdem plot --mean-diameter-mm``)."""
    if "mean_particle_diameter" in getattr(ds, "data_vars", {}):
        v = np.asarray(ds["mean_particle_diameter"].values, float)
        if np.isfinite(v).any():
            return float(np.nanmean(v))
    v = getattr(ds, "attrs", {}).get("mean_particle_diameter_m")
    return None if v is None else float(v)


def bts_size_effect(ds, ax=None, normalise: bool = True, log: bool = False,
                    fit: bool = False, d_mean: float | np.ndarray | None = None,
                    quantity: str = "bts_peak"):
    """BTS against size for each β of a map (Figures 3.14–3.17): the seed mean with its
    range, optionally on log–log axes against D/d̄ with Bažant's size-effect law fitted.

    Args:
        ds: a map Dataset (``jaxdem sweep``): ``quantity`` [Pa] over ``beta`` × ``diameter``
            × ``seed``, coordinate ``diameter`` [m].
        ax: the Axes (default: the current one).
        normalise: divide by the seed mean at the largest D run (the asymptote's estimate).
        log: log–log axes.
        fit: fit :func:`bazant_size_effect` per β to every member's value
            (:func:`fit_bazant`) and draw it as a line of the β's colour; β with fewer than
            two diameters run are skipped.
        d_mean: the mean particle diameter d̄ [m] (a scalar or one per ``diameter``); x is
            then D/d̄. Default :func:`mean_particle_diameter` of ``ds``; None there: x is
            D [mm].
        quantity: ``'bts_peak'`` or ``'bts_initiation'``.

    Returns:
        The Axes; with ``fit``, ``(Axes, fits)``, ``fits[β] = {'bft_pa': B f_t [Pa],
        'd0_m': D_0 [m], 'd0_over_dmean': D_0/d̄ (NaN without one scalar d̄)}``. The legend
        sits right of the axes.
    """
    import matplotlib.pyplot as plt

    if quantity not in ("bts_peak", "bts_initiation"):
        raise ValueError(f"quantity: 'bts_peak' or 'bts_initiation', got {quantity!r}")
    ax = ax or plt.gca()
    diam = np.asarray(ds.diameter.values, dtype=float)
    dm = mean_particle_diameter(ds) if d_mean is None else d_mean
    if dm is not None:
        dm = np.broadcast_to(np.asarray(dm, dtype=float), diam.shape)
        x = diam / dm
        single = float(dm[0]) if np.allclose(dm, dm[0]) else None
        xlabel = "D / d̄" + (f" (d̄ = {1e3 * single:.3g} mm)" if single else "")
    else:
        x, single, xlabel = diam * 1e3, None, "D [mm]"
    fits = {}
    for b in ds.beta.values:
        v = np.asarray(ds[quantity].sel(beta=b).transpose("diameter", "seed").values,
                       dtype=float)  # [diameter, seed] [Pa]
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows: not run
            mean = np.nanmean(v, axis=1)
        run = np.flatnonzero(np.isfinite(mean))
        ref = mean[run[-1]] if normalise and run.size else 1.0
        eb = _mean_range(ax, x, v / ref / (1.0 if normalise else 1e6), marker="o",
                         ls="none" if fit else "-", label=f"β = {b:g}")
        if not fit:
            continue
        try:
            bft, d0 = fit_bazant(np.broadcast_to(diam[:, None], v.shape), v)
        except ValueError:
            continue
        fits[float(b)] = {"bft_pa": bft, "d0_m": d0,
                          "d0_over_dmean": d0 / single if single else math.nan}
        grid = np.geomspace(diam[run].min(), diam[run].max(), 200)
        gx = grid / single if single else (np.interp(grid, diam, x) if dm is not None
                                           else grid * 1e3)
        d0_text = "∞" if math.isinf(d0) else (f"{d0 / single:.3g} d̄" if single
                                              else f"{d0 * 1e3:.3g} mm")
        ax.plot(gx, bazant_size_effect(grid, bft, d0) / ref / (1.0 if normalise else 1e6),
                "-", color=eb.lines[0].get_color(),
                label=f"Bažant: Bf_t = {bft / 1e6:.3g} MPa, D_0 = {d0_text}")
    ax.set_xlabel(xlabel)
    name = "BTS" if quantity == "bts_peak" else "BTS at initiation"
    ax.set_ylabel(f"{name} / {name}(largest D)" if normalise else f"{name} [MPa]")
    if log:
        from matplotlib.ticker import FuncFormatter

        plain = FuncFormatter(lambda v, _: f"{v:g}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):  # 20, 30, 50 rather than 2×10¹, 3×10¹, 5×10¹
            axis.set_major_formatter(plain)
            axis.set_minor_formatter(plain)
    _legend_outside(ax)
    return (ax, fits) if fit else ax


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
    _legend_outside(ax)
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
    _legend_outside(ax)
    return ax


SCRATCH = "scratch"  # labtests.scratch.Scratch.name


def scratch_figure(ds: Any, axes=None, bins: int = 50):
    """A scratch test's result as Chapter V draws it: the cutter forces F_h and F_v [kN]
    against the cutting distance s [mm] (Figs. 5.2–5.3; the averaging window of §5.3 shaded,
    its mean F_h dashed; a middle layer's extent shaded and F_h low-passed as the valley
    analysis reads it, §5.7.2), the histogram of F_h/F̄_h over the window (50 bins, counts
    over the samples, Fig. 5.4), the power spectrum of F_h over the window with its fitted
    exponent up to k = 1/d̄ (Eq. 39, §5.7) and the crack map along the cut (x–z, mm).

    Args:
        ds: a scratch result Dataset (``distance``, ``force_h``, ``force_v`` over ``record``;
            the window ``window_5_3_m``; optionally the crack catalog, ``mean_diameter_m``
            and the ``layer_*``/``valley_*`` attributes of a layered cut).
        axes: four Axes (new ones when None).
        bins: the histogram's bins.

    Returns:
        The four Axes.
    """
    import matplotlib.pyplot as plt

    from jaxdem.analysis import cutting, force_signal

    if axes is None:
        _, axes = plt.subplots(2, 2, figsize=(13, 9.5))
        axes = np.ravel(axes)
    at = getattr(ds, "attrs", {})
    s = np.asarray(ds["distance"].values, float)
    fh = np.asarray(ds["force_h"].values, float)
    fv = np.asarray(ds["force_v"].values, float)
    lo, hi = (float(v) for v in np.ravel(at.get("window_5_3_m", (0.010, 0.070))))
    m = (s >= lo) & (s <= hi)
    ax = axes[0]
    ax.plot(s * 1e3, fh / 1e3, "k-", lw=0.6, label="F_h")
    ax.plot(s * 1e3, fv / 1e3, "-", color="tab:blue", lw=0.6, alpha=0.8, label="F_v")
    ax.axvspan(lo * 1e3, hi * 1e3, color="0.85", zorder=0, label="window")
    if m.any():
        mean = cutting.window_mean(s, fh, (lo, hi))
        ax.axhline(mean / 1e3, color="tab:red", ls="--", lw=1,
                   label=f"mean F_h {mean / 1e3:.3g} kN")
    if "layer_lo_m" in at:
        ax.axvspan(float(at["layer_lo_m"]) * 1e3, float(at["layer_hi_m"]) * 1e3,
                   color="tab:orange", alpha=0.2, zorder=0,
                   label=f"layer ({at.get('layer_material', '')})")
        try:
            cut = float(at.get("valley_cutoff_m", at.get("depth_m")))
            smooth = force_signal.low_pass(s[m], fh[m], cut)
            ax.plot(s[m] * 1e3, smooth / 1e3, "-", color="tab:orange", lw=1.5,
                    label=f"F_h low-passed ({cut * 1e3:g} mm)")
        except ValueError:  # too few records in the window for the filter
            pass
    ax.set_xlabel("cutting distance s [mm]")
    ax.set_ylabel("cutter force [kN]")
    ax.legend(loc="best", fontsize="small", framealpha=0.8)
    ax = axes[1]
    if m.sum() >= 2 and np.mean(fh[m]) > 0:
        centre, frac = force_signal.histogram(fh[m], bins)
        ax.bar(centre, frac, width=np.diff(centre).mean() if centre.size > 1 else 0.1,
               color="0.4")
    ax.set_xlabel("F_h / mean F_h over the window")
    ax.set_ylabel("fraction of the samples")
    ax.set_title(f"{int(m.sum())} records in {lo * 1e3:g}-{hi * 1e3:g} mm")
    ax = axes[2]
    try:
        k, p = force_signal.power_spectrum(s[m], fh[m])
        ax.loglog(k, p, "-", color="0.4", lw=0.7)
        kmax = 1.0 / float(at["mean_diameter_m"]) if "mean_diameter_m" in at else None
        fit = force_signal.spectral_exponent(s[m], fh[m], k_max=kmax)
        sel = (k <= kmax) if kmax is not None else np.ones(k.shape, bool)
        ax.loglog(k[sel], 10 ** fit["log10_amplitude"] * k[sel] ** -fit["beta_s"], "r--",
                  label=f"beta_s = {fit['beta_s']:.2f} (H = {fit['hurst']:.2f})")
        ax.legend(loc="best", fontsize="small")
    except (ValueError, KeyError):  # too short a window, or fewer than 3 bins
        ax.set_title("no spectrum (too few records)")
    ax.set_xlabel("wavenumber k = f/V_x [1/m]")
    ax.set_ylabel("P(k) [N² m]")
    if ds.sizes.get("crack", 0):
        result_crack_map(ds, ax=axes[3])
    else:
        axes[3].set_title("0 micro-cracks")
    return axes
