"""The Brazilian read-outs on hand-made crack catalogs and histories: the failure scenario rule
(MODEL.md 14.5) and the crack-initiation stress (Section 3.6.1)."""

import math

import numpy as np
import pytest

from jaxdem.analysis.mechanisms import SCENARIOS, classify_scenario, crack_initiation


def _catalog(first_xy, later_xy, d=0.28):
    """Cracks: the ``first_xy`` points break first, then ``later_xy`` (disk centred at 0)."""
    pos = np.vstack([first_xy, later_xy])
    step = np.arange(len(pos))
    return pos, step


RNG = np.random.default_rng(0)


D = 0.28


def _near(point, n, spread):
    return np.asarray(point) + RNG.normal(0.0, spread, (n, 2))


def test_scenario_I_centre_cracks_first():
    pos, step = _catalog(_near((0, 0), 30, 0.02), _near((0, 0.13), 270, 0.005))
    out = classify_scenario(pos, step, np.zeros(2), D)
    assert out["scenario"] == "I" and out["n_used"] == 30 and out["f_centre"] == 1.0


def test_scenario_II_wall_cracks_first_and_order_matters():
    walls = np.vstack([_near((0, 0.135), 15, 0.005), _near((0, -0.135), 15, 0.005)])
    pos, step = _catalog(walls, _near((0, 0), 270, 0.02))
    assert classify_scenario(pos, step, np.zeros(2), D)["scenario"] == "II"
    # the same cracks breaking in the opposite order make a Scenario I
    assert classify_scenario(pos, step[::-1], np.zeros(2), D)["scenario"] == "I"


def test_scenario_transition_and_undetermined():
    mixed = np.vstack([_near((0, 0), 15, 0.01), _near((0, 0.135), 15, 0.005)])
    pos, step = _catalog(mixed, _near((0.05, 0.05), 270, 0.001))
    out = classify_scenario(pos, step, np.zeros(2), D)
    assert out["scenario"] == "transition" and 0.4 < out["f_centre"] < 0.6
    few = classify_scenario(pos[:19], step[:19], np.zeros(2), D)
    assert few["scenario"] == "undetermined"
    assert set(SCENARIOS) == {"I", "II", "transition", "undetermined"}


def test_initiation_at_the_change_of_slope_of_nb_over_nd():
    step = np.arange(0, 30000, 100.0)
    nd = 50 + step / 10.0
    knee = 18000.0
    ratio = np.where(step < knee, 0.02 + 1e-7 * step, 0.02 + 1e-7 * knee + 4e-6 * (step - knee))
    nb = ratio * nd
    nb[step < 3000] = 0.0
    stress = 1e6 * np.minimum(step / 1000.0, 25.0) + 1e3 * step / 30000  # peak at the end
    out = crack_initiation(step, nb, nd, stress)
    assert out["quantity"] == "N_b/N_d"
    assert abs(out["step"] - knee) <= 400
    assert out["stress"] == pytest.approx(stress[out["index"]])


def test_initiation_with_brittle_bonds_reads_nb_and_three_segments():
    step = np.arange(0, 20000, 50.0)
    # N_b: slow random breaks, then a kink at 8,000 (damage zones), then linear crack growth
    # from 14,000 to the peak
    nb = np.piecewise(step, [step < 8000, (step >= 8000) & (step < 14000), step >= 14000],
                      [lambda s: 1e-3 * s, lambda s: 8 + 5e-3 * (s - 8000),
                       lambda s: 38 + 3e-2 * (s - 14000)])
    nb = np.floor(nb)
    stress = step.copy()
    out = crack_initiation(step, nb, np.zeros_like(nb), stress)
    assert out["quantity"] == "N_b"
    assert out["segments"] >= 2
    assert abs(out["step"] - 14000) <= 500


def test_initiation_is_undefined_without_cracks_before_the_peak():
    step = np.arange(100.0)
    out = crack_initiation(step, np.zeros(100), np.zeros(100), np.sin(step / 30))
    assert out["index"] == -1 and math.isnan(out["stress"])


# --- Section 3.6.1's three stresses: initiation (D_3), nominal peak (A_3), apparent peak -----

def _three_segments(knee_ini=9000.0, knee_nom=20000.0):
    """N_b/N_d as in Fig. 3.33: slow random cracks, then the centre crack's steep linear
    growth from D_3 to A_3, then the two halves' shallower column segment up to the peak."""
    step = np.arange(0, 30000, 100.0)
    nd = 50 + step / 10.0
    ratio = np.piecewise(
        step, [step < knee_ini, (step >= knee_ini) & (step < knee_nom), step >= knee_nom],
        [lambda s: 1e-7 * s, lambda s: 1e-7 * knee_ini + 6e-6 * (s - knee_ini),
         lambda s: 1e-7 * knee_ini + 6e-6 * (knee_nom - knee_ini) + 5e-7 * (s - knee_nom)])
    nb = ratio * nd
    nb[step < 3000] = 0.0
    stress = 1e6 * (1.0 + step / 2500.0)  # rising to the peak at the last record
    return step, nb, nd, stress


