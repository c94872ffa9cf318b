"""A layer of another material across a specimen (the middle layer of Section 5.6): which
particles and which bonds belong to it."""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxdem.common.validation import check_range


@dataclasses.dataclass(frozen=True)
class Layer:
    """The slab ``lo < x_axis < hi`` of a specimen (§5.6.1: the middle layer
    50 − t/2 < x < 50 + t/2 mm, particles assigned by their centre).

    Args:
        lo: the slab's lower bound along ``axis`` [m].
        hi: its upper bound [m] (> lo).
        axis: 0, 1 or 2 (x, y, z).
    """

    lo: float
    hi: float
    axis: int = 0

    def __post_init__(self) -> None:
        check_range("layer axis", self.axis, 0, 2)
        check_range("layer lo [m]", self.lo, -100.0, 100.0)
        check_range("layer hi [m]", self.hi, self.lo, 100.0, low_open=True)

    @staticmethod
    def centred(centre: float, thickness: float, axis: int = 0) -> Layer:
        """The slab of ``thickness`` t [m] centred on ``centre`` [m]: centre ± t/2."""
        check_range("layer thickness [m]", thickness, 0.0, 100.0, low_open=True)
        return Layer(centre - 0.5 * thickness, centre + 0.5 * thickness, axis)

    @property
    def thickness(self) -> float:
        """t = hi − lo [m]."""
        return self.hi - self.lo

    def particles(self, position: np.ndarray) -> np.ndarray:
        """[n] bool: the particles whose centre lies in the slab.

        Args:
            position: [n, d] particle centres [m].
        """
        x = np.asarray(position, float)[:, self.axis]
        return (x > self.lo) & (x < self.hi)

    def bonds(self, position: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """[m] bool: the bonds with at least one end in the slab (§5.6.1: the bonds across
        the interface take the middle layer's strengths).

        Args:
            position: [n, d] particle centres [m].
            pairs: [m, 2] bonded particle indices.
        """
        inside = self.particles(position)
        pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
        return inside[pairs[:, 0]] | inside[pairs[:, 1]]
