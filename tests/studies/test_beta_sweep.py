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


def test_batches_of_one_are_the_members_lone_runs():
    """``batch_size=1`` (the CPU default) runs each member alone: its records are those of
    the member's own `uniaxial` run, bit for bit; a batch size below 1 is refused first."""
    import numpy as np

    from jaxdem.labtests.loading import Loading
    from jaxdem.labtests.uniaxial import uniaxial

    a = load(SMALL_2D)
    loading = Loading(stop_fraction=0.6, max_steps=60_000)
    summary, runs = beta_sweep(a, [math.inf], seeds=[0, 1], modes=("tension",),
                               loading=loading, batch_size=1)
    assert summary.attrs["batched"] == 0
    peaks = []
    for s in (0, 1):
        alone = uniaxial(a, mode="tension", seed=s, loading=loading, softening=False)
        member = runs[("tension", math.inf, s)]
        np.testing.assert_array_equal(member.axial_stress.values, alone.axial_stress.values)
        peaks.append(member.attrs["peak_stress_pa"])
    assert peaks[0] != peaks[1]  # two seeds, two draws of strengths
    with pytest.raises(ValueError, match="batch_size"):
        beta_sweep(a, [math.inf], batch_size=0)
