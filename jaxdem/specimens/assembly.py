"""A bonded assembly (positions, radii, bond pairs) as the genesis makes it, specimens carved
out of it (rectangles and prisms, disks and cylinders, beams; at random locations of a large
parent, as the thesis' Section 3.7.3 crops its specimens), and its netCDF file.

An assembly is host data (numpy): it is what a laboratory test starts from. Files are
xarray Datasets written through netCDF4, atomically (a temporary file renamed into place).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from jaxdem.common.netcdf import write_netcdf
from jaxdem.common.provenance import provenance
from jaxdem.common.validation import check_range


@dataclasses.dataclass(frozen=True)
class Assembly:
    """``position`` [n, d] [m], ``radius`` [n] [m], ``bonds`` [m, 2] (i < j) bonded pairs,
    ``density`` [kg/m³], ``info`` how it was made (seed, porosity, isotropic stress, …)."""

    position: np.ndarray
    radius: np.ndarray
    bonds: np.ndarray
    density: float = 2630.0
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def dim(self) -> int:
        return int(self.position.shape[1])

    @property
    def n_particles(self) -> int:
        return int(self.position.shape[0])

    @property
    def n_bonds(self) -> int:
        return int(self.bonds.shape[0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the particles' bounding box (surfaces included)."""
        r = self.radius[:, None]
        return (self.position - r).min(0), (self.position + r).max(0)

    def coordination(self) -> float:
        """Mean number of bonds per particle."""
        return 2.0 * self.n_bonds / max(self.n_particles, 1)

    def subset(self, keep: np.ndarray, **info) -> Assembly:
        """The particles where ``keep`` is true, with the bonds among them (re-indexed)."""
        keep = np.asarray(keep, bool)
        new = np.full(self.n_particles, -1, np.int64)
        new[keep] = np.arange(int(keep.sum()))
        b = self.bonds
        inside = keep[b[:, 0]] & keep[b[:, 1]] if len(b) else np.zeros(0, bool)
        return Assembly(self.position[keep], self.radius[keep], new[b[inside]].reshape(-1, 2),
                        self.density, {**self.info, **info})


