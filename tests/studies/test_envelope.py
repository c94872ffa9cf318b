"""The complete failure envelope (confined compression and tension) and its Hoek-Brown fit (Table
2.4), on the small shipped rectangle."""

from __future__ import annotations

import math

import pytest
from helpers import SMALL_2D

from jaxdem.labtests.loading import Loading
from jaxdem.specimens.assembly import (
    load,
)


@pytest.mark.slow  # the whole envelope; confined compression and the Hoek-Brown fit are default
def test_failure_envelope_and_hoek_brown_fit():
    """Section 2.3.3 on the small specimen: confinement raises σ_1 in compression and lowers
    the tensile strength under lateral compression; the Hoek–Brown fit passes through them."""
    from jaxdem.studies.envelope import failure_envelope

    a = load(SMALL_2D)
    summary, runs = failure_envelope(a, beta=math.inf, compression_confining=(0.0, 5e6),
                                     tension_confining=(0.0, 30e6),
                                     loading=Loading(stop_fraction=0.8, max_steps=60_000))
    keys = list(zip(summary["mode"].values, summary.confining.values, strict=True))
    s1 = dict(zip(keys, summary.sigma1.values, strict=True))
    s3 = dict(zip(keys, summary.sigma3.values, strict=True))
    assert s1[("compression", 5e6)] > s1[("compression", 0.0)] + 5e6
    assert s3[("tension", 30e6)] < 0  # a tensile failure, past the initial axial squeeze
    assert -s3[("tension", 30e6)] < -s3[("tension", 0.0)]  # weaker in tension when confined
    at = summary.attrs
    assert at["hb_m"] > 0 and 0.2 < at["hb_s"] < 5.0
    assert at["hb_rms_pa"] < 0.1 * at["hb_sigma_c_pa"]
    assert 20.0 < at["friction_angle_deg"] < 70.0
    assert at["strength_ratio"] == pytest.approx(at["hb_sigma_c_pa"] / at["sigma_t_pa"])
    # Tables 2.8/2.10's fit (s = 1, sigma_c free): close to the points, its sigma_t implied
    assert at["hb1_rms_pa"] < 0.1 * at["hb_sigma_c_pa"]
    m1, c1 = at["hb1_m"], at["hb1_sigma_c_pa"]
    assert at["hb1_sigma_t_pa"] == pytest.approx(c1 * (math.sqrt(m1 ** 2 + 4) - m1) / 2)
    assert at["hb1_strength_ratio"] == pytest.approx(c1 / at["hb1_sigma_t_pa"])
    assert 0.5 * at["hb_sigma_c_pa"] < c1 < 2.0 * at["hb_sigma_c_pa"]
