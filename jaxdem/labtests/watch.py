"""What a test's loading stage does at each chunk end (the ``on_chunk`` hook of
:func:`jaxdem.engine.loop.run`): checkpoints during the run, every N steps and at the peak, and
a run-time estimate measured on the first chunk with an optional time limit.

* ``save_every`` N [steps]: the state at every step k that is a multiple of N (the loading's
  chunks are cut to end there) is written to ``<stem>.step<k>.nc`` beside the ``save_state``
  file ``<stem>.nc`` (k the step counter, which a continued run carries on): one file per
  checkpoint, none overwritten by the next, so the run can be continued from any of them.
* ``save_at_peak``: ``<stem>.peak.nc`` holds the state at the end of the chunk holding the
  peak record (the record of the largest load so far, :meth:`peak_curve` of the test; its
  step is the file's ``peak_step``), rewritten at each chunk end where a new peak was
  recorded. Its step is at or after the peak record's and less than one chunk after it
  (chunks of ``Stage.chunk_records`` records, fewer with ``save_every``).
* ``time_limit_s``: after the first chunk of the loading (compiled, so its time is stepping
  only) the hook measures its steps per second and says
  ``expected about X min for N steps (measured Y steps/s on the first chunk)``, N the most
  steps the loading may run (``max_steps``: the stop rule often ends it sooner). When the time
  projected to N steps exceeds the limit (after the first chunk: the estimate; after later
  ones: the time so far plus the steps left at the rate so far), the run stops there, its
  ``stopped_by`` ``time limit: ...`` naming the estimate; the result keeps the records so far
  and says ``incomplete = 1``. Only the loading stage is timed (a seating or confinement
  stage before it is not).

Every checkpoint is written atomically (:func:`jaxdem.engine.checkpoint.save_state`) with the
attributes of the final one (test, stage, geometry), so ``from_state`` takes any of them.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable

import numpy as np

from jaxdem.engine.checkpoint import save_state as save_checkpoint
from jaxdem.engine.loop import ChunkEnd

__all__ = ["Watch", "peak_path", "step_path", "watcher"]


@dataclasses.dataclass(frozen=True)
class Watch:
    """What the loading stage does at its chunk ends (the module's docstring).

    Args:
        save_every: write a checkpoint every this many steps [steps] (a multiple of the
            loading's ``record_every``); None: none.
        save_at_peak: keep the checkpoint of the chunk holding the peak record.
        time_limit_s: stop when the time projected to ``max_steps`` exceeds this [s]; None:
            no limit (the estimate is still said).
        say: called with the estimate's line after the first chunk (None: not said).
    """

    save_every: int | None = None
    save_at_peak: bool = False
    time_limit_s: float | None = None
    say: Callable[[str], None] | None = None

    @property
    def saves(self) -> bool:
        """Whether it writes checkpoints (and so needs a ``save_state`` path)."""
        return bool(self.save_every) or self.save_at_peak


def _stem(save_state: str | os.PathLike) -> str:
    path = os.fspath(save_state)
    return path[:-3] if path.endswith(".nc") else path


def step_path(save_state: str | os.PathLike, step: int) -> str:
    """The checkpoint of step ``step``: ``<stem>.step<step>.nc`` beside ``save_state``."""
    return f"{_stem(save_state)}.step{int(step)}.nc"


def peak_path(save_state: str | os.PathLike) -> str:
    """The peak checkpoint: ``<stem>.peak.nc`` beside ``save_state``."""
    return f"{_stem(save_state)}.peak.nc"


def check_watch(watch: Watch, save_state, record_every: int, test) -> None:
    """Refuse, before any compute, a watch that cannot run: checkpoints without a
    ``save_state`` path, ``save_every`` not a positive multiple of ``record_every``, a peak
    checkpoint for a test without :meth:`peak_curve`, a time limit not above 0 s.

    Raises:
        ValueError: in one line naming the argument, its unit and the allowed values.
    """
    if watch.saves and save_state is None:
        which = "save_every" if watch.save_every else "save_at_peak"
        raise ValueError(f"{which} needs save_state (its files are named from it)")
    if watch.save_every is not None and (int(watch.save_every) < 1
                                         or int(watch.save_every) % record_every):
        raise ValueError(f"save_every must be a positive multiple of record_every "
                         f"({record_every} steps), got {watch.save_every} steps")
    if watch.save_at_peak and not hasattr(test, "peak_curve"):
        raise ValueError(f"save_at_peak: the {test.name} test defines no peak_curve")
    if watch.time_limit_s is not None and not watch.time_limit_s > 0:
        raise ValueError(f"time_limit_s must be in (0, inf) s, got {watch.time_limit_s!r}")


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.3g}"


def watcher(watch: Watch, test, geo, save_state, attrs: dict
            ) -> Callable[[ChunkEnd], str | None]:
    """The ``on_chunk`` hook of a loading stage.

    Args:
        watch: what to do.
        test: the laboratory test (its ``curves`` and ``peak_curve`` read the records).
        geo: the specimen's geometry during the loading (after seating).
        save_state: the final checkpoint's path, whose stem names the others.
        attrs: the checkpoint attributes (test, stage, geometry).

    Returns:
        ``hook(ChunkEnd) -> None``, or the ``stopped_by`` text when the time limit stops the
        run.
    """
    best = [-math.inf]

    def hook(end: ChunkEnd) -> str | None:
        step = int(end.state.step)
        if watch.save_every and step % int(watch.save_every) == 0:
            save_checkpoint(step_path(save_state, step), end.scene, end.state,
                            saved_at=f"every {int(watch.save_every)} steps", **attrs)
        if watch.save_at_peak:
            load = np.asarray(test.peak_curve(test.curves(end.records, geo)), float)
            if load.size and np.any(np.isfinite(load)):
                k = int(np.nanargmax(load))
                if load[k] > best[0]:
                    best[0] = float(load[k])
                    save_checkpoint(peak_path(save_state), end.scene, end.state,
                                    saved_at="the end of the chunk holding the peak record",
                                    peak_step=int(end.records["step"][k]), **attrs)
        if end.index == 0 or watch.time_limit_s is not None:
            return _timing(watch, end)
        return None

    return hook


def _timing(watch: Watch, end: ChunkEnd) -> str | None:
    """The estimate said after the first chunk; the stop reason when the projected time is
    above the limit."""
    if end.index == 0:
        rate = end.chunk_steps / max(end.chunk_seconds, 1e-9)
        projected = end.max_steps / rate
        line = (f"expected about {_minutes(projected)} min for {end.max_steps} steps "
                f"(measured {rate:.4g} steps/s on the first chunk)")
        if watch.say is not None:
            watch.say(line)
    else:
        rate = end.steps / max(end.seconds, 1e-9)
        projected = end.seconds + (end.max_steps - end.steps) / rate
        line = (f"expected about {_minutes(projected)} min for {end.max_steps} steps "
                f"(measured {rate:.4g} steps/s over {end.steps} steps)")
    limit = watch.time_limit_s
    if limit is not None and projected > limit and end.steps < end.max_steps:
        return (f"time limit: {line}, above the limit of {_minutes(limit)} min; stopped at "
                f"step {int(end.state.step)}")
    return None