def test_nominal_peak_is_the_knee_where_the_column_segment_starts():
    from jaxdem.analysis.mechanisms import brazilian_stages, nominal_peak

    step, nb, nd, stress = _three_segments()
    st = brazilian_stages(step, nb, nd, stress)
    assert st["quantity"] == "N_b/N_d" and st["segments"] == 3 and st["nominal_knee"]
    assert abs(st["initiation_step"] - 9000) <= 300  # D_3
    assert abs(st["nominal_step"] - 20000) <= 300  # A_3
    k = st["nominal_index"]
    assert st["nominal_pa"] == pytest.approx(stress[: k + 1].max())
    assert st["peak_index"] == len(step) - 1 and st["peak_pa"] == stress[-1]
    assert st["initiation_pa"] <= st["nominal_pa"] <= st["peak_pa"]
    # the crack initiation is D_3, the start of the segment that ends at A_3, not A_3
    assert crack_initiation(step, nb, nd, stress)["step"] == st["initiation_step"]
    assert nominal_peak(step, nb, nd, stress)["step"] == st["nominal_step"]


def test_nominal_peak_is_the_peak_when_crack_growth_runs_to_it():
    """β = 0.1 (B_2–A_2 linear up to the peak) and β = ∞ (N_b linear from C_1 to the peak):
    no shallower segment before the peak, so the nominal peak is the peak."""
    from jaxdem.analysis.mechanisms import brazilian_stages

    step = np.arange(0, 20000, 50.0)
    nb = np.floor(np.piecewise(
        step, [step < 8000, (step >= 8000) & (step < 14000), step >= 14000],
        [lambda s: 1e-3 * s, lambda s: 8 + 5e-3 * (s - 8000), lambda s: 38 + 3e-2 * (s - 14000)]))
    stress = 1e3 * step
    st = brazilian_stages(step, nb, np.zeros_like(nb), stress)
    assert st["quantity"] == "N_b" and not st["nominal_knee"]
    assert abs(st["initiation_step"] - 14000) <= 500
    assert st["nominal_index"] == st["peak_index"] == len(step) - 1
    assert st["nominal_pa"] == st["peak_pa"]


def test_brittle_nominal_peak_on_nb_and_the_order_of_the_three_stresses():
    """β = ∞: a knee on N_b where it turns shallower before the peak is the analogous stage;
    on any history the three stresses come in the order initiation ≤ nominal ≤ peak."""
    from jaxdem.analysis.mechanisms import brazilian_stages

    step = np.arange(0, 20000, 50.0)
    nb = np.floor(np.piecewise(step, [step < 6000, (step >= 6000) & (step < 15000), step >= 15000],
                               [lambda s: 2e-3 * s, lambda s: 12 + 2e-2 * (s - 6000),
                                lambda s: 192 + 2e-3 * (s - 15000)]))
    st = brazilian_stages(step, nb, None, 1e3 * step)
    assert st["quantity"] == "N_b" and st["nominal_knee"]
    assert abs(st["initiation_step"] - 6000) <= 500 and abs(st["nominal_step"] - 15000) <= 500
    rng = np.random.default_rng(1)
    for _ in range(20):
        n = 120
        nb = np.cumsum(rng.poisson(rng.uniform(0, 5), n)).astype(float)
        nd = nb * 10 + np.cumsum(rng.poisson(20, n))
        stress = np.abs(np.cumsum(rng.normal(0.3, 1.0, n))) * 1e6
        st = brazilian_stages(np.arange(n) * 25.0, nb, nd, stress)
        if st["initiation_index"] < 0:
            continue
        assert st["initiation_index"] <= st["nominal_index"] <= st["peak_index"]
        assert st["initiation_pa"] <= st["nominal_pa"] <= st["peak_pa"]


def test_no_stages_without_cracks_before_the_peak():
    from jaxdem.analysis.mechanisms import brazilian_stages

    step = np.arange(100.0)
    st = brazilian_stages(step, np.zeros(100), np.zeros(100), np.sin(step / 30))
    assert st["nominal_index"] == -1 and math.isnan(st["nominal_pa"])
    assert st["peak_pa"] == pytest.approx(1.0, abs=1e-3)
