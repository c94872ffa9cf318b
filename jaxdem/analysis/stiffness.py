"""The linear static stiffness of a bonded assembly between frictionless platens, and the
elastic constants E′ and ν′ it gives, differentiable in the contact modulus and the stiffness
ratio (implicit differentiation through the linear solve).

The springs are those of the dynamic step at the specimen's initial configuration
(MODEL.md §2–§4): each intact bond's normal k̄_n A, shear k̄_s A and bending k̄_n I springs
(3D: also the twist k̄_s J), the point contact of a bonded pair while it is closed (K_n, K_s),
the free point contacts that are closed, and the platens' normal springs on the particles
that touch them (frictionless, MODEL.md A16). The relative displacement at a contact point
x_c = x_A + (R_A + δ_n/2) n is (u_B + θ_B × (x_c − x_B)) − (u_A + θ_A × (x_c − x_A)), as
in the step's kinematics. Locked-in forces (the prestress's geometric stiffness) are left out.

With Ē_c = E_c tied and k̄_n/k̄_s = k_n/k_s tied, every stiffness is E_c times a constant
(normal, bending, platen) or E_c/ratio times a constant (shear, twist), so the assembled
stiffness is K(E_c, r) = E_c (A + B/r): E′ is exactly linear in E_c and ν′ depends on r
only. A and B are assembled once (host numpy) from the scene the dynamic test builds.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

DENSE_MAX_DOF = 4000  # above this the solve is a sparse LU factorization, below a dense solve
_LU: dict = {}  # the last sparse factorization: {digest of the matrix: SuperLU}


@dataclasses.dataclass(frozen=True)
class StaticModel:
    """The springs of a specimen between platens, per unit E_c: K(E_c, r) = E_c (A + B/r)
    for a set of closed contacts.

    Per element (``m`` = bonds then free-contact candidates): ``dofs`` [m, 2p] its unknowns
    (p = d + rotations per particle); ``ke_a``, ``ke_b`` [m, 2p, 2p] the always-active
    springs (bond normal + bending into A; bond shear + twist into B); ``kc_a``, ``kc_b``
    [m, 2p, 2p] the point contact's springs (normal into A, shear into B), active while the
    contact is closed; ``bn`` [m, 2p] the rows giving the change of its normal gap; ``g0``
    [m] its initial gap [m] (< 0 overlap); ``bt`` [m, d − 1, 2p] the rows of its tangential
    displacement; ``kc_n``, ``kc_s`` [m] its normal and shear stiffness per unit E_c (shear
    at r = 1); ``friction`` μ.
    Per platen candidate (``top``/``bottom``): the axial unknown, the spring per unit E_c and
    the initial gap [m]. ``probe`` [n_dof] weights giving the change of the specimen's width
    (radius in 3D); ``width`` the lateral gauge, ``height`` H [m], ``area`` [m²]; ``n_bonds``
    and ``n_dof``.
    """

    dofs: np.ndarray
    ke_a: np.ndarray
    ke_b: np.ndarray
    kc_a: np.ndarray
    kc_b: np.ndarray
    bn: np.ndarray
    bt: np.ndarray
    g0: np.ndarray
    kc_n: np.ndarray
    kc_s: np.ndarray
    friction: float
    top_dof: np.ndarray
    top_k: np.ndarray
    top_gap: np.ndarray
    bottom_dof: np.ndarray
    bottom_k: np.ndarray
    bottom_gap: np.ndarray
    probe: np.ndarray
    width: float
    height: float
    area: float
    n_bonds: int
    n_dof: int


@dataclasses.dataclass(frozen=True)
class ActiveSet:
    """Which point contacts (``contacts`` [m]) and platen candidates (``top``, ``bottom``)
    are closed, and which closed contacts stick (``stick`` [m]; a sliding one, |F_s| at
    μF_n, Eq. 3, has no shear stiffness); ``iterations`` and ``converged``: how
    :func:`closed_set` found it (False: it stopped at ``max_iter`` with the set still
    changing)."""

    contacts: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    stick: np.ndarray | None = None
    iterations: int = 0
    converged: bool = True

    def counts(self, model: StaticModel) -> dict:
        """Closed bonded contacts, closed free contacts and particles on each platen."""
        nb = model.n_bonds
        return dict(bonded_contacts_closed=int(self.contacts[:nb].sum()),
                    free_contacts_closed=int(self.contacts[nb:].sum()),
                    platen_top=int(self.top.sum()), platen_bottom=int(self.bottom.sum()),
                    sliding=int((self.contacts & ~self.sticking).sum()))

    @property
    def sticking(self) -> np.ndarray:
        return np.ones_like(self.contacts) if self.stick is None else self.stick


def _rows_for(v: np.ndarray, ci: np.ndarray, cj: np.ndarray, dim: int) -> np.ndarray:
    """Rows [m, 2 (d + a)] mapping an element's DOFs (u_i, θ_i, u_j, θ_j) to the relative
    displacement along the unit vectors ``v`` [m, d] at the contact point:
    v·δ = v·(u_j − u_i) + θ_j·(c_j × v) − θ_i·(c_i × v)."""
    if dim == 2:
        cross_i = ci[:, 0] * v[:, 1] - ci[:, 1] * v[:, 0]
        cross_j = cj[:, 0] * v[:, 1] - cj[:, 1] * v[:, 0]
        return np.concatenate([-v, -cross_i[:, None], v, cross_j[:, None]], axis=1)
    return np.concatenate([-v, -np.cross(ci, v), v, np.cross(cj, v)], axis=1)


def _rot_rows(w: np.ndarray, dim: int) -> np.ndarray:
    """Rows mapping an element's DOFs to the relative rotation θ_j − θ_i about ``w``."""
    m = w.shape[0]
    z = np.zeros((m, dim))
    return np.concatenate([z, -w, z, w], axis=1)


