"""The set-up of one laboratory test: specimen, β, material, bond strengths, seed, loading and
precision, frozen, so that every test takes the same one object."""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp

from jaxdem.common.validation import check_range
from jaxdem.labtests.loading import Loading
from jaxdem.physics.materials import Material, Strength, scaled_strength
from jaxdem.specimens.assembly import Assembly

# Table 2.2 (2D): mean normal bond strength [Pa] per β as the table prints it (rounded); other
# β, and every β in 3D, get Eq. 10's σ̄_c(β) = √(β/(1+β)) × 50 MPa exactly (6.078 and
# 15.076 MPa at β = 0.015 and 0.1).
THESIS_NORMAL_STRENGTH = {0.015: 6e6, 0.1: 15e6, math.inf: 50e6}
DTYPES = ("float64", "float32")


def thesis_strengths(beta: float, dim: int = 2) -> tuple[Strength, Strength]:
    """Normal and shear bond strength laws of Table 2.2 for ``beta`` (Eq. 10).

    Args:
        beta: the softening coefficient β (> 0, ``inf`` for the brittle bond).
        dim: 2 (Table 2.2's printed, rounded strengths where it has β) or 3 (Eq. 10 exactly).

    Returns:
        (normal, shear): Gaussian laws, std 10 % of the mean; shear 320 ± 32 MPa; a β not in
        the table, and every β in 3D, gets Eq. 10's σ̄_c(β) from σ̄_c(∞) = 50 MPa.
    """
    check_range("beta", beta, 0.0, math.inf, low_open=True)
    exact = scaled_strength(50e6, beta)
    mean = THESIS_NORMAL_STRENGTH.get(beta, exact) if dim == 2 else exact
    return Strength.gaussian(mean, 0.1 * mean), Strength.gaussian(320e6, 32e6)


@dataclasses.dataclass(frozen=True, eq=False)
class Setup:
    """One test's set-up.

    Args:
        specimen: the bonded assembly (SI).
        beta: softening coefficient β (> 0; ``inf``: PFC's brittle parallel bond).
        material: micro-parameters (Table 2.1).
        strengths: (normal, shear) bond strength laws; None: :func:`thesis_strengths` of β
            and the specimen's dimension.
        seed: seed of the per-bond strength draws.
        loading: the loading knobs; None: the test's own default.
        dtype: 'float64' or 'float32'.
        dt: time step [s]; None: the loading's safety × the critical step.
        softening: compile the softening branch (None: when β is finite; a batch mixing
            β = ∞ with finite β compiles it for all).
        ghosts: the last ``ghosts`` particles of the specimen are batch padding (held fixed,
            touching nothing; :func:`jaxdem.specimens.disks.pad`).
        padded_bonds: the last ``padded_bonds`` bonds are batch padding.
    """

    specimen: Assembly
    beta: float = math.inf
    material: Material = Material()
    strengths: tuple[Strength, Strength] | None = None
    seed: int = 0
    loading: Loading | None = None
    dtype: str = "float64"
    dt: float | None = None
    softening: bool | None = None
    ghosts: int = 0
    padded_bonds: int = 0

    def __post_init__(self) -> None:
        check_range("beta", self.beta, 0.0, math.inf, low_open=True)
        check_range("seed", self.seed, 0, 2**31 - 1)
        if str(jnp.dtype(self.dtype)) not in DTYPES:
            raise ValueError(f"dtype must be one of {DTYPES}, got {self.dtype!r}")
        object.__setattr__(self, "dtype", str(jnp.dtype(self.dtype)))
        if self.dt is not None:
            check_range("dt [s]", self.dt, 0.0, 1.0, low_open=True)
        if self.specimen.n_bonds - self.padded_bonds <= 0:
            raise ValueError("specimen: the assembly has no bonds")
        if self.strengths is None:
            object.__setattr__(self, "strengths",
                               thesis_strengths(self.beta, self.specimen.dim))

    @property
    def compile_softening(self) -> bool:
        """Whether the softening branch is compiled (:attr:`softening`, else β finite)."""
        return not math.isinf(self.beta) if self.softening is None else bool(self.softening)

    def replace(self, **changes) -> Setup:
        """A copy with ``changes`` (the strengths follow a new β unless given)."""
        if "beta" in changes and "strengths" not in changes:
            changes["strengths"] = None
        return dataclasses.replace(self, **changes)
