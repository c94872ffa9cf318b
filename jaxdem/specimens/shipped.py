"""The input specimens shipped with the package (package data found through
``importlib.resources``, so an installed jaxdem finds them outside any checkout)."""

from __future__ import annotations

import importlib.resources
import os
import pathlib

_ROOT = "data"


def shipped_dir() -> pathlib.Path:
    """The folder of the shipped specimens (``jaxdem/specimens/data``).

    Returns:
        Path of the folder inside the installed package.
    """
    return pathlib.Path(os.fspath(importlib.resources.files("jaxdem.specimens") / _ROOT))


def shipped_names() -> list[str]:
    """Names of the shipped specimens, relative to :func:`shipped_dir` (``'disks/...'``)."""
    root = shipped_dir()
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*.nc"))


def shipped_path(name: str) -> pathlib.Path:
    """The path of the shipped specimen ``name`` (e.g. ``'rect2d_60x120mm_seed0.nc'`` or
    ``'disks/disk2d_D80mm_seed0.nc'``).

    Args:
        name: the file's name relative to :func:`shipped_dir`.

    Returns:
        Its path.

    Raises:
        FileNotFoundError: naming the shipped specimens when ``name`` is none of them.
    """
    path = shipped_dir() / name
    if not path.is_file():
        raise FileNotFoundError(f"no shipped specimen {name!r}; shipped: "
                                f"{', '.join(shipped_names())}")
    return path
