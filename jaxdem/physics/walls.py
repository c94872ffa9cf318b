"""Rigid walls: planes (lines in 2D), finite strips/segments, and circles/cylinders.

A wall acts on particles through the point-contact law of Eqs. 2–3 with its own stiffness
(a factor times the particle's contact with its twin) and friction. Each wall moves with a
prescribed velocity ramped to a terminal value (as the thesis loads its platens), or is held by
a servo on a target normal force (confinement). The contact force and moment on every wall are
accumulated so a test can read its load.

Sign conventions: a plane's ``normal`` points into the particles' side; the compressive load
on a wall is ``P = −F_wall · normal`` (positive when particles push on it).
"""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxdem.common.struct import pytree
from jaxdem.common.validation import check_range
from jaxdem.physics.contacts import flag_deep, point_contact, slip_loss
from jaxdem.physics.geometry import (
    Vec,
    comps,
    cross_rf,
    cross_wr,
    normal_cross,
    shear_vector,
    stack,
    tangential,
    vadd,
    vdot,
    vnorm,
    vscale,
    vsub,
)

PLANE, CYLINDER = "plane", "cylinder"
VELOCITY, SERVO, BALANCE = "velocity", "servo", "balance"


@dataclasses.dataclass(frozen=True)
class WallSpec:
    """Static description of one wall (part of the compiled configuration).

    ``kind`` 'plane' or 'cylinder'; ``control`` 'velocity', 'servo' or 'balance'; ``finite``
    whether a plane has finite half-extents along its tangents (a segment/strip); ``inside``
    whether the particles are inside a cylinder (confining sleeve) or outside (loading nose,
    support); ``partners`` the walls whose reactions a 'balance' wall's load is held to.
    """

    kind: str = PLANE
    control: str = VELOCITY
    finite: bool = False
    inside: bool = False
    partners: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in (PLANE, CYLINDER):
            raise ValueError(f"wall kind must be 'plane' or 'cylinder', got {self.kind!r}")
        if self.control not in (VELOCITY, SERVO, BALANCE):
            raise ValueError(f"wall control must be 'velocity', 'servo' or 'balance', got "
                             f"{self.control!r}")


@pytree
class WallParams:
    """Traced wall parameters, [w] walls in d dimensions.

    ``normal`` [w, d]: plane normal (into the particles) or 3D cylinder axis; ``tangents``
    [w, d−1, d] plane tangents; ``half_extent`` [w, d−1] half-lengths along them (finite planes);
    ``velocity`` [w, d] terminal velocity; ``target`` [w] servo target load P [N]; ``gain`` [w]
    servo gain [m/(s·N)]; ``vmax`` [w] servo speed limit [m/s]; ``kn_factor`` [w] stiffness
    factor; ``mu`` [w] wall friction; ``tolerance`` [w] a balance wall's relative force
    imbalance allowed, ``rate`` [w] its speed's change per step (a fraction of the terminal
    speed).
    """

    normal: Array
    tangents: Array
    half_extent: Array
    velocity: Array
    target: Array
    gain: Array
    vmax: Array
    kn_factor: Array
    mu: Array
    tolerance: Array
    rate: Array


@pytree
class WallState:
    """``origin`` [w, d] initial reference point; ``disp`` [w, d] displacement since start;
    ``vel`` [w, d]; ``radius`` [w] (cylinders; a servo cylinder changes it);
    ``force`` [w, d] total force of the particles on the wall; ``moment`` about the wall's
    point; ``load`` [w] compressive load P; ``shear`` per wall, the contact shear histories
    of all particles in the tangent basis (a tuple of 1 (2D) or 3 (3D) arrays [n]); ``near``
    the walls' candidate lists (:class:`WallContacts`; None: every particle is tested)."""

    origin: Array
    disp: Array
    vel: Array
    radius: Array
    force: Array
    moment: Array
    load: Array
    shear: Array
    near: WallContacts | None = None


