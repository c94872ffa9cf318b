"""ParaView export: an assembly's particles and bonds, or a test's micro-cracks, as VTK
unstructured-grid files (``.vtu``) written through meshio (the optional extra
``jaxdem[vtk]``).

* An assembly file (:func:`jaxdem.specimens.assembly.save`: ``position`` [particle, axis],
  ``radius`` [particle], ``bonds`` [bond, end]) gives ``<stem>_particles.vtu`` (one vertex cell
  per particle, point data ``radius`` [m]; shown as spheres with ParaView's Glyph filter scaled
  by ``radius``) and ``<stem>_bonds.vtu`` (one line cell per bond over the same points).
* A test's result file (:func:`jaxdem.labtests.result` Datasets: the crack catalog
  ``crack_position``, ``crack_normal``, ``crack_step``, ``crack_mode``, ``crack_rbar``,
  ``crack_damage``, ``crack_energy`` over ``crack``) gives ``<stem>_cracks.vtu``: one cell per
  micro-crack, a line of length 2·R̄ perpendicular to the bond normal in 2D, a regular polygon
  of radius R̄ in the plane perpendicular to it in 3D (or a vertex, ``crack_cells="vertex"``),
  with cell data ``step``, ``time`` [s] (where the file records ``dt_s``), ``mode`` (1 tension,
  2 shear), ``energy`` [J], ``damage``, ``rbar`` [m] and ``normal``. Result files hold no
  particle positions, so only the cracks are written (:attr:`VtkExport.note` says so).

2D coordinates are padded with z = 0. SI units (m) throughout. Every file is written
atomically: a temporary file in the output folder renamed into place once complete.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from jaxdem.common.kinds import ASSEMBLY_VARIABLES as ASSEMBLY_VARS
from jaxdem.common.kinds import CRACK_VARIABLES as CRACK_VARS
from jaxdem.common.kinds import file_kind

MESHIO_MISSING = "export_vtk needs meshio: pip install 'jaxdem[vtk]'"
CRACK_CELLS = ("shape", "vertex")


@dataclasses.dataclass(frozen=True)
class VtkExport:
    """What :func:`export_vtk` wrote; iterates, indexes and sizes as its list of ``paths``.

    Attributes:
        paths: the files written, in order (particles, bonds; or cracks).
        kind: ``'assembly'`` or ``'result'``, the kind of input file.
        note: one line on what was written and what was not (a result file: cracks only).
    """

    paths: list[str]
    kind: str
    note: str

    def __iter__(self) -> Iterator[str]:
        return iter(self.paths)

    def __len__(self) -> int:
        return len(self.paths)

    def __getitem__(self, i: int) -> str:
        return self.paths[i]


def _pad3(a: np.ndarray) -> np.ndarray:
    """[n, 2] or [n, 3] coordinates as [n, 3], z = 0 for 2D."""
    a = np.asarray(a, dtype=np.float64)
    return a if a.shape[1] == 3 else np.concatenate([a, np.zeros((a.shape[0], 1))], axis=1)


def _unit(n: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of ``n`` normalised; ``fallback`` where a row has (near) zero length."""
    length = np.linalg.norm(n, axis=1, keepdims=True)
    deg = length[:, 0] < 1e-12
    u = n / np.where(deg[:, None], 1.0, length)
    u[deg] = fallback
    return u


