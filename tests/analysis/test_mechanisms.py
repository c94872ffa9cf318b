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