@pytree
class WallContacts:
    """The particles each wall can touch before its next build (a wall's neighbor list):
    ``idx`` [w, K] int32 the particles whose gap to wall k was below the list's skin at the
    build (padded with n), ``count`` [w] how many there were (above K the list is not used),
    ``disp`` [w, d] and ``radius`` [w] the walls' displacement and radius at the build, and
    ``build`` the free-contact list's ``n_builds`` it was made with: the particles' moves are
    measured from that list's build positions (:func:`jaxdem.engine.step.make_rebuild`);
    ``overflow`` set once a build found more than K candidates for some wall (kept until the
    host builds the lists again, larger: :func:`jaxdem.engine.step.fresh_wall_contacts`)."""

    idx: Array
    count: Array
    disp: Array
    radius: Array
    build: Array
    overflow: Array


def _tangents(normal: np.ndarray) -> np.ndarray:
    n = normal / np.linalg.norm(normal)
    if n.shape[0] == 2:
        return np.array([[-n[1], n[0]]])
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return np.stack([t1, np.cross(n, t1)])


@dataclasses.dataclass(frozen=True)
class Wall:
    """A wall as a user describes it (host side, SI units).

    Plane: ``point`` on it and ``normal`` into the particles; ``half_extent`` (None: infinite).
    Cylinder: ``point`` on the axis, ``axis`` (3D), ``radius``, ``inside``.
    ``velocity`` terminal velocity [m/s] (or, for a servo, ``target_load`` [N], ``gain``,
    ``vmax``); ``kn_factor`` stiffness factor, ``friction`` μ_w (frictionless by default, A16).
    ``balance_with`` (walls' indices): the wall moves at its velocity only while its load is
    balanced by theirs (:func:`move_walls`; Section A.5's control), within
    ``balance_tolerance``, its speed changed by ``balance_rate`` per step.
    """

    kind: str
    point: tuple[float, ...]
    normal: tuple[float, ...] | None = None
    half_extent: tuple[float, ...] | None = None
    radius: float = 0.0
    inside: bool = False
    velocity: tuple[float, ...] | None = None
    servo: bool = False
    target_load: float = 0.0
    gain: float = 0.0
    vmax: float = 1.0
    kn_factor: float = 1.0
    friction: float = 0.0
    balance_with: tuple[int, ...] = ()
    balance_tolerance: float = 0.05
    balance_rate: float = 0.01

    @staticmethod
    def plane(point, normal, velocity=None, half_extent=None, **kw) -> Wall:
        return Wall(PLANE, tuple(point), tuple(normal), None if half_extent is None
                    else tuple(np.atleast_1d(half_extent)), velocity=None if velocity is None
                    else tuple(velocity), **kw)

    @staticmethod
    def cylinder(point, radius, axis=None, inside=False, velocity=None, **kw) -> Wall:
        return Wall(CYLINDER, tuple(point), None if axis is None else tuple(axis),
                    radius=radius, inside=inside, velocity=None if velocity is None
                    else tuple(velocity), **kw)

    def spec(self) -> WallSpec:
        control = SERVO if self.servo else BALANCE if self.balance_with else VELOCITY
        return WallSpec(self.kind, control, self.half_extent is not None, self.inside,
                        tuple(int(j) for j in self.balance_with))


