"""The cutter of the scratch test (Chapter V, §5.2, MODEL.md §14.7) as finite rigid plane walls,
and the frictionless walls on the prism's fixed faces. Pure geometry, SI units.

Axes: x along the cut (the cutter moves in +x from the entry end x = 0 to the far end x = L),
y across it (0 ≤ y ≤ W), z up (the cut surface is the top, z = H). The cutter's tip (the edge
where the rake face meets its bottom) runs at z = H − d. The rake face leans back by the
back-rake angle θ from the vertical: from the tip it rises along e = (−sin θ, 0, cos θ), its
normal into the rock is n = (cos θ, 0, sin θ). A wall's normal points into the particles' side
(:mod:`jaxdem.physics.walls`); a finite plane touches only the particles on that side.

* ``L``: the rake face and the bottom (normal −z, behind the tip), two walls (§5.5).
* ``box``: six walls: the rake face, the bottom, two sides (normals ∓y at y_c ∓ w/2), the back
  (normal −x) and the top (normal +z), all facing out of the cutter (§5.5: pile-up kept).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from jaxdem.physics.walls import Wall, _tangents

CUTTERS = ("box", "L")
RAKE_ANGLE = math.radians(15.0)  # §5.2: θ = 15°
KN_FACTOR = 100.0  # §5.2: the cutter two orders of magnitude stiffer than the particles
FRICTION = 0.5  # §5.2: μ_w = 0.5


@dataclasses.dataclass(frozen=True)
class CutterShape:
    """The cutter's shape (SI).

    Args:
        kind: 'box' or 'L'.
        depth: depth of cut d [m] (the tip at z = H − d).
        width: cutter width w [m] along y.
        y_centre: the cutter's centre across the cut [m].
        rake: back-rake angle θ [rad].
        height: the rake face's vertical extent h_c above the tip [m].
        length: the bottom's length l_b behind the tip [m] (box: > h_c tan θ).
    """

    kind: str
    depth: float
    width: float
    y_centre: float
    rake: float = RAKE_ANGLE
    height: float = 0.0
    length: float = 0.0


def rake_normal(rake: float) -> np.ndarray:
    """The rake face's unit normal into the rock, (cos θ, 0, sin θ) [3]."""
    return np.array([math.cos(rake), 0.0, math.sin(rake)])


def rake_direction(rake: float) -> np.ndarray:
    """The rake face's upward direction from the tip, (−sin θ, 0, cos θ) [3]."""
    return np.array([-math.sin(rake), 0.0, math.cos(rake)])


def half_extents(normal, half_edges) -> tuple[float, float]:
    """A rectangle's half-extents along the tangents :class:`~jaxdem.physics.walls.Wall`
    gives its ``normal`` (:func:`jaxdem.physics.walls._tangents`).

    Args:
        normal: [3] the plane's normal.
        half_edges: two [3] half-edge vectors of the rectangle, in the plane, each along one
            of the wall's tangents.

    Returns:
        (half extent along tangent 1, along tangent 2) [m].

    Raises:
        ValueError: the edges are not along the wall's tangents.
    """
    n = np.asarray(normal, float)
    t = _tangents(n / np.linalg.norm(n))
    e = np.asarray(half_edges, float)
    proj = np.abs(e @ t.T)  # [edge, tangent]
    ext = proj.sum(0)
    if np.any(np.abs(np.linalg.norm(e, axis=1) - proj.max(1)) > 1e-9 * max(ext.max(), 1e-12)):
        raise ValueError("half_edges must lie along the wall's tangents")
    return float(ext[0]), float(ext[1])


def rectangle(centre, normal, half_edges, **kw) -> Wall:
    """A finite plane wall: the rectangle ``centre`` ± ``half_edges`` facing ``normal``.

    Args:
        centre: [3] [m].
        normal: [3] into the particles' side.
        half_edges: two [3] half-edge vectors [m] (:func:`half_extents`).
        **kw: :meth:`jaxdem.physics.walls.Wall.plane`'s keywords (velocity, friction, ...).

    Returns:
        The :class:`~jaxdem.physics.walls.Wall`.
    """
    return Wall.plane(tuple(float(v) for v in centre), tuple(float(v) for v in normal),
                      half_extent=half_extents(normal, half_edges), **kw)


