"""The AE catalog (Appendix A.2, A.4.2) against closed forms: one bond's energy against Eq. 40
(MODEL.md §10, §13), the energy classes of a hand-made catalog, and Aki's b-value on synthetic
Gutenberg–Richter catalogs of known b."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import KN_BAR, UNBREAKABLE, bond_area, bonded_pair, scan

from jaxdem.analysis import acoustic_emission as ae
from jaxdem.physics.materials import Strength, scaled_strength

BETA = 0.1
SIGMA = scaled_strength(50e6, BETA)  # [Pa] Eq. 10: 15.076 MPa
N_STEPS = 3000


def closed_form(dm: float, d1: float, k: float, beta: float, alpha: float = 1.0) -> float:
    """Eq. 40 written out (δ_m > δ̄_1)."""
    s = dm - d1
    return (k * d1**2 / 2 + (2 * k * d1 - beta * k * s) / 2 * s
            - (k * d1 - beta * k * s) ** 2 / (2 * alpha * k))


def pulled(target: float):
    """One 2D bond (MODEL.md §13 geometry) pulled at constant rate to the stretch
    ``target`` [m] in N_STEPS steps; its scene and final state."""
    probe = bonded_pair(2, v1=[0.0, 0.0], beta=BETA,
                        normal_strength=Strength.gaussian(SIGMA, 0.0),
                        shear_strength=UNBREAKABLE)
    v = target / (N_STEPS * float(probe.params.dt))
    sc = bonded_pair(2, v1=[v, 0.0], beta=BETA, normal_strength=Strength.gaussian(SIGMA, 0.0),
                     shear_strength=UNBREAKABLE)
    st, _ = scan(sc, N_STEPS)
    return sc, st


def test_eq40_worked_numbers():
    """MODEL.md §13: k = δ̄_1 = 1, α = 1: β = 0.1 ΔE(1) = 0, ΔE(6) = 4.125, ΔE(11) = 5.5 =
    E_oAB, capped beyond δ̄_2; β = 0.5 ΔE(2) = 1.125, ΔE(3) = 1.5; nothing before δ̄_1."""
    np.testing.assert_allclose(ae.eq40_energy([1.0, 6.0, 11.0, 20.0, 0.5], 1.0, 1.0, 0.1),
                               [0.0, 4.125, 5.5, 5.5, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ae.eq40_energy([2.0, 3.0], 1.0, 1.0, 0.5), [1.125, 1.5],
                               rtol=0, atol=1e-12)
    assert np.all(ae.eq40_energy([3.0], 1.0, 1.0, math.inf) == 0.0)


def test_single_softening_bond_energy_is_eq40():
    """A bond pulled half way down its softening branch is one softening event; its energy
    is Eq. 40 at its largest stretch, and its position the contact point."""
    k = KN_BAR * bond_area(2)
    d1 = SIGMA / KN_BAR
    d2 = d1 * (1 + BETA) / BETA
    sc, st = pulled(0.5 * (d1 + d2))
    dm = float(st.bonds.max_stretch[0])
    assert d1 < dm < d2
    cat = ae.ae_catalog(sc.params, st)
    assert list(cat["bond"]) == [0] and list(cat["kind"]) == [ae.SOFTENING]
    assert cat["break_step"][0] == -1 and cat["step"][0] == ae.NOT_YET
    want = closed_form(dm, d1, k, BETA)
    assert cat["energy"][0] == pytest.approx(want, rel=1e-9)
    assert ae.eq40_energy(dm, d1, k, BETA) == pytest.approx(want, rel=1e-12)
    x = np.asarray(st.particles.ref) + np.asarray(st.particles.disp)
    gap = x[1, 0] - x[0, 0] - 2 * float(sc.state.particles.radius[0])
    np.testing.assert_allclose(cat["position"][0], [x[0, 0] + 1.23e-3 + gap / 2, 0.0],
                               rtol=0, atol=1e-12)
    # the onset tracker dates the event
    on = ae.first_softened(None, ae.damaged(sc.params, st), 1234)
    assert ae.ae_catalog(sc.params, st, onset=on)["step"][0] == 1234


def test_broken_bond_releases_triangle_oab():
    """A bond pulled past δ̄_2 is one tensile-break event dated by its break step, and its
    energy is the whole triangle oAB, kδ̄_1²(1+β)/(2β) = 0.15129 J/m (MODEL.md §13)."""
    d1 = SIGMA / KN_BAR
    d2 = d1 * (1 + BETA) / BETA
    sc, st = pulled(1.2 * d2)
    cat = ae.ae_catalog(sc.params, st)
    assert list(cat["kind"]) == [ae.TENSION]
    assert cat["step"][0] == cat["break_step"][0] == int(st.bonds.break_step[0]) >= 0
    k = KN_BAR * bond_area(2)
    e_oab = k * d1**2 * (1 + BETA) / (2 * BETA)
    assert e_oab == pytest.approx(0.15129, rel=5e-4)
    assert cat["energy"][0] == pytest.approx(e_oab, rel=1e-6)


def test_first_softened_keeps_the_first_look():
    on = ae.first_softened(None, np.array([False, True, False]), 10)
    on = ae.first_softened(on, np.array([True, True, False]), 20)
    on = ae.first_softened(on, np.array([True, True, True]), 30)
    assert list(on) == [20, 10, 30]


def test_energy_classes_of_a_hand_made_catalog():
    """Three low, two intermediate, one high event (E₁ = 0.07, E₂ = 0.4 mJ)."""
    e = np.array([0.01, 0.02, 0.069, 0.07, 0.4, 2.0]) * 1e-3
    c = ae.energy_classes(e)
    assert [c[k]["count"] for k in ("low", "intermediate", "high", "total")] == [3, 2, 1, 6]
    assert c["high"]["energy"] == pytest.approx(2.0e-3)
    assert c["low"]["energy_fraction"] == pytest.approx(0.099 / 2.569)
    assert c["intermediate"]["count_fraction"] == pytest.approx(2 / 6)
    with pytest.raises(ValueError, match="e2"):
        ae.energy_classes(e, e1=1.0, e2=0.5)


@pytest.mark.parametrize("b", [0.8, 1.0, 1.5])
def test_b_value_of_exact_quantiles(b):
    """A catalog at the exact quantiles of the Gutenberg–Richter law of slope b above
    M_min = 1 gives Aki's b to the quantiles' discretisation (1e-3 with 100,000 events)."""
    n = 100_000
    u = (np.arange(n) + 0.5) / n
    m = 1.0 - np.log10(1.0 - u) / b
    got, err, used = ae.b_value(m, 1.0)
    assert used == n
    assert got == pytest.approx(b, rel=1e-3)
    assert err == pytest.approx(b / math.sqrt(n), rel=1e-3)


def test_b_value_of_a_random_binned_catalog():
    """5,000 events drawn (seeded) from b = 1.2 above 0.45, binned to 0.1 (the lowest bin,
    0.5, holds [0.45, 0.55)): Aki–Utsu's b within its standard error × 3; the curve N(≥M)
    falls by 10^b per unit magnitude."""
    rng = np.random.default_rng(7)
    m = 0.45 + rng.exponential(math.log10(math.e) / 1.2, 5000)
    binned = np.round(m / 0.1) * 0.1
    b, err, n = ae.b_value(binned, 0.5, bin_width=0.1)
    assert n == 5000 and abs(b - 1.2) <= 3 * err
    mags, counts = ae.magnitude_frequency(binned, 0.1)
    assert counts[0] == 5000 and np.all(np.diff(counts) <= 0)
    k1 = int(np.argmin(np.abs(mags - 1.5)))
    assert math.log10(counts[0] / counts[k1]) == pytest.approx(1.2, rel=0.1)
    # M from energy: one unit of magnitude is 10^1.5 in energy
    assert ae.magnitude(np.array([10**4.8, 10**6.3])) == pytest.approx([0.0, 1.0])