def _tangents(n: np.ndarray) -> list[np.ndarray]:
    """Unit tangent vectors orthogonal to the normals ``n`` [m, d] (one in 2D, two in 3D)."""
    if n.shape[1] == 2:
        return [np.stack([-n[:, 1], n[:, 0]], axis=1)]
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]),
                      np.array([[0.0, 1.0, 0.0]]))
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return [t1, np.cross(n, t1)]


def static_model(setup, reach: float | None = None) -> StaticModel:
    """The springs of ``setup``'s specimen as its unconfined compression test loads it
    (:class:`jaxdem.labtests.uniaxial.Uniaxial`, frictionless platens), per unit E_c.

    Args:
        setup: a :class:`jaxdem.labtests.setup.Setup` whose material ties Ē_c = E_c and
            k̄_n/k̄_s = k_n/k_s (the stiffnesses are read from the scene the test builds and
            divided by E_c, the shear ones multiplied by r).
        reach: [m] free-contact and platen candidates: pairs and particles whose gap is at
            most this (None: 0.2 of the mean radius).

    Returns:
        The :class:`StaticModel`.
    """
    from scipy.spatial import cKDTree

    from jaxdem.labtests.runner import stage_scene
    from jaxdem.labtests.uniaxial import Uniaxial, _lateral_probe

    test = Uniaxial("compression")
    sc, geo = stage_scene(test, setup)
    a = setup.specimen
    dim = a.dim
    mat = setup.material
    e0, r0 = mat.contact_modulus, mat.contact_stiffness_ratio
    if not math.isclose(mat.bond_modulus, e0, rel_tol=1e-12) or not math.isclose(
            mat.bond_stiffness_ratio, r0, rel_tol=1e-12):
        raise ValueError("material: the static model ties the bond modulus to the contact "
                         "modulus and the two stiffness ratios (Ē_c = E_c, k̄_n/k̄_s = k_n/k_s)")
    if mat.bonded_contact != "unilateral":
        raise ValueError("material: bonded_contact must be 'unilateral' here (the static model "
                         "iterates the unilateral contacts of Eqs. 2-3)")
    x, rad = np.asarray(a.position, float), np.asarray(a.radius, float)
    reach = 0.2 * float(rad.mean()) if reach is None else float(reach)
    n_p = a.n_particles
    per = dim + (1 if dim == 2 else 3)
    bp = sc.params.bonds
    nb = a.n_bonds - setup.padded_bonds
    bi, bj = np.asarray(bp.i)[:nb], np.asarray(bp.j)[:nb]
    bk = {k: np.asarray(getattr(bp, k), float)[:nb] for k in ("kn_c", "ks_c", "kn_a", "ks_a",
                                                               "kn_i", "ks_j")}
    kn_self = np.asarray(sc.params.kn_self, float)
    ks_self = np.asarray(sc.params.ks_self, float)
    tree = cKDTree(x)
    cand = np.array(sorted(tree.query_pairs(2.0 * rad.max() + reach)),
                    dtype=np.int64).reshape(-1, 2)
    bonded = set(zip(np.minimum(bi, bj).tolist(), np.maximum(bi, bj).tolist(), strict=True))
    if len(cand):
        gap_c = np.linalg.norm(x[cand[:, 1]] - x[cand[:, 0]], axis=1) - rad[cand].sum(1)
        keep = [(g <= reach) and (p, q) not in bonded
                for (p, q), g in zip(cand.tolist(), gap_c, strict=True)]
        cand = cand[np.asarray(keep, bool)]
    fi, fj = cand[:, 0], cand[:, 1]
    ei, ej = np.concatenate([bi, fi]), np.concatenate([bj, fj])
    dx = x[ej] - x[ei]
    dist = np.linalg.norm(dx, axis=1)
    n = dx / dist[:, None]
    gap = dist - rad[ei] - rad[ej]
    ci = (rad[ei] + 0.5 * gap)[:, None] * n
    cj = ci - dx
    nf = len(fi)
    zf = np.zeros(nf)
    kc_n = np.concatenate([bk["kn_c"], 0.5 * (kn_self[fi] + kn_self[fj])]) / e0
    kc_s = np.concatenate([bk["ks_c"], 0.5 * (ks_self[fi] + ks_self[fj])]) * r0 / e0
    kb_n = np.concatenate([bk["kn_a"], zf]) / e0
    kb_s = np.concatenate([bk["ks_a"], zf]) * r0 / e0
    kb_bend = np.concatenate([bk["kn_i"], zf]) / e0
    kb_twist = np.concatenate([bk["ks_j"], zf]) * r0 / e0
    bn = _rows_for(n, ci, cj, dim)
    tangents = [_rows_for(t, ci, cj, dim) for t in _tangents(n)]

    def outer(k, b):
        return k[:, None, None] * b[:, :, None] * b[:, None, :]

    shear = sum(outer(np.ones(len(ei)), t) for t in tangents)
    if dim == 2:
        rot = [_rot_rows(np.ones((len(ei), 1)), dim)]
        twist = np.zeros_like(shear)
    else:
        rot = [_rot_rows(t, dim) for t in _tangents(n)]
        twist = outer(kb_twist, _rot_rows(n, dim))
    ke_a = outer(kb_n, bn) + sum(outer(kb_bend, r) for r in rot)
    ke_b = kb_s[:, None, None] * shear + twist
    dofs = np.concatenate([ei[:, None] * per + np.arange(per),
                           ej[:, None] * per + np.arange(per)], axis=1)
    kn_w = kn_self * float(np.asarray(sc.params.walls.kn_factor, float)[0]) / e0
    z = x[:, -1]
    gb = (z - rad) - geo.lo[-1]
    gt = geo.hi[-1] - (z + rad)
    bottom = np.nonzero(gb <= reach)[0]
    top = np.nonzero(gt <= reach)[0]
    probe_w = _lateral_probe(a, geo)
    probe = np.zeros(n_p * per)
    for c in range(dim):
        probe[np.arange(n_p) * per + c] = probe_w[:, c]
    return StaticModel(
        dofs=dofs, ke_a=ke_a, ke_b=ke_b, kc_a=outer(kc_n, bn), kc_b=kc_s[:, None, None] * shear,
        bn=bn, bt=np.stack(tangents, axis=1), g0=gap, kc_n=kc_n, kc_s=kc_s,
        friction=float(mat.friction),
        top_dof=top * per + dim - 1, top_k=kn_w[top], top_gap=gt[top],
        bottom_dof=bottom * per + dim - 1, bottom_k=kn_w[bottom], bottom_gap=gb[bottom],
        probe=probe, width=float(geo.width if dim == 2 else 0.5 * geo.width),
        height=float(geo.height), area=float(geo.area), n_bonds=int(nb), n_dof=n_p * per)


