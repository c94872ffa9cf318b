"""Beams for the bending tests of Chapter IV: a 2D rectangle L × D made by the genesis in its
own box (:func:`jaxdem.specimens.genesis.make_assembly`), and the folder cache of made beams
(as :func:`jaxdem.specimens.disks.cached_disk` keeps the Brazilian disks)."""

from __future__ import annotations

import os

from jaxdem.common.validation import check_range
from jaxdem.specimens.assembly import Assembly, load, save
from jaxdem.specimens.genesis import make_assembly


def beam_file(directory: str | os.PathLike, length: float, depth: float, seed: int,
              thickness: float | None = None) -> str:
    """Where the beam of (L, D, seed) is kept: ``beam2d_L<mm>xD<mm>_seed<k>.nc``; a 3D beam
    of thickness T ``beam3d_L<mm>xD<mm>xT<mm>_seed<k>.nc``."""
    if thickness is None:
        name = f"beam2d_L{round(length * 1e3, 3):g}xD{round(depth * 1e3, 3):g}mm_seed{seed}.nc"
    else:
        name = (f"beam3d_L{round(length * 1e3, 3):g}xD{round(depth * 1e3, 3):g}"
                f"xT{round(thickness * 1e3, 3):g}mm_seed{seed}.nc")
    return os.path.join(os.fspath(directory), name)


def cached_beam(directory: str | os.PathLike, length: float, depth: float, seed: int,
                progress: bool = False, thickness: float | None = None, **genesis
                ) -> Assembly:
    """The beam L × D of ``seed`` from ``directory``, else made by the genesis and saved there
    atomically.

    Args:
        directory: the folder of made beams (created when a beam is made).
        length: L [m] along x.
        depth: D [m] along y.
        seed: the packing seed.
        progress: show the genesis' progress.
        thickness: T [m] along z of a 3D beam (None: 2D).
        **genesis: further keywords of :func:`jaxdem.specimens.genesis.make_assembly`.

    Returns:
        The beam assembly (``info``: ``length_m``, ``depth_m``).
    """
    check_range("length [m]", length, 0.0, 100.0, low_open=True)
    check_range("depth [m]", depth, 0.0, 100.0, low_open=True)
    if thickness is not None:
        check_range("thickness [m]", thickness, 0.0, 100.0, low_open=True)
    path = beam_file(directory, length, depth, seed, thickness)
    if os.path.exists(path):
        return load(path)
    os.makedirs(os.fspath(directory), exist_ok=True)
    size = (length, depth) if thickness is None else (length, depth, thickness)
    a = make_assembly(size, seed=seed, progress=progress, **genesis)
    a.info.update(length_m=length, depth_m=depth)
    if thickness is not None:
        a.info.update(thickness_m=thickness)
    save(a, path)
    return a
