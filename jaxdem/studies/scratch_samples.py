"""A scratch sweep's samples (Chapter V): a prism material alone or with a middle layer of
§5.6, written 'S1' or 'S1+soft:20' on the command line and in a sweep's ``material``
coordinate. Kept apart from :mod:`jaxdem.studies.scratch_sweep` so the command line can
check a sample's name without importing the engine."""

from __future__ import annotations

import dataclasses
import math

from jaxdem.common.validation import check_range

MATERIALS = ("S1", "M1", "M2")  # labtests.scratch.scratch_material
LAYERS = ("hard", "soft")  # labtests.scratch.scratch_material: Table 5.7's middle layers


@dataclasses.dataclass(frozen=True)
class Sample:
    """A sweep's sample: the prism's ``material`` ('S1', 'M1', 'M2') and, optionally, a middle
    layer (§5.6) of ``layer`` ('hard' or 'soft', Table 5.7) and ``thickness`` t [m], centred
    on the prism's length (:meth:`jaxdem.specimens.layer.Layer.centred`). Written
    'S1' or 'S1+soft:20' (t in mm) on the command line and in a sweep's ``material``
    coordinate."""

    material: str
    layer: str | None = None
    thickness: float | None = None

    def __post_init__(self) -> None:
        if self.material not in MATERIALS:
            raise ValueError(f"material must be one of {MATERIALS}, got {self.material!r}")
        if (self.layer is None) != (self.thickness is None):
            raise ValueError("a sample's layer needs both its material and its thickness")
        if self.layer is not None:
            if self.layer not in LAYERS:
                raise ValueError(f"material: a layer must be one of {LAYERS}, got "
                                 f"{self.layer!r}")
            check_range("layer thickness [m]", self.thickness, 0.0, 10.0, low_open=True)

    @staticmethod
    def parse(text: str) -> Sample:
        """A sample from its name: 'S1', or 'S1+soft:20' (a 20 mm soft layer).

        Args:
            text: the name; the thickness in mm, in (0, 10000].

        Returns:
            The sample.
        """
        base, plus, rest = str(text).strip().partition("+")
        if not plus:
            return Sample(base)
        layer, colon, t = rest.partition(":")
        try:
            mm = float(t) if colon else math.nan
        except ValueError:
            mm = math.nan
        if not math.isfinite(mm):
            raise ValueError(f"material {text!r}: a layered sample is BASE+LAYER:T with the "
                             f"layer's thickness T in mm, e.g. 'S1+soft:20'")
        check_range(f"material {text!r}: layer thickness [mm]", mm, 0.0, 10_000.0,
                    low_open=True)
        return Sample(base, layer, mm * 1e-3)

    @property
    def name(self) -> str:
        """'S1' or 'S1+soft:20' (t in mm)."""
        if self.layer is None:
            return self.material
        return f"{self.material}+{self.layer}:{round(self.thickness * 1e3, 4):g}"

    @property
    def slug(self) -> str:
        """The name as it goes into file and attribute names: 'S1' or 'S1_soft-t20mm'."""
        if self.layer is None:
            return self.material
        return f"{self.material}_{self.layer}-t{round(self.thickness * 1e3, 4):g}mm"

    def order(self) -> tuple:
        """Where the sample sorts in a sweep's ``material`` coordinate: by prism material
        (S1, M1, M2), the homogeneous sample first, then by layer and thickness."""
        return (MATERIALS.index(self.material), self.layer is not None, self.layer or "",
                self.thickness or 0.0)
