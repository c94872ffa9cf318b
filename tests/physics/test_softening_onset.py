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


_step = jax.jit(bonds.bond_step, static_argnums=(10, 11))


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
    bs = bonds.init_bond_state(1, 2, edge_onset=edge_onset)
    z = jnp.zeros(1)
    kin = PairKinematics(n=(jnp.ones(1), z), gap=jnp.full(1, 1e-3), ci=(z, z), cj=(z, z),
                         vn=jnp.full(1, vn), vt=(z,), dw=jnp.full(1, dw))
    out = []
    for k in range(steps):
        bs, fn, _, _ = _step(bp, bs, kin, jnp.asarray(dt), jnp.asarray(k), (z, z),
                                       jnp.asarray(1 / BETA), jnp.asarray(1.0),
                                       jnp.asarray(0.5), jnp.asarray(1.0), True, edge_onset)
        out.append((bs, -float(fn[0])))
    return out


def _bend_then_pull(edge: bool, bend: float, pull_steps: int, d1: float):
    """Bend to an edge stretch of ``bend`` δ̄_1 (centre stretch 0), then hold the rotation and
    open the centre at δ̄_1/20 per step: the states and tensions of the pull."""
    n = 10
    theta = bend * d1 / R
    out = _drive(edge, 0.0, -theta / n, n)
    bs = out[-1][0]
    return bs, _drive_from(bs, edge, d1 / 20, pull_steps)


def _drive_from(bs, edge_onset: bool, dstretch: float, steps: int):
    bp = _params()
    z = jnp.zeros(1)
    kin = PairKinematics(n=(jnp.ones(1), z), gap=jnp.full(1, 1e-3), ci=(z, z), cj=(z, z),
                         vn=jnp.full(1, dstretch), vt=(z,), dw=z)
    out = []
    for k in range(steps):
        bs, fn, _, _ = _step(bp, bs, kin, jnp.asarray(1.0), jnp.asarray(k), (z, z),
                                       jnp.asarray(1 / BETA), jnp.asarray(1.0),
                                       jnp.asarray(0.5), jnp.asarray(1.0), True, edge_onset)
        out.append((bs, -float(fn[0])))
    return out


def test_the_edge_onset_lowers_the_tension_a_bent_bond_can_carry():
    """Bent to an edge stretch R̄θ = 0.61 δ̄_1 and then pulled in steps of δ̄_1/20: with the
    centre onset the bond is elastic to T = k̄_nA δ̄_1 = σ̄_c A (Eq. 5); with the edge onset
    its softening starts at the first step where δ̄_n + R̄θ ≥ δ̄_1 (δ̄_n = 0.40 δ̄_1), at
    T ≈ σ̄_c A − k̄_nA R̄θ (the beam's stress check), and falls from there with slope β k̄_nA
    (Eq. 6 from the force at onset)."""
    d1 = SIGMA_C / KN
    ka = KN * 2 * R
    peaks = {}
    for edge in (False, True):
        # bent to 0.61 δ̄_1 at the edge: the pull's 8th step (δ̄_n = 0.40 δ̄_1) starts it
        bs0, pull = _bend_then_pull(edge, 0.61, 40, d1)
        assert float(bs0.stretch[0]) == pytest.approx(0.0, abs=1e-18)
        assert not bool(bonds.is_softened(_params(), bs0, jnp.asarray(1 / BETA))[0])
        t = np.array([x for _, x in pull])
        peaks[edge] = t.max()
        if edge:
            bs = pull[-1][0]
            assert float(bs.onset[0]) == pytest.approx(0.4 * d1, rel=1e-9)
            assert bool(bonds.is_softened(_params(), bs, jnp.asarray(1 / BETA))[0])
            # on the envelope: T = k̄_nA[δ_on − β(δ̄_n − δ_on)] at the last step
            dn = float(bs.stretch[0])
            assert t[-1] == pytest.approx(ka * (0.4 * d1 - BETA * (dn - 0.4 * d1)), rel=1e-9)
    assert peaks[False] == pytest.approx(ka * d1, rel=0.03)
    assert peaks[True] == pytest.approx(0.4 * ka * d1, rel=0.03)


def test_pure_bending_alone_neither_loads_nor_opens_the_bond():
    """Bending past δ̄_1 at the edge with no centre stretch starts the edge onset's softening
    at a tiny onset stretch (clipped to 1e-6 δ̄_1), with no normal force either way."""
    d1 = SIGMA_C / KN
    for edge in (False, True):
        bs, t = _drive(edge, 0.0, -1.5 * d1 / R / 10, 10)[-1]
        assert t == pytest.approx(0.0, abs=1e-9 * KN * R * d1)
        assert int(bs.break_step[0]) == bonds.INTACT or edge
        assert bool(bonds.is_softened(_params(), bs, jnp.asarray(1 / BETA))[0]) == edge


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
