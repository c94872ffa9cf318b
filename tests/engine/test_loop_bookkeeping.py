"""The one bookkeeping of the serial and batched host loops (``jaxdem.engine.loop``): the
records kept per member, the stop check, the instability error with the records from before
the bad step, the enlargement counter and the progress bar. Host-side only: nothing is
compiled."""

from __future__ import annotations

import numpy as np
import pytest

from jaxdem.engine.loop import (
    MAX_REGROW,
    SimulationUnstable,
    _continued,
    _Keeper,
    _Progress,
    _Regrowth,
)


def _chunk(start: int, k: int, every: int = 10) -> dict[str, np.ndarray]:
    """A chunk of ``k`` records from step ``start``: the step and a [k, 2] load."""
    step = start + every * np.arange(1, k + 1)
    return {"step": step, "wall_load": np.stack([step * 1.0, -step * 1.0], axis=1)}


def test_keeper_concatenates_chunks_in_order():
    keeper = _Keeper()
    assert keeper.records() == {} and keeper.n_records() == 0
    keeper.add(_chunk(0, 3))
    keeper.add(_chunk(30, 2))
    rec = keeper.records()
    np.testing.assert_array_equal(rec["step"], [10, 20, 30, 40, 50])
    assert rec["wall_load"].shape == (5, 2) and keeper.n_records() == 5


def test_keeper_stop_sees_every_record_so_far():
    keeper = _Keeper()
    seen = []

    def stop(rec):
        seen.append(len(rec["step"]))
        return rec["step"][-1] >= 40

    assert not keeper.check_stop(None)
    keeper.add(_chunk(0, 3))
    assert not keeper.check_stop(stop)
    keeper.add(_chunk(30, 2))
    assert keeper.check_stop(stop)
    assert seen == [3, 5]


def test_keeper_unstable_keeps_the_records_before_the_bad_step():
    keeper = _Keeper()
    keeper.add(_chunk(0, 3))
    with pytest.raises(SimulationUnstable, match="unstable at step 57: a cause; 5 records kept"
                       ) as info:
        keeper.raise_unstable(_chunk(30, 5), 57, 30, 10, "a cause")
    err = info.value
    assert err.step == 57 and err.cause == "a cause"
    np.testing.assert_array_equal(err.records["step"], [10, 20, 30, 40, 50])
    with pytest.raises(SimulationUnstable, match="0 records kept") as info:
        _Keeper().raise_unstable(_chunk(0, 5), 3, 0, 10, "first step")
    assert len(info.value.records["step"]) == 0


def test_regrowth_gives_up_after_max_regrow_in_a_row():
    regrowth = _Regrowth()
    for _ in range(MAX_REGROW):
        regrowth.grow()
    regrowth.reset()
    for _ in range(MAX_REGROW):
        regrowth.grow(" (capacity 8)")
    with pytest.raises(RuntimeError, match=rf"after {MAX_REGROW} enlargements \(capacity 8\)$"):
        regrowth.grow(" (capacity 8)")


def test_progress_off_is_silent():
    bar = _Progress(False, 100)
    bar.update(10)
    bar.close()


def test_continued_stop_sees_records_kept_before():
    keeper = _Keeper()
    keeper.add(_chunk(0, 3))
    assert _continued(None, keeper) is None
    cond = _continued(lambda rec: len(rec["step"]) >= 5, keeper)
    assert not cond(_chunk(30, 1))
    assert cond(_chunk(30, 2))


def test_progress_counts_to_the_runs_real_end(capsys):
    """A run stopped at 3,000 of its 400,000 steps ends its bar at 100 % (3000/3000), not at
    1 % of --max-steps."""
    bar = _Progress(True, 400_000)
    bar.update(1000)
    bar.update(2000)
    bar.close()
    err = capsys.readouterr().err
    assert "3000/3000" in err and "100%" in err and "400000" not in err.rsplit("\r", 2)[-2]
