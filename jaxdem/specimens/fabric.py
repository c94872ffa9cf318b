"""What a DEM user checks of a packing: porosity, mechanical coordination, floaters, the
contact-normal fabric, the overlaps and gaps at contact, in the specimen's interior.

Host functions (numpy) over an :class:`~jaxdem.specimens.assembly.Assembly`; the contacts are
the pairs whose gap is at most a tolerance (the genesis bonds exactly these).
"""

from __future__ import annotations

import numpy as np

from jaxdem.engine.scene import contact_pairs
from jaxdem.specimens.assembly import Assembly, interior, porosity


def contact_counts(n: int, pairs: np.ndarray) -> np.ndarray:
    """Contacts [n] of each particle among ``pairs`` [m, 2]."""
    if len(pairs) == 0:
        return np.zeros(n, int)
    return np.bincount(np.asarray(pairs).reshape(-1), minlength=n)


def mechanical_coordination(counts: np.ndarray) -> float:
    """Z_m = (2C − N₁)/(N − N₀ − N₁) (Thornton 2000): the mean contacts per particle, particles
    with no or one contact (which carry no load) left out; ``counts`` [n] per particle."""
    counts = np.asarray(counts)
    n0, n1 = int(np.sum(counts == 0)), int(np.sum(counts == 1))
    keep = len(counts) - n0 - n1
    return float((counts.sum() - n1) / keep) if keep else 0.0


def fabric_tensor(position: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """The contact-normal fabric φ = ⟨n ⊗ n⟩ [d, d] of ``pairs`` [m, 2] (trace 1)."""
    d = position[pairs[:, 1]] - position[pairs[:, 0]]
    nvec = d / np.linalg.norm(d, axis=1)[:, None]
    return nvec.T @ nvec / max(len(pairs), 1)


def fabric_anisotropy(phi: np.ndarray) -> float:
    """(λ_max − λ_min)/(1/d) of the fabric tensor ``phi`` [d, d]: 0 for isotropy; in 2D the
    usual a of φ(θ) = (1 + a cos 2(θ − θ_a))/(2π)."""
    lam = np.linalg.eigvalsh(phi)
    return float((lam[-1] - lam[0]) * phi.shape[0])


def packing_report(a: Assembly, region: str = "box", tolerance: float | None = None,
                   margin: float | None = None, kn: float | None = None) -> dict:
    """The packing's measures in its interior (:func:`~jaxdem.specimens.assembly.interior`).

    Args:
        a: the assembly.
        region: 'box' or 'disk' (disks, slices and cylinders).
        tolerance: contact gap [m] (default 1e-6 × the mean radius, MODEL.md §4).
        margin: [m] kept out of the interior on every side (default two mean diameters).
        kn: the point contacts' K_n [N/m] (2D) for the locked-in forces; None: not reported.

    Returns:
        A dict: ``porosity``; ``coordination`` (contacts per interior particle, every
        particle counted); ``mechanical_coordination`` (Z_m); ``floater_fraction`` (interior
        particles with fewer than d + 1 contacts); ``fabric_anisotropy`` and
        ``fabric_eigenvalues``; ``overlap_mean_rel`` and ``overlap_max_rel`` (overlap at
        contact over the mean radius); ``gap_fraction`` (contacts with a gap, not an
        overlap); ``bond_coordination`` (bonds per particle, whole assembly); and with
        ``kn`` ``contact_force_mean_n`` (the mean locked-in contact force [N]).
    """
    rbar = float(a.radius.mean())
    tol = 1e-6 * rbar if tolerance is None else tolerance
    pairs = contact_pairs(a.position, a.radius, tol)
    counts = contact_counts(a.n_particles, pairs)
    inside, _, _ = interior(a, margin, region)
    both = inside[pairs[:, 0]] & inside[pairs[:, 1]] if len(pairs) else np.zeros(0, bool)
    ip = pairs[both]
    d = np.linalg.norm(a.position[ip[:, 1]] - a.position[ip[:, 0]], axis=1)
    over = a.radius[ip[:, 0]] + a.radius[ip[:, 1]] - d
    phi = fabric_tensor(a.position, ip) if len(ip) else np.eye(a.dim) / a.dim
    c_in = counts[inside]
    out = dict(porosity=porosity(a, margin, region),
               coordination=float(c_in.mean()) if c_in.size else 0.0,
               mechanical_coordination=mechanical_coordination(c_in),
               floater_fraction=float(np.mean(c_in < a.dim + 1)) if c_in.size else 0.0,
               fabric_anisotropy=fabric_anisotropy(phi),
               fabric_eigenvalues=[float(v) for v in np.linalg.eigvalsh(phi)],
               overlap_mean_rel=float(np.mean(np.maximum(over, 0.0)) / rbar) if len(ip) else 0.0,
               overlap_max_rel=float(np.max(over) / rbar) if len(ip) else 0.0,
               gap_fraction=float(np.mean(over < 0.0)) if len(ip) else 0.0,
               bond_coordination=a.coordination(),
               interior_particles=int(inside.sum()))
    if kn is not None:
        out["contact_force_mean_n"] = float(kn * np.mean(np.maximum(over, 0.0))) \
            if len(ip) else 0.0
    return out


def overlap_histogram(a: Assembly, edges: np.ndarray, region: str = "box",
                      margin: float | None = None) -> np.ndarray:
    """Normalised histogram [len(edges) − 1] of (r_A + r_B − |x_B − x_A|)/R̄ (overlap > 0, gap
    < 0) over the interior's neighbouring pairs whose value falls within ``edges``."""
    rbar = float(a.radius.mean())
    lo = float(np.min(edges)) * rbar
    pairs = contact_pairs(a.position, a.radius, max(-lo, 0.0))
    inside, _, _ = interior(a, margin, region)
    pairs = pairs[inside[pairs[:, 0]] & inside[pairs[:, 1]]] if len(pairs) else pairs
    d = np.linalg.norm(a.position[pairs[:, 1]] - a.position[pairs[:, 0]], axis=1)
    rel = (a.radius[pairs[:, 0]] + a.radius[pairs[:, 1]] - d) / rbar
    h, _ = np.histogram(rel, bins=edges)
    return h / max(int(inside.sum()), 1)
