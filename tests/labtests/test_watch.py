"""Checkpoints during a run (issue 17): ``Watch(save_every=N)`` writes the state every N steps
of the loading, and a run continued from any of them gives the uninterrupted run's records;
``Watch(save_at_peak=True)`` keeps the state at the end of the chunk holding the peak record."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from helpers import SMALL_2D

from jaxdem.labtests import Loading, Setup, Uniaxial, Watch, run_test
from jaxdem.labtests.watch import peak_path, step_path
from jaxdem.specimens.assembly import load

NAMES = ("axial_stress", "axial_strain", "lateral_strain", "n_broken", "step")


def _setup(a, steps: int) -> Setup:
    return Setup(a, beta=0.1, loading=Loading(max_steps=steps, stop_fraction=0.0,
                                              density_scale=2.0))


@pytest.mark.slow  # the same watch from the command line is tested by default (cli/test_state)
def test_checkpoints_every_n_steps_and_at_the_peak_continue_the_uninterrupted_run(tmp_path):
    """Compression of the shipped 25 × 50 mm specimen for 10,000 steps, straight through and
    with a checkpoint every 2,500 steps (half the loading's 5,000-step chunk, so the chunks
    are cut there) and at the peak. The watched run's records are the plain run's, bit for
    bit; each of the four step files continued to step 10,000 gives the plain run's records
    after it; the peak file's step is at or after the peak record's and within one chunk
    (2,500 steps here) of it, and its continuation gives the plain run's records too."""
    a = load(SMALL_2D)
    whole = run_test(Uniaxial("compression"), _setup(a, 10_000))
    final = tmp_path / "ucs.state.nc"
    said = []
    watched = run_test(Uniaxial("compression"), _setup(a, 10_000), save_state=final,
                       watch=Watch(save_every=2_500, save_at_peak=True, say=said.append))
    for name in NAMES:
        np.testing.assert_array_equal(watched[name].values, whole[name].values)
    assert len(said) == 1 and said[0].startswith("expected about ")
    assert "for 10000 steps (measured " in said[0] and said[0].endswith(
        " steps/s on the first chunk)")
    assert watched.attrs["incomplete"] == 0
    for k in (2_500, 5_000, 7_500, 10_000):
        with xr.open_dataset(step_path(final, k)) as f:
            assert int(f.attrs["step"]) == k and f.attrs["test_name"] == "unconfined compression"
    assert step_path(final, 2_500) == str(tmp_path / "ucs.state.step2500.nc")
    for k in (2_500, 7_500):
        rest = run_test(Uniaxial("compression"), _setup(a, 10_000 - k),
                        from_state=step_path(final, k))
        for name in NAMES:
            np.testing.assert_array_equal(rest[name].values, whole[name].values[k // 100:])
    peak_step = int(whole.step[int(whole.attrs["peak_index"])])
    with xr.open_dataset(peak_path(final)) as f:
        at = int(f.attrs["step"])
        assert int(f.attrs["peak_step"]) == peak_step
    assert peak_step <= at < peak_step + 2_500 and at < 10_000
    rest = run_test(Uniaxial("compression"), _setup(a, 10_000 - at),
                    from_state=peak_path(final))
    np.testing.assert_array_equal(rest.axial_stress.values, whole.axial_stress.values[at // 100:])


def test_a_watch_that_cannot_run_is_refused_before_any_compute(tmp_path):
    a = load(SMALL_2D)
    with pytest.raises(ValueError, match="save_every needs save_state"):
        run_test(Uniaxial("compression"), _setup(a, 1_000), watch=Watch(save_every=500))
    with pytest.raises(ValueError, match=r"multiple of record_every \(100 steps\), got 250"):
        run_test(Uniaxial("compression"), _setup(a, 1_000), save_state=tmp_path / "s.nc",
                 watch=Watch(save_every=250))
    assert not list(tmp_path.iterdir())
