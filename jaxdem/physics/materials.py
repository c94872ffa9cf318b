"""Micro-parameters and the per-contact constants they give (thesis Eqs. 1, 10, 29).

Everything here runs once, on the host (numpy), when a scene is assembled; nothing is traced.
SI units throughout: m, Pa, kg, s. 2D uses unit thickness ``t = 1 m`` as PFC2D does.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from jaxdem.common.validation import check_finite, check_range

# The allowed range of each micro-parameter of :class:`Material`: name -> (unit, low, high,
# low_open); the upper bound is always closed and finite.
MATERIAL_RANGES: dict[str, tuple[str, float, float, bool]] = {
    "contact_modulus": ("Pa", 0.0, 1e13, True),
    "bond_modulus": ("Pa", 0.0, 1e13, True),
    "contact_stiffness_ratio": ("-", 0.0, 1e3, True),
    "bond_stiffness_ratio": ("-", 0.0, 1e3, True),
    "friction": ("-", 0.0, 100.0, False),
    "radius_multiplier": ("-", 0.0, 10.0, True),
    "density": ("kg/m³", 0.0, 1e5, True),
    "unload_alpha": ("-", 0.0, 1.0, True),
    "moment_factor": ("-", 0.0, 1.0, False),
}


def _check_parameter(name: str, unit: str, value, low: float, high: float,
                     low_open: bool) -> None:
    """Refuse a material parameter outside ``(low, high]`` (``[low, high]`` unless
    ``low_open``), NaN and ±inf included, in one line naming it, its unit and the range."""
    shown = " (dimensionless)" if unit == "-" else f" {unit}"
    allowed = f"allowed {'(' if low_open else '['}{low:g}, {high:g}]{shown}"
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = None
    if v is None or isinstance(value, bool):
        raise ValueError(f"Material {name} must be a number, got {value!r}; {allowed}")
    try:
        check_range(name, v, low, high, low_open=low_open)
    except ValueError:
        given = f"{v:.10g}" + ("" if unit == "-" else f" {unit}")
        raise ValueError(f"Material {name} = {given} is out of range: {allowed}") from None


@dataclasses.dataclass(frozen=True)
class Material:
    """Micro-parameters of Table 2.1 (defaults) with their SI units.

    ``contact_modulus`` E_c [Pa], ``bond_modulus`` Ē_c [Pa], stiffness ratios k_n/k_s and
    k̄_n/k̄_s [-], friction μ [-], radius multiplier λ̄ [-], density ρ [kg/m³], unloading
    factor α of Eq. 40 [-], moment contribution factor of Eq. 7 [-] (PFC's β̄, A35), and the
    point-contact conventions (A03), one for both dimensions by default: ``"series"``, each
    particle a spring of PFC's ball stiffness (2D 2E_c t, 3D 4E_c R) and the two in series
    at a contact, K_n = E_c t (2D) and K_n = 4E_c R_A R_B/(R_A + R_B) (3D; 2E_c R for equal
    radii). ``contact_2d`` may also be ``"v4"`` K_n = 2E_c t (MODEL.md's recommendation) or
    ``"literal"`` K_n = 2E_c(R_A + R_B); ``contact_3d`` ``"literal"`` K_n = 2E_c(R_A + R_B),
    Eq. 1 as printed (one ball's stiffness, twice the series value for equal radii).
    "series" brings the 2D modulus of Table 2.2 back (docs/engine_notes.md, materials), and
    in both dimensions it makes K_n of two equal particles equal the parallel bond's k̄_n A
    up to the cross-section's shape (2D: both Ē_c t; 3D: 2E_c R against πĒ_c R/2).

    Every parameter is checked when the material is made, before any scene is built or
    stepped, and refused (``ValueError`` naming the parameter, its unit and the allowed range)
    outside :data:`MATERIAL_RANGES`; NaN and ±inf are always refused:

    ============================  ==========  ===========  ==================================
    parameter                     unit        allowed      why the bounds
    ============================  ==========  ===========  ==================================
    ``contact_modulus``           Pa          (0, 1e13]    10× the stiffest solid (diamond,
    ``bond_modulus``              Pa          (0, 1e13]    1.2 TPa); soft test moduli (1e3)
                                                           stay allowed
    ``contact_stiffness_ratio``   -           (0, 1e3]     k_n/k_s, 1–10 in practice
    ``bond_stiffness_ratio``      -           (0, 1e3]     k̄_n/k̄_s
    ``friction``                  -           [0, 100]     μ = 100 already never slips
    ``radius_multiplier``         -           (0, 10]      λ̄, ≤ 1 in practice
    ``density``                   kg/m³       (0, 1e5]     4× the densest element (osmium,
                                                           22,600 kg/m³)
    ``unload_alpha``              -           (0, 1]       unloading no stiffer than the
                                                           elastic slope (Eq. 40)
    ``moment_factor``             -           [0, 1]       PFC's β̄ (A35)
    ============================  ==========  ===========  ==================================

    A modulus of 1e20 Pa or an infinite density would otherwise be accepted and give a
    critical time step of zero or NaN, or break every bond in the first step.

    ``softening_onset`` which stretch starts a bond's softening (MODEL.md A04): ``"centre"``
    (default) the centre stretch δ̄_n ≥ δ̄_1, Eq. 5 as printed ("the softening criterion is
    based on the normal bond strength", Section 3.3.2); ``"edge"`` the edge stretch
    δ̄_n + β̄R̄|θ̄| ≥ δ̄_1, the stress check PFC's parallel bond makes (the variant of
    :func:`jaxdem.physics.bonds.bond_step`). Breakage uses the edge stretch in both (Eq. 7).

    ``bonded_contact`` the point contact of a bonded pair: ``"unilateral"`` (default, Eqs. 2–3
    as the thesis states them: no tension, Coulomb slip) or ``"bilateral"``, a diagnostic
    that is not the thesis' law: while the bond is intact its contact also acts in tension and
    does not slip (docs/validation.md, Poisson's ratio); the static predictor of
    :mod:`jaxdem.analysis.stiffness` models the default only.
    """

    contact_modulus: float = 50e9
    contact_stiffness_ratio: float = 4.0
    friction: float = 0.5
    bond_modulus: float = 50e9
    bond_stiffness_ratio: float = 4.0
    radius_multiplier: float = 1.0
    density: float = 2630.0
    unload_alpha: float = 1.0
    moment_factor: float = 1.0
    contact_2d: str = "series"
    contact_3d: str = "series"
    softening_onset: str = "centre"
    bonded_contact: str = "unilateral"

    def __post_init__(self) -> None:
        for name, (unit, low, high, low_open) in MATERIAL_RANGES.items():
            _check_parameter(name, unit, getattr(self, name), low, high, low_open)
        if self.contact_2d not in ("series", "v4", "literal"):
            raise ValueError("contact_2d must be 'series', 'v4' or 'literal', got "
                             f"{self.contact_2d!r}")
        if self.contact_3d not in ("series", "literal"):
            raise ValueError(f"contact_3d must be 'series' or 'literal', got "
                             f"{self.contact_3d!r}")
        if self.softening_onset not in ("centre", "edge"):
            raise ValueError(f"softening_onset must be 'centre' or 'edge', got "
                             f"{self.softening_onset!r}")
        if self.bonded_contact not in ("unilateral", "bilateral"):
            raise ValueError(f"bonded_contact must be 'unilateral' or 'bilateral', got "
                             f"{self.bonded_contact!r}")


def contact_stiffness(mat: Material, ra: np.ndarray, rb: np.ndarray, dim: int
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Point-contact K_n, K_s [N/m] (Eq. 1; the conventions of A03, :class:`Material`)."""
    ra, rb = np.asarray(ra, float), np.asarray(rb, float)
    if dim == 2 and mat.contact_2d != "literal":
        factor = 2.0 if mat.contact_2d == "v4" else 1.0
        kn = np.full(np.shape(ra), factor * mat.contact_modulus * 1.0)
    elif dim == 3 and mat.contact_3d == "series":
        kn = 4.0 * mat.contact_modulus * ra * rb / (ra + rb)
    else:
        kn = 2.0 * mat.contact_modulus * (ra + rb)
    return kn, kn / mat.contact_stiffness_ratio


@dataclasses.dataclass(frozen=True)
class BondGeometry:
    """Parallel-bond cross-section (§3 of MODEL.md): R̄, A, I, J per bond."""

    rbar: np.ndarray
    area: np.ndarray
    inertia: np.ndarray
    polar: np.ndarray


def bond_geometry(mat: Material, ra: np.ndarray, rb: np.ndarray, dim: int) -> BondGeometry:
    """R̄ = λ̄ min(R_A, R_B); 2D (t = 1): A = 2R̄, I = 2R̄³/3; 3D: A = πR̄², I = πR̄⁴/4, J = 2I."""
    rbar = mat.radius_multiplier * np.minimum(ra, rb)
    if dim == 2:
        area = 2.0 * rbar
        inertia = 2.0 * rbar**3 / 3.0
        polar = np.zeros_like(rbar)
    else:
        area = np.pi * rbar**2
        inertia = np.pi * rbar**4 / 4.0
        polar = 2.0 * inertia
    return BondGeometry(rbar, area, inertia, polar)


def bond_normal_stiffness(mat: Material, ra: np.ndarray, rb: np.ndarray) -> np.ndarray:
    """k̄_n = Ē_c/(R_A + R_B) [Pa/m] (Eq. 1, with Ē_c meant, A02)."""
    return mat.bond_modulus / (np.asarray(ra) + np.asarray(rb))


def scaled_strength(sigma_inf: float, beta: float) -> float:
    """Eq. 10: σ̄_c(β) = √(β/(1+β)) σ̄_c(∞), keeping the triangle oAB's area (the bond's
    fracture energy) equal to that of the brittle bond. ``beta = inf`` returns ``sigma_inf``."""
    check_range("beta", beta, 0.0, math.inf, low_open=True, high_open=False)
    if math.isinf(beta):
        return float(sigma_inf)
    return float(math.sqrt(beta / (1.0 + beta)) * sigma_inf)


def sample_gaussian(rng: np.random.Generator, n: int, mean: float, std: float) -> np.ndarray:
    """Gaussian strengths (mean ± std) per bond; non-positive draws are redrawn (§14.1)."""
    check_range("strength mean", mean, 0.0, math.inf, low_open=True)
    check_range("strength std", std, 0.0, math.inf)
    out = rng.normal(mean, std, n)
    bad = out <= 0
    while bad.any():
        out[bad] = rng.normal(mean, std, int(bad.sum()))
        bad = out <= 0
    return out


def sample_weibull(rng: np.random.Generator, n: int, scale: float, shape: float) -> np.ndarray:
    """Eq. 29: σ̄_c = σ̄ [−ln(1 − α)]^(1/m), α uniform in [0, 1)."""
    check_range("weibull scale", scale, 0.0, math.inf, low_open=True)
    check_range("weibull shape", shape, 0.0, math.inf, low_open=True)
    alpha = rng.uniform(0.0, 1.0, n)
    return scale * (-np.log1p(-alpha)) ** (1.0 / shape)


@dataclasses.dataclass(frozen=True)
class Strength:
    """A per-bond strength law: ``kind`` 'gaussian' (mean, std) or 'weibull' (scale, shape) [Pa]."""

    kind: str = "gaussian"
    a: float = 50e6
    b: float = 5e6

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.kind == "gaussian":
            return sample_gaussian(rng, n, self.a, self.b)
        if self.kind == "weibull":
            return sample_weibull(rng, n, self.a, self.b)
        raise ValueError(f"strength kind must be 'gaussian' or 'weibull', got {self.kind!r}")

    @staticmethod
    def gaussian(mean: float, std: float) -> Strength:
        return Strength("gaussian", mean, std)

    @staticmethod
    def weibull(scale: float, shape: float) -> Strength:
        return Strength("weibull", scale, shape)


def check_radii(radius: np.ndarray) -> None:
    """Radii must be finite and strictly positive."""
    check_finite("radius", radius)
    if np.any(np.asarray(radius) <= 0):
        bad = int(np.argmin(radius))
        raise ValueError(f"radius must be > 0 m; particle {bad} has radius {radius[bad]!r}")