def crack_cells(position: np.ndarray, normal: np.ndarray, rbar: np.ndarray,
                shape: str = "shape", sides: int = 12) -> tuple[np.ndarray, str, np.ndarray]:
    """Points [k, 3] and cells of one micro-crack each.

    Args:
        position: crack centres [c, d] [m], d = 2 or 3.
        normal: bond normals at breakage [c, d] (any length; a zero normal reads as y in 2D,
            z in 3D).
        rbar: bond radii [c] [m].
        shape: ``'shape'`` (2D: a line of length 2·R̄ perpendicular to the normal; 3D: a
            regular ``sides``-gon of radius R̄ in the plane perpendicular to it) or
            ``'vertex'`` (the centre).
        sides: the polygon's number of corners in 3D (>= 3).

    Returns:
        ``(points, cell_type, cells)``: the points [k, 3] (z = 0 in 2D), the meshio cell type
        (``'vertex'``, ``'line'`` or ``'polygon'``) and the cells [c, corners] indexing points.
    """
    p = np.asarray(position, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    r = np.asarray(rbar, dtype=np.float64).reshape(-1)
    c, d = p.shape
    if shape == "vertex":
        return _pad3(p), "vertex", np.arange(c).reshape(c, 1)
    if d == 2:
        nu = _unit(n, np.array([0.0, 1.0]))
        t = np.stack([-nu[:, 1], nu[:, 0]], axis=1)
        ends = np.stack([p - r[:, None] * t, p + r[:, None] * t], axis=1)  # [c, 2, 2]
        return _pad3(ends.reshape(2 * c, 2)), "line", np.arange(2 * c).reshape(c, 2)
    nu = _unit(n, np.array([0.0, 0.0, 1.0]))
    # a helper axis far from each normal, then an orthonormal basis (u, v) of its plane
    helper = np.eye(3)[np.argmin(np.abs(nu), axis=1)]
    u = np.cross(nu, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(nu, u)
    phi = 2.0 * np.pi * np.arange(sides) / sides
    ring = (np.cos(phi)[None, :, None] * u[:, None, :]
            + np.sin(phi)[None, :, None] * v[:, None, :])  # [c, sides, 3]
    pts = p[:, None, :] + r[:, None, None] * ring
    return pts.reshape(c * sides, 3), "polygon", np.arange(c * sides).reshape(c, sides)


def vtk_paths(path: str | os.PathLike, out_dir: str | os.PathLike | None = None,
              kind: str = "assembly") -> list[str]:
    """The files :func:`export_vtk` writes for ``path`` of ``kind`` ('assembly' or 'result'),
    without reading or writing anything (for an overwrite check before the export)."""
    stem = Path(path).stem
    folder = Path(path).resolve().parent if out_dir is None else Path(out_dir)
    names = ("particles", "bonds") if kind == "assembly" else ("cracks",)
    return [os.fspath(folder / f"{stem}_{n}.vtu") for n in names]


def _write_atomic(meshio, mesh, path: str) -> None:
    """meshio.write to a temporary name in the same folder, then os.replace into ``path``."""
    folder = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(folder, f".{os.path.basename(path)}.{os.getpid()}.partial")
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _open(path: Path):
    """The netCDF file as a loaded xarray Dataset; one-line errors for what is not one."""
    import xarray as xr

    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    if path.is_dir():
        raise IsADirectoryError(f"{path}: is a directory, not a netCDF file")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.load()
    except (OSError, ValueError, RuntimeError) as e:
        raise ValueError(f"{path}: not a readable netCDF file "
                         f"({' '.join(str(e).split())})") from None


def _kind(ds, path: Path) -> str:
    """'assembly' or 'result' (:func:`jaxdem.common.kinds.file_kind`) for a file export_vtk
    writes; ValueError otherwise."""
    kind = file_kind(ds)
    if kind == "assembly":
        return kind
    if all(v in ds.variables for v in CRACK_VARS):
        if kind != "result" or ds["crack_position"].dims != ("crack", "axis"):
            raise ValueError(f"{path}: crack catalog over {ds['crack_position'].dims} (a sweep "
                             "map?); export_vtk takes one test's result file")
        return "result"
    raise ValueError(f"{path}: neither an assembly (variables {', '.join(ASSEMBLY_VARS)}) nor "
                     f"a test result (variables {', '.join(CRACK_VARS)})")


def _dims_checked(path: Path, name: str, a: np.ndarray, rows: int | None = None) -> int:
    """Coordinates [n, 2|3], finite, ``rows`` long when given; returns d."""
    if a.ndim != 2 or a.shape[1] not in (2, 3):
        raise ValueError(f"{path}: {name} has shape {a.shape}; expected [n, 2] or [n, 3]")
    if rows is not None and a.shape[0] != rows:
        raise ValueError(f"{path}: {name} has {a.shape[0]} rows; expected {rows}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{path}: {name} holds non-finite values")
    return int(a.shape[1])


def export_vtk(path: str | os.PathLike, out_dir: str | os.PathLike | None = None, *,
               crack_cells_as: str = "shape", disk_sides: int = 12,
               overwrite: bool = True) -> VtkExport:
    """Write ParaView (VTK ``.vtu``) files of a jaxdem netCDF file.

    Args:
        path: an assembly file (particles and bonds are written) or a test's result file (its
            crack catalog is written; it holds no particle positions).
        out_dir: the folder for the files (made when absent); None: the input file's folder.
        crack_cells_as: ``'shape'`` (a line of length 2·R̄ perpendicular to the bond normal in
            2D, a ``disk_sides``-gon of radius R̄ in 3D) or ``'vertex'`` (the crack centre).
        disk_sides: corners of the 3D crack polygon (>= 3).
        overwrite: False: refuse (FileExistsError) before writing anything if one of the
            files exists.

    Returns:
        :class:`VtkExport`, the list of written paths (``<stem>_particles.vtu``,
        ``<stem>_bonds.vtu``; or ``<stem>_cracks.vtu``, none when the test broke no bond) with
        the input's ``kind`` and a one-line ``note`` of what was written.

    Raises:
        ImportError: meshio is not installed (``pip install 'jaxdem[vtk]'``).
        FileNotFoundError, IsADirectoryError: ``path`` is not a file.
        ValueError: ``path`` is not a readable netCDF file, neither an assembly nor a test
            result, or holds inconsistent arrays; a bad ``crack_cells_as`` or ``disk_sides``.
        FileExistsError: ``overwrite`` is False and an output exists.
    """
    try:
        import meshio
    except ImportError:
        raise ImportError(MESHIO_MISSING) from None
    if crack_cells_as not in CRACK_CELLS:
        raise ValueError(f"crack_cells_as: must be one of {', '.join(CRACK_CELLS)}, got "
                         f"{crack_cells_as!r}")
    if isinstance(disk_sides, bool) or not isinstance(disk_sides, int | np.integer) \
            or disk_sides < 3:
        raise ValueError(f"disk_sides: must be an integer >= 3, got {disk_sides!r}")
    src = Path(path)
    if out_dir is not None:
        out = Path(out_dir)
        if out.exists() and not out.is_dir():
            raise NotADirectoryError(f"{out}: out_dir exists and is not a directory")
    ds = _open(src)
    kind = _kind(ds, src)
    targets = vtk_paths(src, out_dir, kind)
    if not overwrite:
        there = [t for t in targets if os.path.exists(t)]
        if there:
            raise FileExistsError(f"{there[0]}: exists (pass overwrite=True to replace it)")

    if kind == "assembly":
        pos = np.asarray(ds["position"].values, dtype=np.float64)
        d = _dims_checked(src, "position", pos)
        n = pos.shape[0]
        radius = np.asarray(ds["radius"].values, dtype=np.float64).reshape(-1)
        if radius.size != n:
            raise ValueError(f"{src}: radius has {radius.size} values for {n} particles")
        bonds = np.asarray(ds["bonds"].values, dtype=np.int64).reshape(-1, 2)
        if bonds.size and (bonds.min() < 0 or bonds.max() >= n):
            raise ValueError(f"{src}: bonds index particles outside 0..{n - 1}")
        if n == 0:
            raise ValueError(f"{src}: the assembly has no particles")
        pts = _pad3(pos)
        data = {"radius": radius}
        meshes = [meshio.Mesh(pts, [("vertex", np.arange(n, dtype=np.int64).reshape(n, 1))],
                              point_data=data)]
        if len(bonds):
            meshes.append(meshio.Mesh(pts, [("line", bonds)], point_data=data))
        else:
            targets = targets[:1]
        os.makedirs(os.path.dirname(targets[0]), exist_ok=True)
        for mesh, t in zip(meshes, targets, strict=True):
            _write_atomic(meshio, mesh, t)
        note = (f"{n} particles ({d}D), {len(bonds)} bonds"
                + ("" if len(bonds) else ": no bonds, no bonds file"))
        return VtkExport(targets, kind, note)

    pos = np.asarray(ds["crack_position"].values, dtype=np.float64)
    c = pos.shape[0]
    d = _dims_checked(src, "crack_position", pos)
    nrm = np.asarray(ds["crack_normal"].values, dtype=np.float64)
    _dims_checked(src, "crack_normal", nrm, c)
    if nrm.shape[1] != d:
        raise ValueError(f"{src}: crack_normal has {nrm.shape[1]} axes, crack_position {d}")
    cols = {k: np.asarray(ds[f"crack_{k}"].values).reshape(-1)
            for k in ("step", "mode", "rbar", "damage", "energy")}
    for k, v in cols.items():
        if v.size != c:
            raise ValueError(f"{src}: crack_{k} has {v.size} values for {c} cracks")
    cracks_only = "result files hold no particle positions: cracks only"
    if c == 0:
        return VtkExport([], kind, f"no cracks in {src.name}: nothing written ({cracks_only})")
    pts, cell_type, cells = crack_cells(pos, nrm, cols["rbar"], crack_cells_as, disk_sides)
    cell_data = {"step": cols["step"].astype(np.int64), "mode": cols["mode"].astype(np.int32),
                 "energy": cols["energy"].astype(np.float64),
                 "damage": cols["damage"].astype(np.float64),
                 "rbar": cols["rbar"].astype(np.float64), "normal": _pad3(nrm)}
    if "dt_s" in ds.attrs:
        cell_data["time"] = cols["step"].astype(np.float64) * float(ds.attrs["dt_s"])
    mesh = meshio.Mesh(pts, [(cell_type, cells)],
                       cell_data={k: [v] for k, v in cell_data.items()})
    os.makedirs(os.path.dirname(targets[0]), exist_ok=True)
    _write_atomic(meshio, mesh, targets[0])
    return VtkExport(targets, kind, f"{c} cracks ({d}D, {cell_type} cells); {cracks_only}")
