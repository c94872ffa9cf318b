"""Input checks that run before any computation, with errors naming parameter and range."""

from __future__ import annotations

import math

import numpy as np


def check_range(name: str, value: float, low: float, high: float, *, low_open: bool = False,
                high_open: bool = False) -> None:
    """Raise ``ValueError`` unless ``low <(=) value <(=) high``; NaN is always refused."""
    v = float(value)
    lo_ok = v > low if low_open else v >= low
    hi_ok = v < high if high_open else v <= high
    if math.isnan(v) or not (lo_ok and hi_ok):
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise ValueError(f"{name} = {value!r} is out of range; allowed {lb}{low}, {high}{hb}")


def check_finite(name: str, array: np.ndarray) -> None:
    """Raise ``ValueError`` if ``array`` holds NaN or ±inf, naming the first bad entry."""
    a = np.asarray(array)
    bad = ~np.isfinite(a)
    if bad.any():
        idx = np.argwhere(bad)[0]
        raise ValueError(f"{name} must be finite; entry {tuple(int(i) for i in idx)} is "
                         f"{a[tuple(idx)]!r}")
