"""Prisms for the scratch test of Chapter V: a 3D box L × W × H (x along the cut, y across
it, z up) made by the genesis in its own box (:func:`jaxdem.specimens.genesis.make_assembly`),
and the folder cache of made prisms (as :func:`jaxdem.specimens.beams.cached_beam` keeps the
bending beams)."""

from __future__ import annotations

import os

from jaxdem.common.validation import check_range
from jaxdem.specimens.assembly import Assembly, load, save
from jaxdem.specimens.genesis import make_assembly

#: §5.2: the radii of the scratch prisms [m] (uniform, 0.8–1.33 mm).
RMIN, RMAX = 0.8e-3, 1.33e-3


def prism_file(directory: str | os.PathLike, length: float, width: float, height: float,
               seed: int) -> str:
    """Where the prism of (L, W, H, seed) is kept: ``prism3d_L<mm>xW<mm>xH<mm>_seed<k>.nc``."""
    mm = lambda v: f"{round(v * 1e3, 3):g}"  # noqa: E731
    return os.path.join(os.fspath(directory), f"prism3d_L{mm(length)}xW{mm(width)}x"
                                              f"H{mm(height)}mm_seed{seed}.nc")


def make_prism(length: float, width: float, height: float, seed: int = 0,
               rmin: float = RMIN, rmax: float = RMAX, progress: bool = False,
               **genesis) -> Assembly:
    """A prism L × W × H made by the genesis in the box [0, L] × [0, W] × [0, H] (§5.2).

    Args:
        length: L [m] along x (the cut).
        width: W [m] along y.
        height: H [m] along z (the cut surface is the top, z = H).
        seed: the packing seed.
        rmin, rmax: the radius range [m] (§5.2: 0.8–1.33 mm).
        progress: show the genesis' progress.
        **genesis: further keywords of :func:`jaxdem.specimens.genesis.make_assembly`.

    Returns:
        The prism assembly (``info``: ``length_m``, ``width_m``, ``height_m``).
    """
    for name, v in (("length [m]", length), ("width [m]", width), ("height [m]", height)):
        check_range(name, v, 0.0, 100.0, low_open=True)
    a = make_assembly((length, width, height), rmin=rmin, rmax=rmax, seed=seed,
                      progress=progress, **genesis)
    a.info.update(length_m=length, width_m=width, height_m=height)
    return a


def cached_prism(directory: str | os.PathLike, length: float, width: float, height: float,
                 seed: int, progress: bool = False, **genesis) -> Assembly:
    """The prism L × W × H of ``seed`` from ``directory``, else made (:func:`make_prism`) and
    saved there atomically.

    Args:
        directory: the folder of made prisms (created when a prism is made).
        length, width, height: L, W, H [m].
        seed: the packing seed.
        progress: show the genesis' progress.
        **genesis: further keywords of :func:`make_prism`.

    Returns:
        The prism assembly.
    """
    path = prism_file(directory, length, width, height, seed)
    if os.path.exists(path):
        return load(path)
    os.makedirs(os.fspath(directory), exist_ok=True)
    a = make_prism(length, width, height, seed, progress=progress, **genesis)
    save(a, path)
    return a
