"""Simulated acoustic emission (the thesis' Appendix A.2, A.4.2; MODEL.md §10, §14.8): an AE
event is a bond entering softening or breaking, with the energy of Eq. 40.

A catalog has one row per damaged bond (one that has ever softened, or broken): the step it
became an event (the first step it was seen softened, else its break step), its break step
(−1 intact), its kind (:data:`SOFTENING` intact and softened, :data:`TENSION` or
:data:`SHEAR` broken), the contact point, the degree of softening ξ and the energy it has
released so far: Eq. 40's ΔE(δ_m) while it is intact, the whole normal work when broken
("all the stored elastic energy is released", MODEL.md §10 and A13). One row per bond, not
one per event kind: the thesis' Table A.9 sums the energies of its events to the energy
dissipated, and a bond that softened and then broke releases its energy once.

The engine records the break step of every bond but not the step softening starts;
:func:`first_softened` keeps that step from states seen during a run (a chunk hook,
:mod:`jaxdem.labtests.notched_beam`), to the resolution of the states it sees.

Energy classes (Section A.4.2): low E < E₁ ≈ 0.07 mJ, intermediate, high E > E₂ ≈ 0.4 mJ.
Magnitude–frequency: a magnitude from the energy by the Gutenberg–Richter energy relation
and the b-value by Aki's maximum-likelihood estimator (:func:`b_value`). Energies are those
of the model's thickness (2D: t = 1 m, J per metre of thickness).
"""

from __future__ import annotations

import math

import numpy as np

from jaxdem.physics import bonds as bondlaw

SOFTENING, TENSION, SHEAR = 1, 2, 3  # event kinds (TENSION/SHEAR: break mode + 1)
KIND_NAMES = {SOFTENING: "softening", TENSION: "tensile break", SHEAR: "shear break"}
E1 = 0.07e-3  # [J] Section A.4.2: low-energy events E < E1 ≈ 0.07 mJ
E2 = 0.4e-3  # [J] ... high-energy events E > E2 ≈ 0.4 mJ
GR_A, GR_B = 4.8, 1.5  # Gutenberg–Richter energy relation log10 E[J] = 4.8 + 1.5 M
NOT_YET = -1


def eq40_energy(max_stretch, d1, k, beta, alpha: float = 1.0) -> np.ndarray:
    """The energy released by a softening bond, Eq. 40, as printed.

    ΔE = kδ̄₁²/2 + [2kδ̄₁ − βk(δ_m − δ̄₁)]/2·(δ_m − δ̄₁) − [kδ̄₁ − βk(δ_m − δ̄₁)]²/(2αk),
    zero while δ_m ≤ δ̄₁ (nothing is dissipated before the peak); δ_m is capped at δ̄₂ =
    δ̄₁(1+β)/β, where the envelope reaches zero force.

    Args:
        max_stretch: δ_m, the largest stretch in the bond's history [m] (any shape).
        d1: δ̄₁, the stretch at the peak force [m].
        k: the bond's normal stiffness k̄_n A [N/m].
        beta: softening coefficient β (> 0; ``inf``: no softening, zero).
        alpha: the unloading-stiffness factor α.

    Returns:
        ΔE [J] (2D: J per metre of thickness), the shape of the broadcast arguments.
    """
    dm = np.asarray(max_stretch, float)
    d1 = np.asarray(d1, float)
    k = np.asarray(k, float)
    if math.isinf(beta):
        return np.zeros(np.broadcast(dm, d1, k).shape)
    dm = np.minimum(dm, d1 * (1.0 + beta) / beta)
    s = dm - d1
    e = (k * d1**2 / 2 + (2 * k * d1 - beta * k * s) / 2 * s
         - (k * d1 - beta * k * s) ** 2 / (2 * alpha * k))
    return np.where(dm > d1, e, 0.0)


def first_softened(previous: np.ndarray | None, softened: np.ndarray, step: int
                   ) -> np.ndarray:
    """The first step each bond was seen softened (or broken), updated with one more look.

    Args:
        previous: [m] int, the steps so far (:data:`NOT_YET` for a bond not yet seen
            damaged); None: the first look.
        softened: [m] bool, the bonds damaged (softened or broken) at ``step``.
        step: the step of this look.

    Returns:
        [m] int64: ``previous`` with ``step`` where a bond is seen damaged the first time.
    """
    now = np.asarray(softened, bool)
    prev = np.full(now.shape, NOT_YET, np.int64) if previous is None else \
        np.asarray(previous, np.int64)
    return np.where((prev == NOT_YET) & now, int(step), prev)


