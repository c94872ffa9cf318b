"""The bending tests of the thesis' Chapter IV (2D, MODEL.md §14.6): three-point bending with a
bottom rebar (Section 4.4), notched four-point bending (Section 4.5.1) and intact four-point
bending (Section 4.5.2).

A beam lies along x (length L, depth D along y, unit thickness B = 1 m in 2D). Every load
stripe and support is a finite rigid wall segment (:meth:`jaxdem.physics.walls.Wall.plane`
with ``half_extent``); the one load stripe on top moves down at the loading speed (ramped),
the supports are held. Read-outs over ``record``: the load P on the moving stripe, its
deflection (its travel from the start), the supports' total reaction and the nominal stress;
at the peak, the nominal strength (Eq. 31 σ_n = P_u/(2BD) for three-point bending, Eq. 32
σ_FPB = P/(D − 2a) for four-point bending, a = 0 when intact), N_b with its tensile and
shear counts; the crack catalog is written by the runner. docs/bending.md says what each
kind does and which choices are ours where the thesis is silent.

* ``3pb-rebar``: a narrow stripe at mid-span on top, two bottom supports at x_c ± S/2
  (S = 2λD, λ = S/(2D)); the rebar is the bonds among the bottom layer of particles, one
  mean diameter thick, made unbreakable (MODEL.md's recommendation; mode I at mid-span is
  then held).
* ``4pb`` (intact) and ``4pb-notched``: the antisymmetric four-point shear beam. The inner
  load stripe on top at x_c − S/2 moves down, the inner support at the bottom at x_c + S/2
  is held (S the distance between their centres, D/S = 1 by default for the intact beam),
  and the outer supports at the bottom-left and top-right ends hold the beam's rotation
  (``outer_supports=False``: the variant without them). A notched beam has two notches of
  depth a on the centre line x_c, from the top and from the bottom (:func:`cut_notches`:
  the bonds crossing them removed), and the bonds next to the inner load stripe and
  support are unbreakable (the elastic zones of Section 4.5.1).
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

from jaxdem.common.validation import check_range
from jaxdem.labtests.energy import cumulative_work
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.post_peak import POST_PEAK_WINDOW, post_peak
from jaxdem.labtests.protocol import Stage, loading_of
from jaxdem.labtests.runner import run_test
from jaxdem.labtests.setup import Setup, thesis_strengths
from jaxdem.physics.materials import Material, Strength
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import Assembly

KINDS = ("3pb-rebar", "4pb-notched", "4pb")
RECORDS = ("step", "wall_load", "wall_position", "bond_counts", "kinetic_energy")
LAMBDA_3PB = 0.8  # Section 4.4's first series, λ = S/(2D) (the other is 1.6)
SPAN_4PB = 1.0  # Section 4.5.2: D/S = 1
SPAN_4PB_NOTCHED = 60.0 / 160.0  # Section 4.5.1's example beam: S = 60 mm, D = 160 mm
NOTCH_FRACTION = 1.0 / 6.0  # a/D of a notched beam when not given (the thesis gives none)
WIDTH_4PB = 0.02  # [m] Section 4.5.2's narrower inner loading wall, w = 20 mm


def table_4_1_material() -> Material:
    """Table 4.1's micro-parameters: E_c = Ē_c = 50 GPa, k_n/k_s = 4, k̄_n/k̄_s = 1, μ = 0.5,
    λ̄ = 1, ρ = 2630 kg/m³ (radii 0.8–1.66 mm: the genesis' default)."""
    return Material(contact_modulus=50e9, contact_stiffness_ratio=4.0, friction=0.5,
                    bond_modulus=50e9, bond_stiffness_ratio=1.0, radius_multiplier=1.0,
                    density=2630.0)


def chapter4_material(beta: float) -> Material:
    """The material of Chapter IV's tests for ``beta``: Table 4.1 for β = ∞; for a finite β
    Table 2.1 (Section 4.2: the β = 0.1 modification's "micro-scale parameters ... are listed
    in Table 2.1")."""
    return table_4_1_material() if math.isinf(beta) else Material()


def chapter4_strengths(beta: float) -> tuple[Strength, Strength]:
    """Normal and shear bond strength laws of Chapter IV for ``beta``.

    Args:
        beta: the softening coefficient β (> 0; ``inf`` brittle).

    Returns:
        (normal, shear): β = ∞, Table 4.1's σ̄_c = 50 ± 5 MPa and τ̄_c = 20 ± 2 MPa (Gaussian);
        a finite β, Table 2.2's laws (:func:`jaxdem.labtests.setup.thesis_strengths`: 15 ± 1.5
        MPa at β = 0.1, Section 4.5.2).
    """
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    if math.isinf(beta):
        return Strength.gaussian(50e6, 5e6), Strength.gaussian(20e6, 2e6)
    return thesis_strengths(beta, 2)


REBAR_STOP_FRACTION = 0.3  # 3PB with a rebar: the falls the rebar bridges reload (docs)


def default_loading(kind: str) -> Loading:
    """The bending tests' loading: the top load stripe at 0.04 m/s (Appendix A's three-point
    bending, the only loading speed the thesis states for a bending test; MODEL.md A18's
    0.05 m/s is the other tests'), ramped over 2,000 steps; the test stops when the load has
    fallen below 70 % of its peak (Figures 4.8 and 4.10 follow the post-peak down to 70 %),
    30 % for three-point bending with a rebar, whose load reloads after the falls the rebar
    bridges (in jaxdem's runs those fell to 48–57 % of their peak, the collapses to 28 % or
    less: docs/bending.md); stripes and supports have the particles' friction μ_w = 0.5
    (Table 4.1's μ; the thesis does not state it), so that the beam does not drift sideways
    on them.

    Args:
        kind: '3pb-rebar', '4pb-notched' or '4pb'.

    Returns:
        The :class:`~jaxdem.labtests.loading.Loading`.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    stop = REBAR_STOP_FRACTION if kind == "3pb-rebar" else 0.7
    return Loading(velocity=0.04, ramp_steps=2000, stop_fraction=stop, max_steps=1_000_000,
                   wall_friction=0.5)


def shared_default_loading(kinds) -> Loading:
    """The default loading (:func:`default_loading`) that every one of ``kinds`` has.

    Raises:
        ValueError: where their defaults differ (stop_fraction 0.3 for 3pb-rebar, 0.7 for
            the four-point kinds).
    """
    loadings = {default_loading(k) for k in kinds}
    if len(loadings) > 1:
        stops = " and ".join(f"{v:g}" for v in sorted({x.stop_fraction for x in loadings}))
        raise ValueError(f"kinds {', '.join(kinds)} have different default loadings "
                         f"(stop_fraction {stops} of the peak; 0.3 for 3pb-rebar, whose "
                         f"load reloads after the falls its rebar bridges)")
    return loadings.pop()


@dataclasses.dataclass(frozen=True)
class BeamGeometry:
    """A beam's geometry (SI): bounding box ``lo``, ``hi`` [2], ``centre`` [2], ``length`` L,
    ``depth`` D, ``thickness`` B (1 m in 2D), ``span`` S, the stripes' widths
    (``load_width`` w, ``support_width``), ``notch_depth`` a, ``mean_diameter`` d̄ of the
    particles; and the walls: ``wall_x`` [k] centre, ``wall_y`` [k] face (where it first
    touches a particle), ``wall_up`` [k] +1 a bottom wall (normal up), −1 a top wall,
    ``wall_half`` [k] half widths. Wall 0 is the moving load stripe."""

    dim: int
    kind: str
    lo: np.ndarray
    hi: np.ndarray
    centre: np.ndarray
    length: float
    depth: float
    thickness: float
    span: float
    load_width: float
    support_width: float
    notch_depth: float
    mean_diameter: float
    wall_x: np.ndarray
    wall_y: np.ndarray
    wall_up: np.ndarray
    wall_half: np.ndarray


def face_height(a: Assembly, x: float, half: float, up: float,
                default: float | None = None) -> float:
    """Where a flat stripe of half width ``half`` centred at ``x`` first touches the beam.

    Args:
        a: the beam.
        x: the stripe's centre [m].
        half: its half width [m].
        up: +1 a bottom stripe (touching from below), −1 a top stripe.
        default: returned when no particle lies within its reach (None: refused).

    Returns:
        The stripe's height y [m]: the lowest particle bottom (``up`` +1) or the highest
        particle top (−1) over the particles within its reach (its rounded ends included).

    Raises:
        ValueError: no particle lies within the stripe's reach.
    """
    e = np.maximum(np.abs(a.position[:, 0] - x) - half, 0.0)
    reach = e < a.radius
    if not reach.any():
        if default is not None:
            return float(default)
        raise ValueError(f"specimen: no particle under the stripe at x = {x * 1e3:.4g} mm")
    h = np.sqrt(a.radius[reach] ** 2 - e[reach] ** 2)
    y = a.position[reach, 1]
    return float((y - h).min()) if up > 0 else float((y + h).max())


FACES = ("top", "bottom")


def notch_crossings(a: Assembly, x: float, depth: float, faces: tuple[str, ...] = FACES
                    ) -> np.ndarray:
    """The bonds that cross the notches of depth ``depth`` on the line x = ``x``.

    Args:
        a: the beam (2D; 3D: the notches are through the thickness, only x and y count).
        x: the notches' line [m].
        depth: a [m]: the top notch spans y ∈ [hi − a, hi], the bottom one [lo, lo + a].
        faces: the faces notched, 'top' and/or 'bottom' (default both: Section 4.5.1's double
            notch; ('bottom',): Appendix A's single notch or initial crack).

    Returns:
        [m] bool: bonds whose centre-to-centre segment crosses a notch.
    """
    if not faces or any(f not in FACES for f in faces):
        raise ValueError(f"faces must be a non-empty subset of {FACES}, got {faces!r}")
    lo, hi = a.bounds()
    if depth <= 0 or a.n_bonds == 0:
        return np.zeros(a.n_bonds, bool)
    p, q = a.position[a.bonds[:, 0]], a.position[a.bonds[:, 1]]
    dx = q[:, 0] - p[:, 0]
    across = (np.minimum(p[:, 0], q[:, 0]) < x) & (np.maximum(p[:, 0], q[:, 0]) >= x)
    t = np.where(across, (x - p[:, 0]) / np.where(dx != 0, dx, 1.0), 0.0)
    y = p[:, 1] + t * (q[:, 1] - p[:, 1])
    top = (y >= hi[1] - depth) if "top" in faces else np.zeros(a.n_bonds, bool)
    bottom = (y <= lo[1] + depth) if "bottom" in faces else np.zeros(a.n_bonds, bool)
    return across & (top | bottom)


def cut_notches(a: Assembly, depth: float, x: float | None = None, width: float = 0.0,
                faces: tuple[str, ...] = FACES) -> Assembly:
    """A beam with two notches of depth a on the line x = ``x`` (Section 4.5.1's double notch
    whose ligament D − 2a is Eq. 32's), one from the top face and one from the bottom; or
    one notch, from the face ``faces`` names (Appendix A's bottom notch and initial crack).

    Args:
        a: the beam (2D; or 3D, the notches then through the thickness along z, as Appendix
            A's centre notch).
        depth: a [m], less than D/2 (two notches) or D (one).
        x: the notches' line [m] (default the centre of the bounding box).
        width: the notches' width [m]; 0 (default): the bonds crossing them are removed and
            the particles kept (a notch of no width, as Appendix A cuts its w = 0 notch);
            > 0: the particles whose disk reaches into the slot are removed too.
        faces: the faces notched (:func:`notch_crossings`).

    Returns:
        The notched :class:`~jaxdem.specimens.assembly.Assembly` (``info``: ``notch_depth_m``,
        ``notch_width_m``, ``notch_x_m``, ``notch_bonds_removed``,
        ``notch_particles_removed``).
    """
    lo, hi = a.bounds()
    reach = float(hi[1] - lo[1]) / (2.0 if len(set(faces)) == 2 else 1.0)
    check_range("notch depth [m]", depth, 0.0, reach, low_open=True, high_open=True)
    check_range("notch width [m]", width, 0.0, float(hi[0] - lo[0]), high_open=True)
    xn = 0.5 * float(lo[0] + hi[0]) if x is None else float(x)
    keep = np.ones(a.n_particles, bool)
    if width > 0:
        near = np.abs(a.position[:, 0] - xn) < 0.5 * width + a.radius
        deep = np.zeros(a.n_particles, bool)
        if "bottom" in faces:
            deep |= a.position[:, 1] - a.radius < lo[1] + depth
        if "top" in faces:
            deep |= a.position[:, 1] + a.radius > hi[1] - depth
        keep = ~(near & deep)
    cut = notch_crossings(a, xn, depth, faces)
    b = Assembly(a.position, a.radius, a.bonds[~cut], a.density, dict(a.info))
    b = b.subset(keep)
    b.info.update(notch_depth_m=float(depth), notch_width_m=float(width), notch_x_m=xn,
                  notch_faces=",".join(faces),
                  notch_bonds_removed=int(cut.sum()),
                  notch_particles_removed=int((~keep).sum()))
    return b


def notch_line(a: Assembly) -> float:
    """The notches' line x [m]: where :func:`cut_notches` cut them (``info['notch_x_m']``),
    else the centre of the bounding box."""
    if "notch_x_m" in a.info:
        return float(a.info["notch_x_m"])
    lo, hi = a.bounds()
    return 0.5 * float(lo[0] + hi[0])


def rebar_mask(a: Assembly, lo_y: float, thickness: float) -> np.ndarray:
    """The rebar of a three-point bending beam (MODEL.md §14.6's recommendation): the bonds
    among the particles whose centres lie within ``thickness`` of the bottom face.

    Args:
        a: the beam.
        lo_y: the bottom face [m].
        thickness: the layer's thickness [m] (one mean particle diameter).

    Returns:
        [m] bool over the bonds.
    """
    layer = a.position[:, 1] <= lo_y + thickness
    return layer[a.bonds[:, 0]] & layer[a.bonds[:, 1]]


def zone_mask(a: Assembly, g: BeamGeometry, walls: tuple[int, ...], depth: float
              ) -> np.ndarray:
    """The elastic zones next to load stripes: the bonds between particles whose centres lie
    within one mean diameter of a stripe's x-extent and within ``depth`` of its face.

    Args:
        a: the beam.
        g: its geometry.
        walls: the indices of the stripes (into ``g.wall_*``).
        depth: how deep the zone reaches into the beam [m].

    Returns:
        [m] bool over the bonds.
    """
    x, y = a.position[:, 0], a.position[:, 1]
    inside = np.zeros(a.n_particles, bool)
    for k in walls:
        across = np.abs(x - g.wall_x[k]) <= g.wall_half[k] + g.mean_diameter
        below = np.abs(y - g.wall_y[k]) <= depth
        inside |= across & below
    return inside[a.bonds[:, 0]] & inside[a.bonds[:, 1]]


def spans_supports(a: Assembly, mask: np.ndarray, x_left: float, x_right: float) -> bool:
    """Whether the bonds of ``mask`` join a particle left of ``x_left`` to one right of
    ``x_right`` (a rebar that carries tension from support to support).

    Args:
        a: the beam.
        mask: [m] bool, the rebar bonds.
        x_left, x_right: the supports' centres [m].

    Returns:
        True when one connected piece of the masked bonds reaches past both.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    b = a.bonds[mask]
    if len(b) == 0:
        return False
    n = a.n_particles
    graph = coo_matrix((np.ones(len(b)), (b[:, 0], b[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    used = np.zeros(n, bool)
    used[b.ravel()] = True
    left = set(label[used & (a.position[:, 0] <= x_left)])
    right = set(label[used & (a.position[:, 0] >= x_right)])
    return bool(left & right)


REBAR_STEP = 0.25  # [mean diameters] the rebar layer thickens by this until it spans
REBAR_MAX = 3.0  # [mean diameters] ... up to this


def rebar(a: Assembly, g: BeamGeometry, thickness: float | None = None
          ) -> tuple[np.ndarray, float, bool]:
    """The rebar of a three-point bending beam: :func:`rebar_mask` of the bottom layer one
    mean particle diameter thick (MODEL.md §14.6's recommendation), thickened by a quarter
    diameter at a time, up to three, until its bonds join the two supports
    (:func:`spans_supports`): in a random packing the bottom row's particles seldom touch
    one another, so the bonds among the particles of one diameter leave gaps along the beam
    (measured on the shipped rectangles: docs/bending.md), and a rebar with a gap carries no
    tension from support to support.

    Args:
        a: the beam.
        g: its geometry (three-point bending: walls 1 and 2 are the supports).
        thickness: [m] a fixed layer thickness (no thickening).

    Returns:
        (mask [m] bool, the layer's thickness [m], whether it spans the supports).
    """
    xl, xr = float(g.wall_x[1]), float(g.wall_x[2])
    lo_y = float(g.lo[1])
    if thickness is not None:
        mask = rebar_mask(a, lo_y, thickness)
        return mask, float(thickness), spans_supports(a, mask, xl, xr)
    for k in range(int(round((REBAR_MAX - 1.0) / REBAR_STEP)) + 1):
        t = (1.0 + k * REBAR_STEP) * g.mean_diameter
        mask = rebar_mask(a, lo_y, t)
        if spans_supports(a, mask, xl, xr):
            return mask, t, True
    return rebar_mask(a, lo_y, g.mean_diameter), g.mean_diameter, False


def nominal_strength(kind: str, load: float, depth: float, notch_depth: float = 0.0,
                     thickness: float = 1.0) -> float:
    """The nominal strength of a bending test [Pa].

    Args:
        kind: '3pb-rebar', '4pb-notched' or '4pb'.
        load: P [N; 2D N/m, then ``thickness`` 1].
        depth: D [m].
        notch_depth: a [m] (four-point bending; 0 intact).
        thickness: B [m] (1 in 2D).

    Returns:
        Eq. 31 σ_n = P/(2BD) (three-point bending, P = P_u at the peak) or Eq. 32
        σ_FPB = P/(B(D − 2a)) (four-point bending; B = 1 as Eq. 32 prints it in 2D).
    """
    if kind == "3pb-rebar":
        return load / (2.0 * thickness * depth)
    return load / (thickness * (depth - 2.0 * notch_depth))


def default_width(depth: float, mean_diameter: float) -> float:
    """A narrow stripe's width [m] when none is given: D/10, at least two mean particle
    diameters (the thesis' "relatively small width" is not given as a number)."""
    return max(0.1 * depth, 2.0 * mean_diameter)


def default_length(kind: str, depth: float, span: float, load_width: float,
                   support_width: float, mean_diameter: float = 2.46e-3,
                   overhang: float | None = None) -> float:
    """The length [m] of a beam made for a bending test (the thesis' figures are not in
    the text): three-point bending, the span plus each support's width and two mean
    diameters beyond each support's centre, L = S + w_s + 4d̄; four-point bending, the
    inner stripes, half a depth beyond each, then the outer support and the overhang o
    beyond it (None: one mean diameter), L = S + w + D + 2 w_s + 2o."""
    if kind == "3pb-rebar":
        return span + support_width + 4.0 * mean_diameter
    o = mean_diameter if overhang is None else overhang
    return span + load_width + depth + 2.0 * support_width + 2.0 * o


def wall_layout(kind: str, xc: float, length: float, span: float, load_width: float,
                support_width: float, mean_diameter: float, outer_supports: bool = True,
                overhang: float | None = None) -> list[tuple[float, float, float]]:
    """The stripes and supports of a bending test along the beam, the moving load stripe
    first.

    Args:
        kind: '3pb-rebar', '4pb-notched' or '4pb'.
        xc: the beam's centre [m].
        length: L [m].
        span: S [m].
        load_width: w [m].
        support_width: [m].
        mean_diameter: d̄ [m].
        outer_supports: 4PB's bottom-left and top-right supports.
        overhang: o [m] of beam beyond each 4PB outer support's outer edge (None: d̄).

    Returns:
        [(x centre [m], up: +1 bottom / −1 top, half width [m])]: 3PB the top stripe at x_c
        and the supports at x_c ∓ S/2; 4PB the top inner stripe at x_c − S/2, the bottom
        inner support at x_c + S/2, then the bottom-left and top-right outer supports.
    """
    w, ws = 0.5 * load_width, 0.5 * support_width
    if kind == "3pb-rebar":
        return [(xc, -1.0, w), (xc - 0.5 * span, 1.0, ws), (xc + 0.5 * span, 1.0, ws)]
    walls = [(xc - 0.5 * span, -1.0, w), (xc + 0.5 * span, 1.0, w)]
    if outer_supports:
        xo = 0.5 * length - (mean_diameter if overhang is None else overhang) - ws
        walls += [(xc - xo, 1.0, ws), (xc + xo, -1.0, ws)]
    return walls


def layout_problem(walls: list[tuple[float, float, float]], x_lo: float, x_hi: float
                   ) -> str | None:
    """Why a wall layout (:func:`wall_layout`) does not fit a beam from ``x_lo`` to ``x_hi``
    [m]: a stripe past an end, two stripes on one face overlapping, a 4PB outer support
    inside the inner stripes; or None."""
    x = np.array([v[0] for v in walls])
    up = np.array([v[1] for v in walls])
    half = np.array([v[2] for v in walls])
    left, right = x - half, x + half
    tol = 1e-9  # [m] rounding
    if left.min() < x_lo - tol or right.max() > x_hi + tol:
        k = int(np.argmax((left < x_lo - tol) | (right > x_hi + tol)))
        return (f"a stripe ({left[k] * 1e3:.2f} to {right[k] * 1e3:.2f} mm) reaches past the "
                f"beam's ends ({x_lo * 1e3:.2f} to {x_hi * 1e3:.2f} mm): a longer beam or a "
                f"shorter span")
    for side in (-1.0, 1.0):
        on = np.flatnonzero(up == side)
        order = on[np.argsort(x[on])]
        if np.any(left[order[1:]] <= right[order[:-1]]):
            return "two stripes on one face overlap: a longer beam, a longer span or " \
                   "narrower stripes"
    if len(walls) == 4 and not (x[2] + half[2] < x[0] - half[0] and
                                x[3] - half[3] > x[1] + half[1]):
        return "the outer supports reach inside the inner stripes: a longer beam"
    return None


def friction_gap_problem(walls: list[tuple[float, float, float]], depth: float,
                         friction: float) -> str | None:
    """Why one stripe on top and one below (4PB without its outer supports) cannot hold a
    rigid beam: their equal and opposite loads P, a gap g [m] apart along x at the least,
    make a couple P g that only the stripes' friction forces, at most μ_w P each and a
    depth D apart, can balance: the beam turns unless g ≤ μ_w D (rigid-body statics).

    Args:
        walls: [(x centre [m], up: +1 bottom / −1 top, half width [m])].
        depth: D [m].
        friction: μ_w of the stripes.

    Returns:
        The reason, or None (also for any other layout).
    """
    if len(walls) != 2 or walls[0][1] == walls[1][1]:  # not one on each face
        return None
    (x1, _, h1), (x2, _, h2) = walls
    gap = abs(x2 - x1) - h1 - h2
    reach = friction * depth
    if gap <= reach + 1e-9:
        return None
    return (f"without the outer supports the stripes' friction holds the beam only if their "
            f"gap g = S - w is at most mu_w D ({gap * 1e3:.4g} mm > {friction:.3g} x "
            f"{depth * 1e3:.4g} mm = {reach * 1e3:.4g} mm): stripes at least "
            f"{(gap - reach) * 1e3:.4g} mm wider, a shorter span, or the outer supports")


def _real(setup: Setup) -> Assembly:
    a = setup.specimen
    if setup.ghosts:
        a = a.subset(np.arange(a.n_particles) < a.n_particles - setup.ghosts)
    return a




def lost_without_fracture(load: np.ndarray, n_broken: int, ligament: float,
                          mean_diameter: float, fraction: float) -> bool:
    """Whether a run ended with its load below half of ``fraction`` of the peak while fewer
    bonds broke than half a crack across the beam's ligament would break (one bond per mean
    particle diameter along a straight path: ligament/d̄): the beam gave way on its stripes
    (slid or turned), and its peak is no strength of the material.

    Args:
        load: [records] P [N/m].
        n_broken: bonds broken by the end.
        ligament: [m] the depth a crack must cross (D; D − 2a for notched beams).
        mean_diameter: d̄ [m] of the particles.
        fraction: the stop rule's fraction of the peak.
    """
    load = np.asarray(load, float)
    load = load[np.isfinite(load)]
    if not len(load) or load.max() <= 0.0:
        return False
    return bool(load[-1] < 0.5 * fraction * load.max() and
                n_broken < 0.5 * ligament / mean_diameter)


def stop_condition(test: Bending, g: BeamGeometry, fraction: float, n_bonds: int,
                   persist: int = 3, window: float = POST_PEAK_WINDOW):
    """Past the peak: the load has stayed below ``fraction`` of its peak for ``persist``
    records and over a further deflection of at least ``window`` × the deflection at the
    peak, with at least 1 % of the bonds and 20 broken; or, whatever broke, below half of
    ``fraction`` over the same records and deflection (the Brazilian test's rule,
    :func:`jaxdem.labtests.brazilian.stop_condition`, on the load stripe)."""
    least = max(20, int(0.01 * n_bonds))

    def cond(rec: dict) -> bool:
        c = test.curves(rec, g)
        return post_peak(c["load"], c["deflection"], int(rec["bond_counts"][-1, 2]), least,
                         fraction, persist, window)

    return cond


@dataclasses.dataclass(frozen=True)
class Bending:
    """A bending test of Chapter IV (2D): three-point bending with a rebar, notched or
    intact four-point bending (see the module's docstring).

    Args:
        kind: '3pb-rebar', '4pb-notched' or '4pb'.
        span: S [m]: 3PB the distance between the supports; 4PB between the centres of the
            inner load stripe and the inner support. None: 3PB S = 2λD (``lam``, default
            0.8), 4PB S = D (D/S = 1), notched 4PB S = 0.375 D (the 60/160 mm example).
        load_width: w [m] of the load stripe (4PB: of the inner stripe and support). None:
            3PB and notched 4PB :func:`default_width`, intact 4PB 20 mm.
        notch_depth: a [m] of a notched beam (None: D/6); the specimen must already be cut
            (:func:`cut_notches`; :func:`bending` cuts it).
        support_width: [m] of the supports (4PB: of the outer ones). None:
            :func:`default_width`.
        lam: λ = S/(2D) of three-point bending (instead of ``span``).
        outer_supports: 4PB: the bottom-left and top-right supports that hold the beam's
            rotation (False: the variant without them, Section 4.5.2).
        outer_overhang: o [m] of beam beyond each 4PB outer support's outer edge (None:
            one mean particle diameter; the thesis' Figure 4.17 is not in the text).
        rebar_thickness: [m] of the 3PB rebar layer (None: one mean particle diameter,
            thickened until it spans the supports, :func:`rebar`).
        elastic_depth: [m] how deep the notched beam's elastic zones reach below the inner
            stripes' faces (None: w + one mean diameter).
    """

    kind: str = "3pb-rebar"
    span: float | None = None
    load_width: float | None = None
    notch_depth: float | None = None
    support_width: float | None = None
    lam: float | None = None
    outer_supports: bool = True
    rebar_thickness: float | None = None
    elastic_depth: float | None = None
    outer_overhang: float | None = None
    velocity_attr = "load_velocity_m_s"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        for name in ("span", "load_width", "notch_depth", "support_width", "rebar_thickness",
                     "elastic_depth", "outer_overhang"):
            v = getattr(self, name)
            if v is not None:
                check_range(f"{name} [m]", v, 0.0, 100.0, low_open=True)
        if self.lam is not None:
            check_range("lambda", self.lam, 0.0, 100.0, low_open=True)
            if self.kind != "3pb-rebar":
                raise ValueError("lam (lambda = S/(2D)) applies only to kind '3pb-rebar'")
            if self.span is not None:
                raise ValueError("give span or lam, not both")
        if self.notch_depth is not None and self.kind != "4pb-notched":
            raise ValueError("notch_depth applies only to kind '4pb-notched'")
        if not self.outer_supports and self.kind == "3pb-rebar":
            raise ValueError("outer_supports applies only to four-point bending")
        if self.outer_overhang is not None and (self.kind == "3pb-rebar" or
                                                not self.outer_supports):
            raise ValueError("outer_overhang applies only to four-point bending with its "
                             "outer supports")
        if self.rebar_thickness is not None and self.kind != "3pb-rebar":
            raise ValueError("rebar_thickness applies only to kind '3pb-rebar'")
        if self.elastic_depth is not None and self.kind != "4pb-notched":
            raise ValueError("elastic_depth applies only to kind '4pb-notched'")

    @property
    def name(self) -> str:
        return {"3pb-rebar": "three-point bending (rebar)",
                "4pb-notched": "notched four-point bending",
                "4pb": "four-point bending"}[self.kind]

    def default_loading(self) -> Loading:
        return default_loading(self.kind)

    def check(self, setup: Setup) -> None:
        """Refuse a 3D specimen, a failed genesis, stripes that do not fit on the beam,
        overlap or cannot hold it (:func:`friction_gap_problem`), a notch of a notched beam
        that still has bonds across it."""
        a = _real(setup)
        if a.dim != 2:
            raise ValueError("specimen: the bending tests are 2D (a beam along x, depth "
                             "along y)")
        if a.info.get("equilibrium_reached", 1) in (0, False):
            raise ValueError("specimen: its genesis did not reach equilibrium "
                             "(equilibrium_reached = 0); make the beam again")
        g = self.geometry(setup)
        walls = list(zip(g.wall_x, g.wall_up, g.wall_half, strict=True))
        why = layout_problem(walls, float(g.lo[0]), float(g.hi[0])) or \
            friction_gap_problem(walls, g.depth, loading_of(self, setup).wall_friction)
        if why:
            raise ValueError(f"specimen: {why}")
        for x, u, h in zip(g.wall_x, g.wall_up, g.wall_half, strict=True):
            face_height(a, float(x), float(h), float(u))  # refuses a stripe on no particle
        if self.kind == "4pb-notched":
            crossing = int(notch_crossings(a, notch_line(a), g.notch_depth).sum())
            if crossing:
                raise ValueError(f"specimen: {crossing} bonds cross the notches of depth "
                                 f"{g.notch_depth * 1e3:.4g} mm; cut them first "
                                 f"(cut_notches; bending() does)")
            if 2 * g.notch_depth >= g.depth:
                raise ValueError("notch_depth: the two notches must leave a ligament "
                                 "(a < D/2)")

    def geometry(self, setup: Setup) -> BeamGeometry:
        a = _real(setup)
        lo, hi = a.bounds()
        c = 0.5 * (lo + hi)
        length, depth = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        dbar = 2.0 * float(a.radius.mean())
        if self.span is not None:
            span = self.span
        elif self.kind == "3pb-rebar":
            span = 2.0 * (LAMBDA_3PB if self.lam is None else self.lam) * depth
        else:
            span = (SPAN_4PB if self.kind == "4pb" else SPAN_4PB_NOTCHED) * depth
        narrow = default_width(depth, dbar)
        w = self.load_width if self.load_width is not None else \
            (WIDTH_4PB if self.kind == "4pb" else narrow)
        ws = self.support_width if self.support_width is not None else narrow
        a_n = 0.0
        if self.kind == "4pb-notched":
            a_n = self.notch_depth if self.notch_depth is not None else NOTCH_FRACTION * depth
        walls = wall_layout(self.kind, float(c[0]), length, span, w, ws, dbar,
                            self.outer_supports, self.outer_overhang)
        wx = np.array([v[0] for v in walls])
        up = np.array([v[1] for v in walls])
        half = np.array([v[2] for v in walls])
        wy = np.array([face_height(a, x, h, u, default=lo[1] if u > 0 else hi[1])
                       for x, u, h in walls])
        return BeamGeometry(2, self.kind, lo, hi, c, length, depth, 1.0, float(span),
                            float(w), float(ws), float(a_n), dbar, wx, wy, up, half)

    def stages(self, setup: Setup) -> tuple[str, ...]:
        return ("load",)

    def unbreakable(self, setup: Setup, g: BeamGeometry) -> np.ndarray:
        """[m] bool over the set-up's bonds: the 3PB rebar (:func:`rebar`) or the
        notched beam's elastic zones next to its inner stripe and support
        (:func:`zone_mask`); none for the intact 4PB."""
        a = setup.specimen
        if self.kind == "3pb-rebar":
            mask = rebar(a, g, self.rebar_thickness)[0]
        elif self.kind == "4pb-notched":
            depth = g.load_width + g.mean_diameter if self.elastic_depth is None \
                else self.elastic_depth
            mask = zone_mask(a, g, (0, 1), depth)
        else:
            mask = np.zeros(a.n_bonds, bool)
        if setup.ghosts:
            real = np.arange(a.n_particles) < a.n_particles - setup.ghosts
            mask &= real[a.bonds[:, 0]]
        return mask

    def stage(self, setup: Setup, geo: BeamGeometry, name: str, dt: float | None) -> Stage:
        """The load stripe (wall 0) moves down at the loading speed, ramped; the supports
        are held; all have the loading's wall friction. With ``Loading.rigid_restraint``
        the beam's rigid motion along x is removed after every step."""
        loading = loading_of(self, setup)
        v = loading.velocity
        mu = loading.wall_friction
        walls = []
        for k in range(len(geo.wall_x)):
            vel = (0.0, -v) if k == 0 else (0.0, 0.0)
            walls.append(Wall.plane((float(geo.wall_x[k]), float(geo.wall_y[k])),
                                    (0.0, float(geo.wall_up[k])), velocity=vel,
                                    half_extent=float(geo.wall_half[k]), friction=mu))
        restrain = ((0,), False) if loading.rigid_restraint else ((), False)
        return Stage(name, tuple(walls), RECORDS, restrain=restrain,
                     unbreakable=self.unbreakable(setup, geo))

    def seated(self, geo: BeamGeometry, state) -> BeamGeometry:
        return geo

    def stop(self, setup: Setup, geo: BeamGeometry):
        loading = loading_of(self, setup)
        return stop_condition(self, geo, loading.stop_fraction,
                              setup.specimen.n_bonds - setup.padded_bonds)

    def curves(self, rec: dict, geo: BeamGeometry) -> dict[str, np.ndarray]:
        """The load P on the moving stripe [N/m], its deflection (travel down from the start)
        [m], the supports' total reaction [N/m] and the nominal stress [Pa] (Eq. 31 or 32)."""
        load = np.asarray(rec["wall_load"][:, 0], float)
        return {"load": load,
                "deflection": geo.wall_y[0] - np.asarray(rec["wall_position"][:, 0, 1], float),
                "reaction": np.asarray(rec["wall_load"][:, 1:], float).sum(1),
                "nominal_stress": nominal_strength(self.kind, load, geo.depth,
                                                   geo.notch_depth, geo.thickness)}

    def peak_curve(self, c: dict) -> np.ndarray:
        """The load P [N/m], whose largest record is the peak (``peak_index``)."""
        return c["load"]

    def work(self, c: dict, geo: BeamGeometry) -> np.ndarray:
        """∫P d(deflection) [J/m]: the load stripe's work on the beam (the supports are
        held and do none)."""
        return cumulative_work(c["load"], c["deflection"])

    def variables(self, c: dict, geo: BeamGeometry) -> dict[str, tuple]:
        eq = "P/(2BD), Eq. 31" if self.kind == "3pb-rebar" else "P/(D - 2a), Eq. 32"
        return {
            "load": ("record", c["load"], {"units": "N/m",
                                           "long_name": "load P on the moving stripe"}),
            "deflection": ("record", c["deflection"],
                           {"units": "m", "long_name": "travel of the load stripe"}),
            "reaction": ("record", c["reaction"],
                         {"units": "N/m", "long_name": "total load on the held supports"}),
            "nominal_stress": ("record", c["nominal_stress"], {"units": "Pa",
                                                               "long_name": eq}),
        }

    def readouts(self, c: dict, rec: dict, catalog: dict, geo: BeamGeometry,
                 setup: Setup) -> dict:
        """The peak (load, deflection, nominal strength Eq. 31/32), the tensile and shear
        micro-cracks at the peak and at the end, whether the beam lost its load without
        fracture (:func:`lost_without_fracture`), the unbreakable bonds (rebar or elastic
        zones; whether the rebar spans the supports), the geometry and the walls."""
        load = c["load"]
        k = int(np.argmax(load)) if len(load) else 0
        w = self.work(c, geo)
        ke = np.asarray(rec["kinetic_energy"], float)
        step_k = int(rec["step"][k]) if len(load) else 0
        mode = np.asarray(catalog["mode"])
        at_peak = np.asarray(catalog["step"]) <= step_k
        mask = self.unbreakable(setup, geo)
        out = dict(
            kind=self.kind, peak_index=k, peak_load_n_per_m=float(load[k]),
            deflection_at_peak_m=float(c["deflection"][k]),
            nominal_strength_pa=float(c["nominal_stress"][k]),
            nominal_strength_formula="P_u/(2BD) (Eq. 31)" if self.kind == "3pb-rebar"
            else "P/(D - 2a) (Eq. 32)",
            n_tensile_at_peak=int(np.sum(at_peak & (mode == 1))),
            n_shear_at_peak=int(np.sum(at_peak & (mode == 2))),
            n_tensile=int(np.sum(mode == 1)), n_shear=int(np.sum(mode == 2)),
            load_lost_without_fracture=int(lost_without_fracture(
                load, len(mode), geo.depth - 2.0 * geo.notch_depth, geo.mean_diameter,
                loading_of(self, setup).stop_fraction)),
            kinetic_energy_fraction_at_peak=float(ke[k] / w[k]) if w[k] > 0 else math.nan,
            loading_wall_speed_m_s=loading_of(self, setup).velocity,
            length_m=geo.length, depth_m=geo.depth, thickness_m=geo.thickness,
            span_m=geo.span, span_depth_ratio=geo.span / (2.0 * geo.depth),
            load_width_m=geo.load_width, support_width_m=geo.support_width,
            notch_depth_m=geo.notch_depth, outer_supports=int(self.outer_supports),
            # read off the bottom-left outer support as placed (wall_layout), else NaN
            outer_overhang_m=float(geo.wall_x[2] - geo.wall_half[2] - geo.lo[0])
            if len(geo.wall_x) == 4 else math.nan,
            mean_diameter_m=geo.mean_diameter,
            n_unbreakable_bonds=int(mask.sum()),
            wall_x_m=[float(v) for v in geo.wall_x], wall_y_m=[float(v) for v in geo.wall_y],
            wall_up=[int(v) for v in geo.wall_up],
            wall_half_width_m=[float(v) for v in geo.wall_half])
        if self.kind == "3pb-rebar":
            _, t, spans = rebar(_real(setup), geo, self.rebar_thickness)
            out.update(rebar_thickness_m=t, rebar_spans_supports=int(spans))
        return out


def bending(a: Assembly, kind: str = "3pb-rebar", span: float | None = None,
            lam: float | None = None, load_width: float | None = None,
            notch_depth: float | None = None, notch_width: float = 0.0,
            support_width: float | None = None, outer_supports: bool = True,
            outer_overhang: float | None = None,
            beta: float = math.inf, material=None, strengths=None, seed: int = 0,
            loading=None, dt: float | None = None, dtype=jnp.float64, progress: bool = False,
            softening: bool | None = None, save_state=None, from_state=None, watch=None):
    """A bending test of beam ``a`` (2D, along x): ``run_test(Bending(...), Setup(...))``,
    a notched beam first cut (:func:`cut_notches`).

    Args:
        a: the beam (e.g. ``jaxdem genesis --dim 2 --width-mm L --height-mm D``).
        kind: '3pb-rebar', '4pb-notched' or '4pb'.
        span: S [m] (see :class:`Bending`).
        lam: λ = S/(2D) of three-point bending (default 0.8 when no span).
        load_width: w [m] of the load stripe.
        notch_depth: a [m] (4pb-notched; default D/6).
        notch_width: [m] (4pb-notched; 0: the bonds crossing the notches removed).
        support_width: [m].
        outer_supports: 4PB with its bottom-left and top-right supports.
        outer_overhang: [m] of beam beyond each 4PB outer support (None: d̄).
        beta: softening coefficient β.
        material: micro-parameters (default :func:`chapter4_material` of β).
        strengths: (normal, shear) bond strength laws (default :func:`chapter4_strengths`).
        seed: seed of the per-bond strength draws.
        loading: default :func:`default_loading`.
        dt: time step [s].
        dtype: float64 or float32.
        progress: show a progress bar.
        softening: compile the softening branch even for β = ∞.
        save_state, from_state, watch: as :func:`jaxdem.labtests.runner.run_test`.

    Returns:
        The result Dataset: ``load`` P (N/m), ``deflection`` (m), ``reaction`` (N/m),
        ``nominal_stress`` (Pa, Eq. 31 or 32), the bond counts over ``record``, the crack
        catalog over ``crack``; attributes ``nominal_strength_pa``, ``peak_load_n_per_m``,
        ``n_tensile_at_peak``, ``n_shear_at_peak``, ``n_unbreakable_bonds`` and the rest of
        :meth:`Bending.readouts` and :func:`jaxdem.labtests.result.result_dataset`.
    """
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    test = Bending(kind, span=span, load_width=load_width, notch_depth=notch_depth,
                   support_width=support_width, lam=lam, outer_supports=outer_supports,
                   outer_overhang=outer_overhang)
    if kind == "4pb-notched":
        lo, hi = a.bounds()
        depth = notch_depth if notch_depth is not None else \
            NOTCH_FRACTION * float(hi[1] - lo[1])
        a = cut_notches(a, depth, width=notch_width)
        test = dataclasses.replace(test, notch_depth=depth)
    elif notch_width:
        raise ValueError("notch_width applies only to kind '4pb-notched'")
    setup = Setup(a, beta=beta, material=chapter4_material(beta) if material is None
                  else material, strengths=chapter4_strengths(beta) if strengths is None
                  else strengths, seed=seed, loading=loading, dtype=str(jnp.dtype(dtype)),
                  dt=dt, softening=softening)
    return run_test(test, setup, progress=progress, save_state=save_state,
                    from_state=from_state, watch=watch)