def _system(model: StaticModel, active: ActiveSet, ratio, shear: np.ndarray | None = None):
    """The COO entries (rows, cols, values) of A + B/r for the closed set ``active``, with
    the platen springs on the diagonal; ``shear`` [m]: the fraction of each closed
    contact's shear spring kept (None: 1 where it sticks, 0 where it slides)."""
    c = jnp.asarray(active.contacts, float)[:, None, None]
    keep = (active.contacts & active.sticking) if shear is None else np.where(
        active.contacts, shear, 0.0)
    cs = jnp.asarray(keep, float)[:, None, None]
    vals = (jnp.asarray(model.ke_a) + c * jnp.asarray(model.kc_a)
            + (jnp.asarray(model.ke_b) + cs * jnp.asarray(model.kc_b)) / ratio)
    d = model.dofs
    rows = np.broadcast_to(d[:, :, None], d.shape + (d.shape[1],)).reshape(-1)
    cols = np.broadcast_to(d[:, None, :], d.shape + (d.shape[1],)).reshape(-1)
    wall_dof = np.concatenate([model.top_dof[active.top], model.bottom_dof[active.bottom]])
    wall_k = np.concatenate([model.top_k[active.top], model.bottom_k[active.bottom]])
    return (np.concatenate([rows, wall_dof]), np.concatenate([cols, wall_dof]),
            jnp.concatenate([vals.reshape(-1), jnp.asarray(wall_k)]))