def damaged(prm, st) -> np.ndarray:
    """[m] bool: the bonds that are AE sources, ever softened or broken.

    Args:
        prm: the scene's parameters (:class:`jaxdem.engine.state.Params`).
        st: a state.
    """
    soft = np.asarray(bondlaw.is_softened(prm.bonds, st.bonds, prm.inv_beta))
    return soft | np.asarray(bondlaw.is_broken(st.bonds))


def contact_points(prm, st) -> np.ndarray:
    """[m, d] the bonded pairs' contact points now [m]: on the line of centres, the
    particle i's radius plus half the gap from its centre (as the engine places a contact)."""
    p = st.particles
    x = np.asarray(p.ref) + np.asarray(p.disp)
    r = np.asarray(p.radius)
    i, j = np.asarray(prm.bonds.i), np.asarray(prm.bonds.j)
    dx = x[j] - x[i]
    dist = np.linalg.norm(dx, axis=1)
    n = dx / np.where(dist > 0, dist, 1.0)[:, None]
    gap = dist - r[i] - r[j]
    return x[i] + n * (r[i] + 0.5 * gap)[:, None]


def ae_catalog(prm, st, onset: np.ndarray | None = None, bonds: np.ndarray | None = None
               ) -> dict[str, np.ndarray]:
    """The AE catalog of a state: one row per damaged bond, ordered by event step.

    Args:
        prm: the scene's parameters.
        st: the state the energies are read at.
        onset: [m] int, the first step each bond was seen softened (:func:`first_softened`;
            :data:`NOT_YET` unknown). None: unknown for all (then a softened intact bond's
            ``step`` is :data:`NOT_YET` and a broken one's its break step).
        bonds: [m] bool, the bonds that may be sources (e.g. the real ones of a padded
            batch member); None: all.

    Returns:
        ``bond`` index, ``step`` of the event (the earlier of the onset seen and the break
        step), ``break_step`` (−1 intact), ``kind`` (1 softening, 2 tensile break, 3 shear
        break), ``position`` [e, d] the contact point (a broken bond's at breakage) [m],
        ``damage`` ξ, ``energy`` [J] (2D: J/m): Eq. 40 for intact bonds, the whole normal
        work for broken ones (:func:`jaxdem.physics.bonds.dissipated_energy`).
    """
    b = st.bonds
    src = damaged(prm, st)
    if bonds is not None:
        src &= np.asarray(bonds, bool)
    idx = np.nonzero(src)[0]
    brk = np.asarray(b.break_step)[idx].astype(np.int64)
    on = np.full(len(idx), NOT_YET, np.int64) if onset is None else \
        np.asarray(onset, np.int64)[idx]
    known = on != NOT_YET
    step = np.where(brk >= 0, np.where(known, np.minimum(on, brk), brk), on)
    mode = np.asarray(b.break_mode)[idx].astype(np.int64)
    kind = np.where(brk >= 0, mode + 1, SOFTENING)
    ref_i = np.asarray(st.particles.ref)[np.asarray(prm.bonds.i)[idx]]
    at_break = ref_i + np.stack([np.asarray(c) for c in b.break_position], 1)[idx]
    pos = np.where((brk >= 0)[:, None], at_break, contact_points(prm, st)[idx])
    xi = np.asarray(bondlaw.damage(prm.bonds, b, prm.inv_beta))[idx]
    energy = np.asarray(bondlaw.dissipated_energy(prm.bonds, b, prm.inv_beta,
                                                  prm.unload_alpha))[idx]
    order = np.lexsort((idx, np.where(step < 0, np.iinfo(np.int64).max, step)))
    return {k: v[order] for k, v in dict(bond=idx, step=step, break_step=brk, kind=kind,
                                         position=pos, damage=xi, energy=energy).items()}


