"""beta_sweep on the small 2D specimen: given bond strengths are the ones used."""

from __future__ import annotations

import math

import pytest
from helpers import SMALL_2D

from jaxdem.physics.materials import Strength
from jaxdem.specimens.assembly import load
from jaxdem.studies.beta_sweep import beta_sweep


def test_uts_follows_the_given_bond_strengths():
    """Brittle bonds (β = ∞) with strengths σ̄ ± 10 % and twice that (the same seed: every
    bond's strength doubled) in direct tension: the bonds break at twice the stretch, so the
    UTS doubles (to the few per cent a dynamic run
    at a fixed wall speed moves it)."""
    a = load(SMALL_2D)
    uts = []
    for s in (10e6, 20e6):
        summary, _ = beta_sweep(a, [math.inf], modes=("tension",),
                                strengths=(Strength.gaussian(s, 0.1 * s),
                                           Strength.gaussian(10 * s, s)))
        uts.append(abs(float(summary.peak_stress.sel(mode="tension").item())))
    assert uts[0] > 0
    assert uts[1] / uts[0] == pytest.approx(2.0, rel=0.05)