def _solve(model: StaticModel, rows, cols, vals, rhs, solver: str | None):
    """u with (K + εI) u = rhs; ε = 1e-9 of the mean diagonal removes the free rigid motions
    (the lateral translation; in 3D also the spin about the axis) and isolated particles."""
    solver = solver or ("dense" if model.n_dof <= DENSE_MAX_DOF else "sparse")
    n = model.n_dof
    diag = jnp.zeros(n, vals.dtype).at[rows].add(jnp.where(jnp.asarray(rows == cols), vals,
                                                           0.0))
    reg = 1e-9 * jnp.mean(diag)
    if solver == "dense":
        k = jnp.zeros((n, n), vals.dtype).at[rows, cols].add(vals) + reg * jnp.eye(n)
        return jnp.linalg.solve(k, rhs)
    if solver not in ("cg", "sparse"):
        raise ValueError(f"solver must be 'dense', 'sparse' or 'cg', got {solver!r}")
    r_, c_ = jnp.asarray(rows), jnp.asarray(cols)

    def matvec(u):
        return jnp.zeros_like(u).at[r_].add(vals * u[c_]) + reg * u

    if solver == "sparse":
        if not any(isinstance(v, jax.core.Tracer) for v in (vals, rhs, reg)):
            # concrete (closed_set, predictions): solved here, not in a callback, whose
            # thread would wait for its operands on a one-core machine
            lu = _host_lu(rows, cols, n, np.asarray(vals), float(reg))
            return jnp.asarray(lu.solve(np.asarray(rhs)))

        def lu_solve(_, b):
            out = jax.ShapeDtypeStruct(b.shape, b.dtype)
            return jax.pure_callback(
                lambda v, e, y: _host_lu(rows, cols, n, v, e).solve(np.asarray(y)).astype(
                    y.dtype), out, vals, reg, b)

        # K is symmetric: the one factorization serves the solve and its transpose, and
        # custom_linear_solve differentiates implicitly through matvec
        return jax.lax.custom_linear_solve(matvec, rhs, lu_solve, symmetric=True)

    inv = 1.0 / (diag + reg)
    u, _ = jax.scipy.sparse.linalg.cg(matvec, rhs, tol=1e-12, maxiter=20 * n,
                                      M=lambda v: inv * v)
    return u


