"""Atomic netCDF writes: nothing half-written looks like a valid result."""

from __future__ import annotations

import os


def write_netcdf(ds, path: str | os.PathLike) -> None:
    """Write an xarray Dataset to ``path`` atomically: a temporary file in the same folder is
    renamed into place only once it is complete. Numeric variables are stored deflated
    (netCDF4 zlib, level 4).

    Args:
        ds: the xarray Dataset.
        path: the netCDF file to write (its folder is made when absent).
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".{os.path.basename(path)}.{os.getpid()}.partial")
    try:
        enc = {k: {"zlib": True, "complevel": 4} for k, v in ds.variables.items()
               if v.dtype.kind in "fiub" and v.ndim > 0}
        ds.to_netcdf(tmp, engine="netcdf4", encoding=enc)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