def build_walls(walls: list[Wall], n_particles: int, dim: int, dtype
                ) -> tuple[tuple[WallSpec, ...], WallParams, WallState]:
    """Arrays of a wall list; checks geometry before any compute."""
    w = len(walls)
    normal = np.zeros((w, dim))
    tang = np.zeros((w, dim - 1, dim))
    half = np.full((w, dim - 1), np.inf)
    vel = np.zeros((w, dim))
    origin = np.zeros((w, dim))
    radius = np.zeros((w,))
    target, gain, vmax, knf, mu, tol, rate = (np.zeros((w,)) for _ in range(7))
    for k, wall in enumerate(walls):
        if len(wall.point) != dim:
            raise ValueError(f"wall {k}: point must have {dim} components")
        origin[k] = wall.point
        if wall.kind == PLANE:
            nrm = np.asarray(wall.normal, float)
            if nrm.shape != (dim,) or not np.linalg.norm(nrm) > 0:
                raise ValueError(f"wall {k}: normal must be a non-zero {dim}-vector")
            normal[k] = nrm / np.linalg.norm(nrm)
            tang[k] = _tangents(normal[k])
            if wall.half_extent is not None:
                he = np.broadcast_to(np.asarray(wall.half_extent, float), (dim - 1,))
                if np.any(he <= 0):
                    raise ValueError(f"wall {k}: half_extent must be > 0 m")
                half[k] = he
        else:
            check_range(f"wall {k} radius", wall.radius, 0.0, math.inf, low_open=True)
            radius[k] = wall.radius
            if dim == 3:
                ax = np.asarray(wall.normal if wall.normal is not None else (0, 0, 1.0), float)
                normal[k] = ax / np.linalg.norm(ax)
        if wall.velocity is not None:
            vel[k] = wall.velocity
        check_range(f"wall {k} friction", wall.friction, 0.0, math.inf)
        check_range(f"wall {k} kn_factor", wall.kn_factor, 0.0, math.inf, low_open=True)
        if wall.servo:
            check_range(f"wall {k} servo gain", wall.gain, 0.0, math.inf, low_open=True)
            check_range(f"wall {k} target_load", wall.target_load, 0.0, math.inf)
        if wall.balance_with:
            if wall.servo:
                raise ValueError(f"wall {k}: a servo cannot also be held to a force balance")
            bad = [j for j in wall.balance_with if not 0 <= int(j) < w or int(j) == k]
            if bad:
                raise ValueError(f"wall {k} balance_with: wall indices in [0, {w}) other "
                                 f"than {k}, got {list(wall.balance_with)}")
            if not np.linalg.norm(vel[k]) > 0:
                raise ValueError(f"wall {k}: a force-balance wall needs a non-zero velocity "
                                 f"[m/s]")
            check_range(f"wall {k} balance_tolerance", wall.balance_tolerance, 0.0, 1.0,
                        low_open=True)
            check_range(f"wall {k} balance_rate", wall.balance_rate, 0.0, 1.0, low_open=True)
        target[k], gain[k], vmax[k] = wall.target_load, wall.gain, wall.vmax
        knf[k], mu[k] = wall.kn_factor, wall.friction
        tol[k], rate[k] = wall.balance_tolerance, wall.balance_rate
    f = lambda a: jnp.asarray(a, dtype)  # noqa: E731
    params = WallParams(normal=f(normal), tangents=f(tang), half_extent=f(half),
                        velocity=f(vel), target=f(target), gain=f(gain), vmax=f(vmax),
                        kn_factor=f(knf), mu=f(mu), tolerance=f(tol), rate=f(rate))
    zeros = np.zeros((w, dim))
    state = WallState(origin=f(origin), disp=f(zeros), vel=f(zeros), radius=f(radius),
                      force=f(zeros),
                      moment=f(np.zeros(w) if dim == 2 else np.zeros((w, 3))),
                      load=f(np.zeros(w)),
                      shear=tuple((f(np.zeros(n_particles)),) * (1 if dim == 2 else 3)
                                  for _ in range(w)))
    return tuple(wl.spec() for wl in walls), params, state


def wall_geometry(spec: WallSpec, k: int, wp: WallParams, ws: WallState, x: Vec,
                  radius: Array) -> tuple[Array, Vec]:
    """Gap [n] and unit normal wall→particle of every particle against wall ``k``."""
    d = len(x)
    s = tuple(x[c] - (ws.origin[k, c] + ws.disp[k, c]) for c in range(d))
    if spec.kind == PLANE:
        nrm = tuple(wp.normal[k, c] for c in range(d))
        dn = vdot(s, nrm)
        if not spec.finite:
            ones = jnp.ones_like(radius)
            return dn - radius, tuple(ones * c for c in nrm)
        dvec = s
        for t in range(d - 1):
            tang = tuple(wp.tangents[k, t, c] for c in range(d))
            st = vdot(s, tang)
            cl = jnp.clip(st, -wp.half_extent[k, t], wp.half_extent[k, t])
            dvec = vsub(dvec, vscale(cl, tang))
        dist = vnorm(dvec)
        n = vscale(1.0 / jnp.where(dist > 0, dist, 1.0), dvec)
        # only particles whose centre is on the wall's positive side are touched
        # (a finite, positive gap for the others keeps their lever arms finite)
        return jnp.where(dn > 0, dist - radius, dist + radius), n
    if d == 3:
        ax = tuple(wp.normal[k, c] for c in range(d))
        s = vsub(s, vscale(vdot(s, ax), ax))
    r = vnorm(s)
    e = vscale(1.0 / jnp.where(r > 0, r, 1.0), s)
    rc = ws.radius[k]
    if spec.inside:
        return rc - r - radius, tuple(-c for c in e)
    return r - rc - radius, e