def _host_lu(rows: np.ndarray, cols: np.ndarray, n: int, vals, reg):
    """SuperLU of K + εI (host scipy; a minimum-degree ordering on K + Kᵀ, symmetric mode),
    kept for the next call with the same matrix (the backward pass of the same solve)."""
    import hashlib

    import scipy.sparse as sps
    import scipy.sparse.linalg as spl

    v = np.asarray(vals, np.float64)
    e = float(reg)
    key = hashlib.blake2b(v.tobytes() + np.float64(e).tobytes() + rows.tobytes()
                          + cols.tobytes(), digest_size=16).digest()
    if key not in _LU:
        k = sps.coo_matrix((v, (rows, cols)), shape=(n, n)).tocsc() + e * sps.identity(
            n, format="csc")
        _LU.clear()
        _LU[key] = spl.splu(k, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options=dict(SymmetricMode=True))
    return _LU[key]


def closed_set(model: StaticModel, strain: float, ratio: float = 4.0, solver: str | None = None,
               max_iter: int = 30, rtol: float = 1e-3) -> ActiveSet:
    """The contacts and platen contacts closed at an axial strain ``strain`` (top platen
    moved down by strain × H, bottom held), found by iterating the unilateral, frictional
    contacts (no tension, Coulomb's limit |F_s| ≤ μF_n, Eq. 3): solve with the closed set,
    re-close where the gap is negative, and give each sliding contact the secant fraction
    μF_n/(k_s|u_s|) of its shear spring, so that it carries exactly its friction limit.
    The locked-in overlaps are part of the load (the specimen relaxes from them as the
    dynamic test's does in its first steps).

    The secant shear springs keep every solve positive definite. Applying the friction
    forces of the previous iterate as loads instead (no shear spring on a sliding contact)
    leaves a particle whose contacts all slide held by the regularization alone; on the
    40 × 80 mm cylinder that iteration diverged (platen forces of 10¹⁷ N by the sixth
    solve, docs/calibration.md).

    Args:
        model: the :class:`StaticModel`.
        strain: axial strain [-] (e.g. the middle of the read-out window, 0.3 UCS/E).
        ratio: stiffness ratio r (the set depends on it weakly).
        solver: see :func:`tangent_moduli`.
        max_iter: the most iterations.
        rtol: [-] the set has settled when the platen force and the lateral probe change by
            less than this (relative) from one solve to the next, though a few contacts at
            the threshold may still open and close (on large 3D packings a cycle of about
            1.5 % of them).

    Returns:
        The :class:`ActiveSet` of the last solve (a closed contact sticks where its secant
        fraction is 1), with its ``iterations`` and whether the set stopped changing or
        settled (``converged``; a warning when not).
    """
    import warnings

    check = float(strain)
    if not (check > 0 and math.isfinite(check)):
        raise ValueError(f"strain must be a positive number, got {strain!r}")
    delta = check * model.height
    act = ActiveSet(model.g0 <= 0.0, model.top_gap <= delta, model.bottom_gap <= 0.0,
                    np.ones(len(model.g0), bool))
    shear = np.ones(len(model.g0))
    bn, bt = model.bn, model.bt
    same, settled, it, last = False, False, 0, None
    while it < max_iter:
        it += 1
        rows, cols, vals = _system(model, act, ratio, shear)
        # locked-in overlaps: energy ½k(g0 + bn·q)² gives the load −k g0 bnᵀ; platens
        # ½k(u + Δ − g_top)² and ½k(u + g_bottom)²
        load = -(act.contacts * model.kc_n * model.g0)[:, None] * bn
        rhs = np.zeros(model.n_dof)
        np.add.at(rhs, model.dofs.reshape(-1), load.reshape(-1))
        np.add.at(rhs, model.top_dof, -np.where(act.top, model.top_k * (delta - model.top_gap),
                                                0.0))
        np.add.at(rhs, model.bottom_dof, -np.where(act.bottom,
                                                   model.bottom_k * model.bottom_gap, 0.0))
        u = np.asarray(_solve(model, rows, cols, vals, jnp.asarray(rhs), solver))
        q = u[model.dofs]
        gap = model.g0 + np.einsum("mk,mk->m", bn, q)
        slip = np.linalg.norm(np.einsum("mtk,mk->mt", bt, q), axis=1)
        limit = model.friction * np.maximum(-gap, 0.0) * model.kc_n
        trial = slip * model.kc_s / ratio
        closed = gap < 0.0
        shear = np.where(closed & (trial > limit), limit / np.where(trial > 0, trial, 1.0),
                         1.0)
        push_top = delta - model.top_gap + u[model.top_dof]
        push_bottom = -u[model.bottom_dof] - model.bottom_gap
        top, bottom = push_top > 0.0, push_bottom > 0.0
        read = np.array([np.sum(np.where(act.top, model.top_k * push_top, 0.0))
                         + np.sum(np.where(act.bottom, model.bottom_k * push_bottom, 0.0)),
                         np.dot(model.probe, u)])
        new = ActiveSet(closed, top, bottom, ~closed | (shear >= 1.0))
        same = all(np.array_equal(getattr(new, f), getattr(act, f))
                   for f in ("contacts", "top", "bottom", "stick"))
        settled = last is not None and bool(np.all(np.abs(read - last)
                                                   <= rtol * np.abs(read)))
        act, last = new, read
        if same or settled:
            break
    converged = same or settled
    if not converged:
        warnings.warn(f"closed_set: the closed set still changed after {max_iter} iterations "
                      f"({int(act.top.sum())} top and {int(act.bottom.sum())} bottom platen "
                      f"contacts closed in the last)", stacklevel=2)
    return dataclasses.replace(act, iterations=it, converged=converged)


