"""Brazilian disks: the bonded disk of Chapter III (genesis inside a circular wall, or a dense
random packing carved or packed inside its rim), its geometry, the cache of disks a sweep
makes, and the padding that lets disks of different packings run as one batch."""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from jaxdem.common.validation import check_range
from jaxdem.specimens.assembly import Assembly, load, save
from jaxdem.specimens.assembly import porosity as measured_porosity
from jaxdem.specimens.genesis import install_bonds, make_assembly, pack_box
from jaxdem.specimens.shipped import shipped_dir

PACKINGS = ("genesis", "pack", "round")


def disk_specimen(diameter: float, dim: int = 2, seed: int = 0, thickness: float = 0.01,
                  rmin: float = 0.8e-3, rmax: float = 1.66e-3, packing: str = "genesis",
                  **genesis) -> Assembly:
    """A bonded Brazilian disk of diameter D (3D: a slice of thickness t along z), Chapter III
    (MODEL.md §14.1, §14.5).

    ``packing`` 'genesis' (default) is PFC's procedure
    (:func:`jaxdem.specimens.genesis.make_assembly`) inside a circular wall (3D: a cylinder
    of height t), so the rim is smooth (a disk carved from a box has a rim as rough as a
    particle, and rocks on flat walls), with the material every other specimen has. 'pack'
    carves the disk from a dense random packing of a square
    (:func:`jaxdem.specimens.genesis.pack_box`, geometric overlap relaxation, porosity 0.18 in
    2D), bonds every contact and every gap up to 0.05 R̄, and drops particles with fewer
    than two bonds until none is left; 'round' makes the same packing inside the disk's
    circular rim. Both are fast and serve the engine's benchmarks, but they are not the
    genesis' material: their bonds bridge open gaps, and their gaps depend on D
    (docs/design_notes.md).

    Args:
        diameter: D [m], from 8 r_max to 10 m.
        dim: 2 or 3.
        seed: the packing seed.
        thickness: t [m] of the 3D slice, from 4 r_max to D (2D: 1 m).
        rmin, rmax: the radius range [m] (default the thesis' 0.8–1.66 mm, MODEL.md §14.1).
        packing: 'genesis', 'pack' or 'round'.
        **genesis: further keywords of :func:`jaxdem.specimens.genesis.make_assembly`.

    Returns:
        The disk :class:`~jaxdem.specimens.assembly.Assembly`; ``info`` holds ``diameter_m``,
        ``thickness_m`` and the porosity of the square inscribed in the disk.
    """
    check_range("diameter [m]", diameter, 8.0 * rmax, 10.0, low_open=True)
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim!r}")
    if packing not in PACKINGS:
        raise ValueError(f"packing must be one of {PACKINGS}, got {packing!r}")
    if packing in ("pack", "round"):
        return _packed_disk(diameter, dim, seed, thickness, rmin, rmax, packing)
    if dim == 3:
        check_range("thickness [m]", thickness, 4.0 * rmax, diameter)
    size = (diameter, diameter) if dim == 2 else (diameter, diameter, thickness)
    disk = make_assembly(size, rmin=rmin, rmax=rmax, seed=seed, container="disk", **genesis)
    disk.info.update(diameter_m=diameter, thickness_m=1.0 if dim == 2 else thickness,
                     packing="genesis")
    return disk


def _packed_disk(diameter: float, dim: int, seed: int, thickness: float, rmin: float,
                 rmax: float, packing: str = "pack") -> Assembly:
    round_rim = packing == "round"
    side = diameter if round_rim else diameter + 4.0 * rmax
    size = (side, side) if dim == 2 else (side, side, thickness)
    x, r = pack_box(size, rmin=rmin, rmax=rmax, seed=seed,
                    container="disk" if round_rim else "box")
    centre = np.full(2, 0.5 * side)
    keep = np.linalg.norm(x[:, :2] - centre, axis=1) + r <= 0.5 * diameter * (1 + 1e-9)
    x, r = x[keep], r[keep]
    dropped = 0
    while True:
        bonds = install_bonds(x, r)
        deg = np.bincount(bonds.ravel(), minlength=len(r))
        if np.all(deg >= 2):
            break
        dropped += int(np.sum(deg < 2))
        x, r = x[deg >= 2], r[deg >= 2]
    how = "packed inside a circular rim" if round_rim else "disk carved"
    a = Assembly(x, r, bonds, 2630.0, dict(
        procedure=f"pack_box (dense random packing, overlaps relaxed), {how}, bonds at "
                  "every contact, particles with fewer than 2 bonds dropped",
        seed=seed, rmin_m=rmin, rmax_m=rmax, dropped_particles=dropped,
        diameter_m=diameter, thickness_m=1.0 if dim == 2 else thickness, packing=packing))
    a.info["porosity"] = measured_porosity(a, region="disk")
    a.info["coordination"] = a.coordination()
    return a