def ae_variables(cat: dict[str, np.ndarray]) -> dict[str, tuple]:
    """The AE catalog of :func:`ae_catalog` as xarray variables over ``event``."""
    return {
        "ae_bond": ("event", cat["bond"].astype(np.int64)),
        "ae_step": ("event", cat["step"].astype(np.int64),
                    {"long_name": "step the bond became an AE source (-1 unknown)"}),
        "ae_break_step": ("event", cat["break_step"].astype(np.int64),
                          {"long_name": "break step (-1 intact)"}),
        "ae_kind": ("event", cat["kind"].astype(np.int8),
                    {"long_name": "1 softening, 2 tensile break, 3 shear break"}),
        "ae_position": (("event", "axis"), cat["position"], {"units": "m"}),
        "ae_damage": ("event", cat["damage"]),
        "ae_energy": ("event", cat["energy"], {"units": "J",
                                               "long_name": "energy released, Eq. 40"}),
    }


def energy_classes(energy: np.ndarray, e1: float = E1, e2: float = E2) -> dict[str, dict]:
    """Section A.4.2's three energy classes (Table A.9's layout).

    Args:
        energy: [e] event energies [J].
        e1: upper bound of the low class [J].
        e2: lower bound of the high class [J] (> ``e1``).

    Returns:
        ``{'low': ..., 'intermediate': ..., 'high': ..., 'total': ...}``, each with
        ``count``, ``count_fraction``, ``energy`` [J] and ``energy_fraction``; low E < E₁,
        high E > E₂, intermediate the rest.
    """
    if not e2 > e1:
        raise ValueError(f"e2 must exceed e1, got e1 = {e1!r} J, e2 = {e2!r} J")
    e = np.asarray(energy, float)
    masks = {"low": e < e1, "high": e > e2}
    masks["intermediate"] = ~masks["low"] & ~masks["high"]
    total_e = float(e.sum())
    out = {}
    for name in ("low", "intermediate", "high"):
        m = masks[name]
        out[name] = dict(count=int(m.sum()), count_fraction=float(m.mean()) if e.size else
                         math.nan, energy=float(e[m].sum()),
                         energy_fraction=float(e[m].sum() / total_e) if total_e > 0
                         else math.nan)
    out["total"] = dict(count=int(e.size), count_fraction=1.0, energy=total_e,
                        energy_fraction=1.0)
    return out


def magnitude(energy: np.ndarray) -> np.ndarray:
    """The magnitude of events of energy E by the Gutenberg–Richter energy relation,
    M = (log₁₀ E[J] − 4.8)/1.5 (the thesis plots energies only; any M = a log₁₀ E + c gives
    the same b-value in energy times 1/a).

    Args:
        energy: [e] energies [J] (> 0).

    Returns:
        [e] magnitudes.
    """
    return (np.log10(np.asarray(energy, float)) - GR_A) / GR_B


def b_value(magnitudes: np.ndarray, m_min: float, bin_width: float = 0.0
            ) -> tuple[float, float, int]:
    """The Gutenberg–Richter b-value by Aki's maximum-likelihood estimator (Aki 1965;
    Utsu's correction for binned magnitudes), log₁₀ N(≥M) = a − bM.

    b = log₁₀ e / (⟨M⟩ − (M_min − ΔM/2)), over the events with M ≥ M_min; standard error
    b/√N (Aki 1965).

    Args:
        magnitudes: [e] event magnitudes.
        m_min: the completeness magnitude M_min (events below are left out).
        bin_width: ΔM of binned magnitudes (0: continuous).

    Returns:
        (b, its standard error, the number of events used); (nan, nan, n) with fewer than
        two events or no spread.
    """
    m = np.asarray(magnitudes, float)
    m = m[m >= m_min]
    n = int(m.size)
    excess = float(m.mean()) - (m_min - 0.5 * bin_width) if n else 0.0
    if n < 2 or excess <= 0:
        return math.nan, math.nan, n
    b = math.log10(math.e) / excess
    return b, b / math.sqrt(n), n


def magnitude_frequency(magnitudes: np.ndarray, bin_width: float = 0.1
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The cumulative magnitude–frequency curve N(≥M) of a catalog.

    Args:
        magnitudes: [e] event magnitudes.
        bin_width: the spacing of the magnitudes M at which N is counted.

    Returns:
        (M [k], N(≥M) [k]) from the smallest magnitude's bin up to the largest.
    """
    m = np.sort(np.asarray(magnitudes, float))
    if m.size == 0:
        return np.zeros(0), np.zeros(0, np.int64)
    lo = math.floor(m[0] / bin_width) * bin_width
    edges = lo + bin_width * np.arange(int(math.ceil((m[-1] - lo) / bin_width)) + 1)
    counts = m.size - np.searchsorted(m, edges - 1e-12 * bin_width, side="left")
    return edges, counts.astype(np.int64)