def _on_wall(spec: WallSpec, k: int, wp: WallParams, ws: WallState, xc: Vec, vc: Vec, wc,
             radius: Array, kn: Array, ks: Array, shear: Vec, dt: Array, ledger: bool,
             real: Array | None = None):
    """Wall ``k`` on the particles given (all, or a wall's candidates, ``real`` false at
    padding slots, which are kept open): their forces, moments and new shear histories, and
    the wall's total force, moment and load; with ``ledger`` the slip loss [J]."""
    d = len(xc)
    gap, n = wall_geometry(spec, k, wp, ws, xc, radius)
    if real is not None:
        gap = jnp.where(real, gap, radius)
    arm = vscale(-(radius + 0.5 * gap), n)  # contact point relative to the particle
    vrel = vsub(vadd(vc, cross_wr(wc, arm)), tuple(ws.vel[k, c] for c in range(d)))
    vt = tangential(vrel, n)
    fn, fs = point_contact(gap, vscale(dt, vt), shear, n, wp.kn_factor[k] * kn,
                           wp.kn_factor[k] * ks, wp.mu[k])
    lost = (jnp.sum(slip_loss(vscale(dt, vt), shear, n, wp.kn_factor[k] * ks, fs))
            if ledger else None)
    fn = flag_deep(fn, gap, radius)
    f = vadd(vscale(fn, n), shear_vector(fs, n))
    # arm = −(R + δ_n/2) n, so arm × f = −(R + δ_n/2)(n × F_s)
    nxs = normal_cross(n, fs)
    lever_r = -(radius + 0.5 * gap)
    mom = lever_r * nxs if d == 2 else tuple(lever_r * c for c in nxs)
    total = jnp.stack([-jnp.sum(c) for c in f])
    lever = tuple(xc[c] + arm[c] - (ws.origin[k, c] + ws.disp[k, c]) for c in range(d))
    lm = cross_rf(lever, f)
    wmoment = -jnp.sum(lm) if d == 2 else jnp.stack([-jnp.sum(c) for c in lm])
    load = -(total @ wp.normal[k]) if spec.kind == PLANE else jnp.sum(fn)
    return f, mom, fs, total, wmoment, load, lost


def wall_forces(specs: tuple[WallSpec, ...], wp: WallParams, ws: WallState, x: Array,
                vel: Array, angvel: Array, radius: Array, kn_self: Array, ks_self: Array,
                dt: Array, ledger: bool = False) -> tuple[Array, Array, WallState, Array | None]:
    """Forces [n, d] and moments on particles from all walls, each wall evaluated on every
    particle; the walls' loads updated; and, with ``ledger``, the energy the wall contacts
    dissipated by slip in this step [J] (:func:`jaxdem.physics.contacts.slip_loss`; else
    None). A particle overlapping a wall by more than ``contacts.MAX_OVERLAP`` of its radius
    gets the largest float as force (:func:`jaxdem.physics.contacts.flag_deep`), which stops
    the run. :func:`wall_contact_loads` is the same on the walls' candidate lists."""
    d = x.shape[1]
    xc, vc = comps(x), comps(vel)
    wc = angvel if angvel.ndim == 1 else comps(angvel)
    force = tuple(jnp.zeros_like(radius) for _ in range(d))
    moment = jnp.zeros_like(radius) if d == 2 else tuple(jnp.zeros_like(radius)
                                                          for _ in range(3))
    shears, wforce, wmoment, wload = [], [], [], []
    lost = jnp.zeros((), radius.dtype) if ledger else None
    for k, spec in enumerate(specs):
        f, mom, fs, total, wm, load, loss = _on_wall(
            spec, k, wp, ws, xc, vc, wc, radius, kn_self, ks_self, ws.shear[k], dt, ledger)
        force = vadd(force, f)
        moment = moment + mom if d == 2 else vadd(moment, mom)
        shears.append(fs)
        wforce.append(total)
        wmoment.append(wm)
        wload.append(load)
        if ledger:
            lost = lost + loss
    if not specs:
        return jnp.zeros_like(x), jnp.zeros_like(angvel), ws, lost
    ws = ws.set(shear=tuple(shears), force=jnp.stack(wforce),
                moment=jnp.stack(wmoment), load=jnp.stack(wload))
    return stack(force), moment if d == 2 else stack(moment), ws, lost


