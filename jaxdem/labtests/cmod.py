"""The crack-mouth opening displacement (CMOD) of a notched beam (the thesis' Section A.3,
Fig. A.3's force–CMOD curve): the mean x-displacement of a probe group of particles right of
the notch mouth minus that of a group left of it.

The thesis does not say how its CMOD is measured. Here each group is the particles whose
centres lie within ``reach`` (default two mean particle diameters) of the beam's bottom face
and between half the notch's width and half its width plus ``reach`` from the notch line, on
its side (3D: through the whole thickness); the CMOD is one linear read-out of the particle
displacements (a scene probe, record ``probe_disp``), so it is recorded with the other
records at no extra cost.
"""

from __future__ import annotations

import numpy as np

from jaxdem.specimens.assembly import Assembly

REACH_DIAMETERS = 2.0  # default group size, in mean particle diameters


def mouth_groups(a: Assembly, x: float, width: float = 0.0, reach: float | None = None,
                 face_y: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The particles either side of a notch mouth on the bottom face.

    Args:
        a: the beam (x along its length, y up).
        x: the notch line [m].
        width: the notch's width [m] (0: a cut of no width).
        reach: the groups' size [m] (None: two mean particle diameters).
        face_y: the bottom face [m] (None: the bounding box's).

    Returns:
        (left [n] bool, right [n] bool).

    Raises:
        ValueError: a group is empty.
    """
    reach = REACH_DIAMETERS * 2.0 * float(a.radius.mean()) if reach is None else float(reach)
    y0 = float(a.bounds()[0][1]) if face_y is None else float(face_y)
    low = a.position[:, 1] <= y0 + reach
    dx = a.position[:, 0] - float(x)
    half = 0.5 * float(width)
    left = low & (dx < -half) & (dx >= -half - reach)
    right = low & (dx >= half) & (dx <= half + reach)
    if not left.any() or not right.any():
        raise ValueError(f"CMOD: no particle within {reach * 1e3:.3g} mm of the notch mouth "
                         f"at x = {x * 1e3:.4g} mm on the {'left' if not left.any() else 'right'}")
    return left, right


def cmod_probe(a: Assembly, x: float, width: float = 0.0, reach: float | None = None,
               face_y: float | None = None) -> np.ndarray:
    """The scene probe whose read-out is the CMOD [m] (opening positive).

    Args:
        a, x, width, reach, face_y: as :func:`mouth_groups`.

    Returns:
        [1, n, d] weights: +1/N_right on the right group's x-displacement, −1/N_left on the
        left group's (record ``probe_disp``).
    """
    left, right = mouth_groups(a, x, width, reach, face_y)
    w = np.zeros((1, a.n_particles, a.dim))
    w[0, right, 0] = 1.0 / right.sum()
    w[0, left, 0] = -1.0 / left.sum()
    return w


def cmod(probe: np.ndarray, disp: np.ndarray) -> float:
    """The CMOD [m] of particle displacements ``disp`` [n, d] read by ``probe``
    (:func:`cmod_probe`), as the scene's ``probe_disp`` record computes it."""
    return float(np.einsum("gnd,nd->g", probe, disp)[0])