def interior(a: Assembly, margin: float | None = None, region: str = "box"
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The particles whose centres lie in the assembly's interior, and that region.

    Args:
        a: the assembly.
        margin: [m] kept out of the region on every side (default two mean diameters: the
            wall-side layers stay out of the measure).
        region: 'box', the bounding box shrunk by ``margin``; 'disk' (a disk, a 3D slice or
            a cylinder, axis z), the square inscribed in the disk shrunk by ``margin``, over
            the whole height in 3D when it is less than four margins (a 10 mm slice is only
            a few particles thick), else shrunk by ``margin`` at both ends. The square,
            because the bounding box of a disk takes in the empty corners outside its rim
            (docs/design_notes.md).

    Returns:
        ``(inside, lo, hi)``: the mask [n] and the region's corners [d] [m].
    """
    lo, hi = a.bounds()
    m = 4.0 * float(a.radius.mean()) if margin is None else margin
    if region == "box":
        lo, hi = lo + m, hi - m
    elif region == "disk":
        centre = 0.5 * (lo[:2] + hi[:2])
        rim = float(np.max(np.linalg.norm(a.position[:, :2] - centre, axis=1) + a.radius))
        half = rim / np.sqrt(2.0) - m
        if half <= 0.0:
            raise ValueError(f"margin [m] must leave an interior: at most "
                             f"{rim / np.sqrt(2.0):.4g}, got {m:.4g}")
        lo, hi = lo.copy(), hi.copy()
        lo[:2], hi[:2] = centre - half, centre + half
        if a.dim == 3 and hi[2] - lo[2] > 4.0 * m:
            lo[2], hi[2] = lo[2] + m, hi[2] - m
    else:
        raise ValueError(f"region must be 'box' or 'disk', got {region!r}")
    if np.any(hi <= lo):
        raise ValueError(f"margin [m] must leave an interior: {m:.4g} is too large for this "
                         "assembly")
    return np.all((a.position >= lo) & (a.position <= hi), axis=1), lo, hi


def porosity(a: Assembly, margin: float | None = None, region: str = "box") -> float:
    """Porosity of the assembly's interior (:func:`interior`): 1 − (volume of the particles
    whose centres lie in the region) / (the region's volume).

    Args:
        a: the assembly.
        margin: [m] kept out of the region on every side (default two mean diameters).
        region: 'box' or 'disk' (:func:`interior`).

    Returns:
        The porosity [-] (3D: volumes; 2D: areas). Centres are counted, so a region edge that
        cuts a lattice's rows moves the figure by about a particle diameter over the region's
        side.
    """
    inside, lo, hi = interior(a, margin, region)
    r = a.radius[inside]
    vol = np.pi * r**2 if a.dim == 2 else 4.0 / 3.0 * np.pi * r**3
    return float(1.0 - vol.sum() / np.prod(hi - lo))


def _checked_size(name: str, size, dim: int) -> np.ndarray:
    s = np.asarray(size, float).reshape(-1)
    if s.shape != (dim,):
        raise ValueError(f"{name} must have {dim} components, got {s.shape[0]}")
    for k, v in enumerate(s):
        check_range(f"{name}[{k}] [m]", float(v), 0.0, np.inf, low_open=True)
    return s


def carve_box(a: Assembly, lo, hi, **info) -> Assembly:
    """Rectangle (2D) or prism (3D), also a beam: particles whose centres lie in [lo, hi]."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    _checked_size("box size", hi - lo, a.dim)
    keep = np.all((a.position >= lo) & (a.position <= hi), axis=1)
    return a.subset(keep, shape="box", lo=lo.tolist(), hi=hi.tolist(), **info)


def carve_cylinder(a: Assembly, centre, radius: float, height: float | None = None,
                   **info) -> Assembly:
    """Disk (2D: centre, radius) or cylinder with its axis along z (3D: ``centre`` is the
    middle of the axis, ``height`` its length): particles whose centres lie inside."""
    c = np.asarray(centre, float)
    if c.shape != (a.dim,):
        raise ValueError(f"centre must have {a.dim} components")
    check_range("radius [m]", radius, 0.0, np.inf, low_open=True)
    d = a.position - c
    keep = np.sum(d[:, :2] ** 2, 1) <= radius**2
    if a.dim == 3:
        if height is None:
            raise ValueError("height [m] is needed for a 3D cylinder")
        check_range("height [m]", height, 0.0, np.inf, low_open=True)
        keep &= np.abs(d[:, 2]) <= 0.5 * height
    return a.subset(keep, shape="cylinder", centre=c.tolist(), radius_m=radius,
                    height_m=height, **info)


def random_crop(a: Assembly, size, seed: int, shape: str = "box") -> Assembly:
    """A specimen cropped at a random location of a large parent (Section 3.7.3): a box of
    ``size`` or (``shape='cylinder'``) a disk/cylinder of diameter ``size[0]`` (and height
    ``size[-1]`` in 3D) placed uniformly where it fits inside the parent's bounds."""
    lo, hi = a.bounds()
    s = _checked_size("size", size, a.dim)
    room = hi - lo - s
    if np.any(room < 0):
        raise ValueError(f"size {s.tolist()} m does not fit in the parent {(hi - lo).tolist()} m")
    corner = lo + np.random.default_rng(seed).uniform(0.0, 1.0, a.dim) * room
    if shape == "box":
        return carve_box(a, corner, corner + s, crop_seed=seed)
    if shape == "cylinder":
        return carve_cylinder(a, corner + 0.5 * s, 0.5 * s[0], s[-1] if a.dim == 3 else None,
                              crop_seed=seed)
    raise ValueError(f"shape must be 'box' or 'cylinder', got {shape!r}")


def translate_to_origin(a: Assembly) -> Assembly:
    """The same assembly moved so that its bounding box starts at the origin."""
    lo, _ = a.bounds()
    return dataclasses.replace(a, position=a.position - lo)


def _attr(v):
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, (list, tuple, dict)) or v is None:
        return repr(v)
    return v


def to_dataset(a: Assembly):
    """The assembly as an xarray Dataset (SI units in the attributes; ``Conventions``,
    ``history``, version and commit, unless ``info`` already holds those of its making)."""
    import xarray as xr

    axes = "xyz"[: a.dim]
    ds = xr.Dataset(
        {"position": (("particle", "axis"), a.position, {"units": "m"}),
         "radius": (("particle",), a.radius, {"units": "m"}),
         "bonds": (("bond", "end"), a.bonds.astype(np.int32),
                   {"long_name": "bonded particle pairs (i < j)"})},
        coords={"axis": list(axes)},
        attrs={**provenance(), "density_kg_m3": a.density, "dim": a.dim,
               "n_particles": a.n_particles, "n_bonds": a.n_bonds,
               **{k: _attr(v) for k, v in a.info.items()}},
    )
    return ds


def save(a: Assembly, path: str | os.PathLike) -> None:
    """Write the assembly to netCDF atomically."""
    write_netcdf(to_dataset(a), path)


def load(path: str | os.PathLike) -> Assembly:
    """Read an assembly written by :func:`save`."""
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
    info = {k: v for k, v in ds.attrs.items()
            if k not in ("density_kg_m3", "dim", "n_particles", "n_bonds")}
    return Assembly(np.asarray(ds["position"].values, np.float64),
                    np.asarray(ds["radius"].values, np.float64),
                    np.asarray(ds["bonds"].values, np.int64).reshape(-1, 2),
                    float(ds.attrs["density_kg_m3"]), info)