def wall_contact_loads(specs: tuple[WallSpec, ...], wp: WallParams, ws: WallState, x: Array,
                       vel: Array, angvel: Array, radius: Array, kn_self: Array,
                       ks_self: Array, dt: Array, ledger: bool = False
                       ) -> tuple[list[tuple[Array, list[Array]]], WallState, Array | None]:
    """:func:`wall_forces` on the walls' candidate lists (``ws.near``, :class:`WallContacts`):
    each wall evaluated on its candidates only. Returns ``(idx, columns)`` per wall, the
    force and moment components [K] on the particles ``idx`` [K] (padding index n, whose
    columns are zero), for the caller to add with the pairs' loads; the walls updated; the
    slip loss as there. Every other particle's shear history with a wall is left as it is
    (zero, as the list's build leaves it: :func:`find_wall_contacts`); the caller vouches that
    no other particle can touch a wall (:func:`jaxdem.engine.step.fresh_wall_contacts`)."""
    d = x.shape[1]
    n = radius.shape[0]
    xc, vc = comps(x), comps(vel)
    wc = angvel if angvel.ndim == 1 else comps(angvel)
    parts, shears, wforce, wmoment, wload = [], [], [], [], []
    lost = jnp.zeros((), radius.dtype) if ledger else None
    for k, spec in enumerate(specs):
        idx = ws.near.idx[k]
        real = idx < n
        at = jnp.where(real, idx, 0)
        # a padding slot reads particle 0, held open: no force, no history, nothing added
        # (its index n is dropped by the scatters)
        f, mom, fs, total, wm, load, loss = _on_wall(
            spec, k, wp, ws, tuple(c[at] for c in xc), tuple(c[at] for c in vc),
            wc[at] if d == 2 else tuple(c[at] for c in wc), radius[at], kn_self[at],
            ks_self[at], tuple(c[at] for c in ws.shear[k]), dt, ledger, real)
        parts.append((idx, list(f) + ([mom] if d == 2 else list(mom))))
        shears.append(tuple(a.at[idx].set(b, mode="drop")
                            for a, b in zip(ws.shear[k], fs, strict=True)))
        wforce.append(total)
        wmoment.append(wm)
        wload.append(load)
        if ledger:
            lost = lost + loss
    ws = ws.set(shear=tuple(shears), force=jnp.stack(wforce),
                moment=jnp.stack(wmoment), load=jnp.stack(wload))
    return parts, ws, lost


def find_wall_contacts(specs: tuple[WallSpec, ...], wp: WallParams, ws: WallState, x: Array,
                       radius: Array, skin: float, capacity: int, build: Array,
                       overflow: Array | bool = False) -> WallState:
    """``ws`` with each wall's candidate list built (:class:`WallContacts`): the particles
    whose gap to the wall is below ``skin`` [m] at positions ``x`` [n, d], at most
    ``capacity`` of them per wall, ``build`` the free-contact list's build count; the list's
    ``overflow`` is ``overflow`` or whether some wall has more candidates than ``capacity``.
    The shear histories of the particles left out are set to zero: they cannot touch the
    wall before the next build, and an open contact has no history (Eq. 3)."""
    xc = comps(x)
    n = radius.shape[0]
    idx, count, shears = [], [], []
    for k, spec in enumerate(specs):
        gap, _ = wall_geometry(spec, k, wp, ws, xc, radius)
        close = gap < skin
        idx.append(jnp.nonzero(close, size=capacity, fill_value=n)[0].astype(jnp.int32))
        count.append(jnp.sum(close).astype(jnp.int32))
        shears.append(tuple(jnp.where(close, c, 0.0) for c in ws.shear[k]))
    count = jnp.stack(count)
    near = WallContacts(idx=jnp.stack(idx), count=count, disp=ws.disp, radius=ws.radius,
                        build=jnp.asarray(build, jnp.int32),
                        overflow=jnp.asarray(overflow) | jnp.any(count > capacity))
    return ws.set(near=near, shear=tuple(shears))


