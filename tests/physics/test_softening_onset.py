"""The softening onset variants of the bond law (MODEL.md A04): centre stretch (Eq. 5, the
default) and edge stretch (PFC's stress check), on one 2D bond driven by hand."""

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from jaxdem.physics import bonds  # noqa: E402
from jaxdem.physics.contacts import PairKinematics  # noqa: E402
from jaxdem.physics.materials import Material  # noqa: E402

R = 1e-3          # bond radius R̄ [m] (2D, t = 1: A = 2R̄, I = 2R̄³/3)
KN = 5e13         # k̄_n [Pa/m]
SIGMA_C = 20e6    # σ̄_c [Pa]
BETA = 0.1


def _params() -> bonds.BondParams:
    one = jnp.ones(1)
    area, inertia = 2 * R, 2 * R**3 / 3
    return bonds.BondParams(i=jnp.zeros(1, jnp.int32), j=jnp.ones(1, jnp.int32),
                            kn_c=0 * one, ks_c=0 * one, kn_a=KN * area * one,
                            ks_a=KN / 4 * area * one, kn_i=KN * inertia * one, ks_j=0 * one,
                            area=area * one, rbar=R * one, d1=SIGMA_C / KN * one,
                            tau_c=1e12 * one)


def _drive(edge_onset: bool, vn: float, dw: float, steps: int, dt: float = 1.0):
    """Apply ``steps`` increments of opening ``vn·dt`` and relative spin ``dw·dt`` to an open
    bond (no point contact); returns the states and the tension T = −F_n after each step."""
    bp = _params()
    bs = bonds.init_bond_state(1, 2)
    z = jnp.zeros(1)
    kin = PairKinematics(n=(jnp.ones(1), z), gap=jnp.full(1, 1e-3), ci=(z, z), cj=(z, z),
                         vn=jnp.full(1, vn), vt=(z,), dw=jnp.full(1, dw))
    out = []
    for k in range(steps):
        bs, fn, _, _ = bonds.bond_step(bp, bs, kin, jnp.asarray(dt), jnp.asarray(k), (z, z),
                                       jnp.asarray(1 / BETA), jnp.asarray(1.0),
                                       jnp.asarray(0.5), jnp.asarray(1.0), True, edge_onset)
        out.append((bs, -float(fn[0])))
    return out


def test_pure_bending_softens_only_with_the_edge_onset():
    """Pure bending to an edge stretch R̄θ = 1.5 δ̄_1 (centre stretch 0): the centre onset
    keeps the bond elastic (no normal force, not softened); the edge onset softens it
    (δ_m = 1.5 δ̄_1) and, as a beam whose tension edge has lost strength, it carries the
    compression T = T_m − k̄_nA δ_m with T_m on the envelope of Eq. 6."""
    d1 = SIGMA_C / KN
    theta = 1.5 * d1 / R
    n = 10
    for edge in (False, True):
        bs, t = _drive(edge, 0.0, -theta / n, n)[-1]
        assert float(bs.stretch[0]) == pytest.approx(0.0, abs=1e-18)
        assert int(bs.break_step[0]) == bonds.INTACT
        softened = bool(bonds.is_softened(_params(), bs, jnp.asarray(1 / BETA))[0])
        if not edge:
            assert not softened and t == pytest.approx(0.0, abs=1e-9)
        else:
            assert softened
            assert float(bs.max_stretch[0]) == pytest.approx(1.5 * d1, rel=1e-12)
            ka = KN * 2 * R
            t_m = ka * d1 * (1 - 0.5 * BETA)   # ξ = 0.5 d1 / (d1/β)
            assert t == pytest.approx(t_m - ka * 1.5 * d1, rel=1e-9)
            assert t < 0


def test_pure_tension_is_the_same_law_for_both_onsets():
    """Without rotation the edge stretch is the centre stretch: both variants give the same
    traction history through softening to breakage at δ̄_2 = δ̄_1(1 + β)/β (Eq. 8)."""
    d1 = SIGMA_C / KN
    d2 = d1 * (1 + BETA) / BETA
    steps = 60
    a = _drive(False, 1.05 * d2 / steps, 0.0, steps)
    b = _drive(True, 1.05 * d2 / steps, 0.0, steps)
    ta = np.array([t for _, t in a])
    tb = np.array([t for _, t in b])
    np.testing.assert_array_equal(ta, tb)
    assert ta.max() == pytest.approx(SIGMA_C * 2 * R, rel=0.05)
    assert int(a[-1][0].break_step[0]) >= 0 and int(b[-1][0].break_step[0]) >= 0


def test_material_refuses_an_unknown_onset():
    with pytest.raises(ValueError, match="softening_onset"):
        Material(softening_onset="middle")