def tangent_moduli(model: StaticModel, active: ActiveSet, e_c, ratio,
                   solver: str | None = None):
    """E′ and ν′ of the static solve with the closed set ``active``, as the uniaxial test
    reads them (stress = mean platen load / area, axial strain = approach / H, lateral
    strain = width change / width): the tangent of the stress–strain line there.

    Args:
        model: the :class:`StaticModel`.
        active: the closed contacts (:func:`closed_set`).
        e_c: contact modulus E_c = Ē_c [Pa] (a JAX scalar: differentiable).
        ratio: stiffness ratio r = k_n/k_s = k̄_n/k̄_s (a JAX scalar: differentiable).
        solver: 'dense' (jnp.linalg.solve), 'sparse' (scipy's SuperLU on the host, through
            ``jax.lax.custom_linear_solve``) or 'cg' (Jacobi-preconditioned conjugate
            gradients, matrix-free); None: dense up to :data:`DENSE_MAX_DOF` unknowns,
            sparse above. All are differentiated implicitly.

    Returns:
        (E′ [Pa], ν′ [-]) as JAX scalars.
    """
    rows, cols, vals = _system(model, active, ratio)
    top_k = jnp.where(jnp.asarray(active.top), jnp.asarray(model.top_k), 0.0)
    bottom_k = jnp.where(jnp.asarray(active.bottom), jnp.asarray(model.bottom_k), 0.0)
    rhs = jnp.zeros(model.n_dof, vals.dtype).at[model.top_dof].add(-top_k)
    u = _solve(model, rows, cols, vals, rhs, solver)  # per unit approach, Δ = 1
    top = jnp.sum(top_k * (u[model.top_dof] + 1.0))
    bottom = jnp.sum(bottom_k * (-u[model.bottom_dof]))
    stress_per_strain = 0.5 * (top + bottom) * model.height / model.area
    lateral = jnp.dot(jnp.asarray(model.probe), u) / model.width
    return e_c * stress_per_strain, lateral * model.height