def wall_moved(ws: WallState) -> Array:
    """The most any wall's surface has moved since its candidate list was built [m]: its
    displacement plus, for a cylinder, its change of radius (``ws.near`` must be set)."""
    step = jnp.sqrt(jnp.sum((ws.disp - ws.near.disp) ** 2, -1))
    return jnp.max(step + jnp.abs(ws.radius - ws.near.radius))


def wall_work(specs: tuple[WallSpec, ...], old: WallState, new: WallState) -> Array:
    """Work [J] the walls did on the particles in one step: the contact forces on the particles
    (−``force`` of each wall, computed before the move) times the wall's move
    ``new.disp − old.disp``, plus for a cylinder whose radius changed Σ F_n Δr (an outward
    move of the surface pushes particles outside it and releases those inside). Summed over
    the steps it is the work of the walls in the energy balance (record ``wall_work``)."""
    w = -jnp.sum(new.force * (new.disp - old.disp))
    for k, spec in enumerate(specs):
        if spec.kind == CYLINDER:
            sign = -1.0 if spec.inside else 1.0
            w = w + sign * new.load[k] * (new.radius[k] - old.radius[k])
    return w


def move_walls(specs: tuple[WallSpec, ...], wp: WallParams, ws: WallState, ramp: Array,
               dt: Array) -> WallState:
    """Prescribed velocity ramped to its terminal value, or servo on the normal load:
    v = clip(G (P_target − P), ±v_max) along the normal (a servo cylinder changes its radius),
    or held to a force balance (Section A.5: the velocity "adjusted after each cycle" so that
    the force on the loading wall matches the reactions of its partners within a tolerance):
    with v̂ the terminal direction, P = −F·v̂ the particles' push against the wall's motion and
    R = Σ F_j·v̂ its partners' (the supports') reactions, the speed fraction s = v·v₀/|v₀|²
    grows by ``rate`` (to at most the ramp) while |P − R| ≤ tol·max(|P|, |R|), and shrinks by
    the factor 1 − ``rate`` while not (additive increase, multiplicative decrease)."""
    if not specs:
        return ws
    vel = wp.velocity * ramp
    rate = jnp.zeros_like(ws.radius)
    for k, spec in enumerate(specs):
        if spec.control == BALANCE:
            v0 = wp.velocity[k]
            u2 = jnp.sum(v0 * v0)
            frac = jnp.sum(ws.vel[k] * v0) / u2
            push = -jnp.sum(ws.force[k] * v0) / jnp.sqrt(u2)
            react = sum(jnp.sum(ws.force[j] * v0) for j in spec.partners) / jnp.sqrt(u2)
            ok = jnp.abs(push - react) <= wp.tolerance[k] * jnp.maximum(jnp.abs(push),
                                                                        jnp.abs(react))
            frac = jnp.where(ok, frac + wp.rate[k], frac * (1.0 - wp.rate[k]))
            vel = vel.at[k].set(jnp.clip(frac, 0.0, ramp) * v0)
            continue
        if spec.control != SERVO:
            continue
        speed = jnp.clip(wp.gain[k] * (wp.target[k] - ws.load[k]), -wp.vmax[k], wp.vmax[k])
        if spec.kind == PLANE:
            vel = vel.at[k].set(speed * wp.normal[k])
        else:
            rate = rate.at[k].set(-speed if spec.inside else speed)
    return ws.set(vel=vel, disp=ws.disp + vel * dt, radius=ws.radius + rate * dt)