def specimen_file(directory: str | os.PathLike, dim: int, diameter: float, seed: int,
                  packing: str = "genesis") -> str:
    """Where the sweep keeps the disk of (dim, D, seed, packing)."""
    tail = "" if packing == "genesis" else f"_{packing}"
    return os.path.join(os.fspath(directory),
                        f"disk{dim}d_D{round(diameter * 1e3, 3):g}mm_seed{seed}{tail}.nc")


def found_disk(directory: str | os.PathLike, dim: int, diameter: float, seed: int,
               packing: str = "genesis") -> str | None:
    """The file of the disk of (dim, D [m], seed, packing) in ``directory``, else the shipped
    one; None when neither exists (:func:`cached_disk` would make it)."""
    for folder in (directory, shipped_dir() / "disks"):
        path = specimen_file(folder, dim, diameter, seed, packing)
        if os.path.exists(path):
            return path
    return None


def cached_disk(directory: str | os.PathLike, dim: int, diameter: float, seed: int,
                packing: str = "genesis", **kw) -> Assembly:
    """The disk of :func:`disk_specimen` from ``directory``, else the shipped one
    (:mod:`jaxdem.specimens.shipped`), else made and saved atomically in ``directory``.

    Args:
        directory: the folder of made disks (created when a disk is made).
        dim: 2 or 3.
        diameter: D [m].
        seed: packing seed.
        packing: 'genesis', 'pack' or 'round' (:func:`disk_specimen`).
        **kw: further keywords of :func:`disk_specimen`.

    Returns:
        The disk assembly.
    """
    found = found_disk(directory, dim, diameter, seed, packing)
    if found is not None:
        return load(found)
    os.makedirs(os.fspath(directory), exist_ok=True)
    a = disk_specimen(diameter, dim=dim, seed=seed, packing=packing, **kw)
    save(a, specimen_file(directory, dim, diameter, seed, packing))
    return a

@dataclasses.dataclass(frozen=True)
class DiskGeometry:
    """``centre`` [d] of the disk, ``diameter`` D [m], ``thickness`` t [m] (1 in 2D), the
    walls' initial positions along y (``lo``, ``hi``) and along z in 3D (``zlo``, ``zhi``)."""

    dim: int
    centre: np.ndarray
    diameter: float
    thickness: float
    lo: float
    hi: float
    zlo: float = 0.0
    zhi: float = 0.0


def disk_geometry(a: Assembly) -> DiskGeometry:
    """Geometry of a disk specimen read from its particles."""
    lo, hi = a.bounds()
    c = 0.5 * (lo + hi)
    rho = np.linalg.norm(a.position[:, :2] - c[:2], axis=1) + a.radius
    d = 2.0 * float(rho.max())
    if a.dim == 2:
        return DiskGeometry(2, c, d, 1.0, float(lo[1]), float(hi[1]))
    return DiskGeometry(3, c, d, float(hi[2] - lo[2]), float(lo[1]), float(hi[1]),
                        float(lo[2]), float(hi[2]))

def pad(a: Assembly, n_particles: int, n_bonds: int) -> tuple[Assembly, int, int]:
    """``a`` padded to ``n_particles`` particles and ``n_bonds`` bonds, so that disks of
    different packings batch together: ghost particles (mean radius, held fixed by
    :func:`build`) on a grid beside the disk, 3 r_max apart (beyond the neighbor cutoff) and
    within ±0.3 D of the centre along y (out of the walls' reach), joined by unstretched ghost
    bonds that never load. Returns (padded assembly, ghost particles, ghost bonds); at least
    two ghosts are added whenever bonds need padding."""
    ghosts = n_particles - a.n_particles
    extra_bonds = n_bonds - a.n_bonds
    if ghosts < 0 or extra_bonds < 0:
        raise ValueError(f"cannot pad {a.n_particles} particles / {a.n_bonds} bonds down to "
                         f"{n_particles} / {n_bonds}")
    if extra_bonds and ghosts < 2:
        raise ValueError("padding bonds needs at least two ghost particles")
    if ghosts == 0:
        return a, 0, 0
    g = disk_geometry(a)
    rmax = float(a.radius.max())
    space = 3.0 * rmax
    rows = max(1, int(0.6 * g.diameter // space))
    k = np.arange(ghosts)
    x = np.zeros((ghosts, a.dim))
    x[:, 0] = g.centre[0] + 0.5 * g.diameter + 4.0 * rmax + space * (k // rows)
    x[:, 1] = g.centre[1] - 0.3 * g.diameter + space * (k % rows)
    if a.dim == 3:
        x[:, 2] = g.centre[2]
    first = a.n_particles
    pairs = np.array([(first + b % ghosts, first + (b + 1) % ghosts)
                      for b in range(extra_bonds)], np.int64).reshape(-1, 2)
    pairs = np.sort(pairs, axis=1)
    padded = Assembly(np.vstack([a.position, x]),
                      np.append(a.radius, np.full(ghosts, float(a.radius.mean()))),
                      np.vstack([a.bonds, pairs]), a.density, dict(a.info))
    return padded, ghosts, extra_bonds