def cutter_walls(shape: CutterShape, tip_x: float, top: float, velocity: float,
                 kn_factor: float = KN_FACTOR, friction: float = FRICTION) -> list[Wall]:
    """The cutter's walls with its tip at (``tip_x``, y_c, ``top`` − d), moving at
    (V_x, 0, 0).

    Args:
        shape: the cutter.
        tip_x: the tip's x at the start [m].
        top: the prism's top face z = H [m].
        velocity: V_x [m/s].
        kn_factor: the walls' stiffness as a factor of the particles' (§5.2: 100).
        friction: μ_w (§5.2: 0.5).

    Returns:
        [rake face, bottom] (L) or [rake face, bottom, side −y, side +y, back, top] (box).
    """
    th, d, w, h, lb = shape.rake, shape.depth, shape.width, shape.height, shape.length
    kw = dict(velocity=(velocity, 0.0, 0.0), kn_factor=kn_factor, friction=friction)
    tip = np.array([tip_x, shape.y_centre, top - d])
    up = rake_direction(th)
    face_len = h / math.cos(th)
    y_half = np.array([0.0, 0.5 * w, 0.0])
    walls = [rectangle(tip + 0.5 * face_len * up, rake_normal(th), [0.5 * face_len * up, y_half],
                       **kw),
             rectangle(tip + np.array([-0.5 * lb, 0, 0]), (0, 0, -1.0),
                       [np.array([0.5 * lb, 0, 0]), y_half], **kw)]
    if shape.kind == "L":
        return walls
    # box: the sides span from the back to the rake face's mid-height (a rectangle of the
    # trapezoid's area); back and top close it
    x_front = tip_x - 0.5 * h * math.tan(th)
    x_back = tip_x - lb
    xs = 0.5 * (x_front + x_back)
    hx = np.array([0.5 * (x_front - x_back), 0, 0])
    hz = np.array([0, 0, 0.5 * h])
    zc = top - d + 0.5 * h
    for sgn in (-1.0, 1.0):
        walls.append(rectangle((xs, shape.y_centre + sgn * 0.5 * w, zc), (0, sgn, 0),
                               [hz, hx], **kw))
    walls.append(rectangle((x_back, shape.y_centre, zc), (-1.0, 0, 0), [y_half, hz], **kw))
    x_top = tip_x - h * math.tan(th)
    walls.append(rectangle((0.5 * (x_top + x_back), shape.y_centre, top - d + h), (0, 0, 1.0),
                           [np.array([0.5 * (x_top - x_back), 0, 0]), y_half], **kw))
    return walls


def face_x(shape: CutterShape, tip_x: float, z: float, top: float) -> float:
    """Where the rake face is at height ``z`` [m]: x = tip_x − (z − (H − d)) tan θ."""
    return tip_x - (z - (top - shape.depth)) * math.tan(shape.rake)


def fixed_faces(length: float, width: float, height: float, margin: float,
                above: float) -> list[Wall]:
    """Frictionless held walls on the prism's fixed faces (§5.2, MODEL.md §14.7: zero normal
    displacement on the bottom z = 0, the far end x = L and the sides y = 0, y = W; the top
    and the entry end x = 0 free), each a finite plane of the particles' own stiffness.

    Args:
        length, width, height: L, W, H [m] (the genesis box).
        margin: how far each wall reaches past the prism's edges [m] (the bottom and sides
            reach back to x = −``margin`` × 4 before the entry end, where the cutter starts).
        above: how far the sides and far end reach above the top [m] (debris stays inside).

    Returns:
        [bottom, far end, side y = 0, side y = W].
    """
    x0, x1 = -4.0 * margin, length + margin
    xc, hx = 0.5 * (x0 + x1), np.array([0.5 * (x1 - x0), 0, 0])
    z0, z1 = -margin, height + above
    zc, hz = 0.5 * (z0 + z1), np.array([0, 0, 0.5 * (z1 - z0)])
    hy = np.array([0, 0.5 * width + margin, 0])
    return [rectangle((xc, 0.5 * width, 0.0), (0, 0, 1.0), [hx, hy]),
            rectangle((length, 0.5 * width, zc), (-1.0, 0, 0), [hy, hz]),
            rectangle((xc, 0.0, zc), (0, 1.0, 0), [hz, hx]),
            rectangle((xc, width, zc), (0, -1.0, 0), [hz, hx])]
