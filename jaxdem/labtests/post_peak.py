"""The post-peak stop rule of the load-controlled tests (Brazilian disk, bending beams): the
load has fallen and stayed fallen over a further travel that scales with the travel at the
peak."""

from __future__ import annotations

import numpy as np

POST_PEAK_WINDOW = 0.1  # the travel a fall must last, as a fraction of the travel at the peak


def post_peak(load: np.ndarray, travel: np.ndarray, broken: int, least: int, fraction: float,
              persist: int = 3, window: float = POST_PEAK_WINDOW) -> bool:
    """Whether a test is past its peak: the load has stayed below ``fraction`` of its peak
    for ``persist`` records and over a further travel of at least ``window`` × the travel at
    the peak, with at least ``least`` bonds broken; or, whatever broke, below half of
    ``fraction`` over the same records and travel.

    Args:
        load: [r] the load of each record so far [N or N/m].
        travel: [r] the loading's travel at each record (wall approach, deflection) [m].
        broken: bonds broken at the last record.
        least: bonds that must be broken for the ``fraction`` rule.
        fraction: the fall, a fraction of the peak load.
        persist: records the fall must last.
        window: the further travel the fall must last, a fraction of the travel at the peak.

    Returns:
        True when the test is past its peak.
    """
    s, u = np.asarray(load), np.asarray(travel)
    if len(s) <= persist:
        return False
    k = int(np.argmax(s))
    top = s[k]
    if top <= 0:
        return False
    span = max(window * float(u[k]), 0.0)

    def fallen(level: float) -> bool:
        below = s < level * top
        if not np.all(below[-persist:]):
            return False
        # the records at the end that are all below the level, and the travel they span
        run = len(below) - (np.flatnonzero(~below)[-1] + 1 if np.any(~below) else 0)
        return bool(u[-1] - u[len(s) - run] >= span)

    if fallen(0.5 * fraction):
        return True
    return bool(broken >= least and fallen(fraction))
