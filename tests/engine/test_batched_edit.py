"""A between-chunk ``edit`` in a batch (``jaxdem.engine.loop.run_batch``): each member's own
edit is applied to its own state after every chunk it runs, before its stop rule, as the
plain loop (``run``) applies it; a member that stopped is no longer edited, one without an
edit is left alone, and the last member of a compacted batch keeps its edit. The scene:
disks far apart (no contact) driven along x at prescribed speeds; the edit stops every disk
that has passed x_stop at a chunk's end, so each disk's final x is known in closed form."""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from jaxdem.engine.loop import run, run_batch  # noqa: E402
from jaxdem.engine.scene import build_scene  # noqa: E402
from jaxdem.physics.particles import make_particles, prescribe  # noqa: E402

R = 1.0e-3  # [m] disk radius
DT = 1.0e-6  # [s]
EVERY, CHUNK = 10, 3  # steps per record, records per chunk: a chunk is 30 steps
STEPS = 300
SPEEDS = np.array([1.0, 2.0, 0.5, 3.0])  # [m/s]


def _scene(scale: float):
    n = len(SPEEDS)
    pos = np.zeros((n, 2))
    pos[:, 1] = np.arange(n) * 10 * R  # 8 R apart: never in contact
    p = make_particles(pos, np.full(n, R))
    p = prescribe(p, np.ones(n, bool), np.stack([scale * SPEEDS, np.zeros(n)], 1))
    return build_scene(p, np.zeros((0, 2)), records=("step",), record_every=EVERY, dt=DT)


def _stop_past(x_stop: float, calls: list):
    """An edit that halts (prescribed velocity 0) every moving disk past ``x_stop`` [m]; it
    returns the state it was given when there is nothing to halt, and logs its steps."""

    def edit(scene, st):
        calls.append(int(st.step))
        p = st.particles
        x = np.asarray(p.ref) + np.asarray(p.disp)
        pv = np.asarray(p.prescribed_vel)
        go = (x[:, 0] > x_stop) & (pv[:, 0] != 0)
        if not go.any():
            return st
        pv = np.where(go[:, None], 0.0, pv)
        vel = np.where(go[:, None], 0.0, np.asarray(p.vel))
        dt = p.vel.dtype
        return st.set(particles=p.set(prescribed_vel=jnp.asarray(pv, dt),
                                      vel=jnp.asarray(vel, dt)))

    return edit


def _expected_x(speeds: np.ndarray, x_stop: float | None, steps: int) -> np.ndarray:
    """Each disk's x after ``steps``: it moves at its speed until the first chunk end at
    which it is past ``x_stop`` (None: never halted)."""
    ends = np.arange(CHUNK * EVERY, steps + 1, CHUNK * EVERY) * DT
    out = []
    for v in speeds:
        t = steps * DT
        if x_stop is not None:
            past = ends[v * ends > x_stop]
            t = past[0] if past.size else t
        out.append(v * t)
    return np.array(out)


def _x(res) -> np.ndarray:
    p = res.state.particles
    return (np.asarray(p.ref) + np.asarray(p.disp))[:, 0]


@pytest.mark.parametrize("compact", [False, True])
def test_each_member_keeps_its_own_edit_in_a_batch(compact):
    """Members A (x_stop 0.1 mm), B (twice the speeds, x_stop 0.15 mm, stopped by its rule
    at step 90) and C (no edit, stopped at step 90). With ``compact`` A ends alone on the
    plain path, its edit still applied."""
    calls = {"A": [], "B": []}
    edits = [_stop_past(1e-4, calls["A"]), _stop_past(1.5e-4, calls["B"]), None]
    at_90 = lambda rec: rec["step"][-1] >= 90  # noqa: E731
    res = run_batch([_scene(1.0), _scene(2.0), _scene(1.0)], STEPS, chunk_records=CHUNK,
                    stops=[None, at_90, at_90], edit=edits, compact=compact)
    a, b, c = res
    np.testing.assert_allclose(_x(a), _expected_x(SPEEDS, 1e-4, STEPS), rtol=1e-9)
    np.testing.assert_allclose(_x(b), _expected_x(2 * SPEEDS, 1.5e-4, 90), rtol=1e-9)
    np.testing.assert_allclose(_x(c), _expected_x(SPEEDS, None, 90), rtol=1e-9)
    assert a.steps == STEPS and b.stopped_by == c.stopped_by == "stop condition"
    assert calls["A"] == list(range(30, STEPS + 1, 30))  # after every chunk A ran
    assert calls["B"] == [30, 60, 90]  # not after it stopped
    # the same edit in the plain loop gives the same member, to round-off
    alone = run(_scene(1.0), STEPS, chunk_records=CHUNK, edit=_stop_past(1e-4, []))
    np.testing.assert_allclose(_x(a), _x(alone), rtol=1e-12)


def test_one_edit_for_every_member_and_a_list_of_the_wrong_length_is_refused():
    """A single callable serves every member with its own state; a list must have one entry
    per member."""
    seen = []
    res = run_batch([_scene(1.0), _scene(2.0)], 120, chunk_records=CHUNK,
                    edit=_stop_past(1e-4, seen), compact=False)
    np.testing.assert_allclose(_x(res[0]), _expected_x(SPEEDS, 1e-4, 120), rtol=1e-9)
    np.testing.assert_allclose(_x(res[1]), _expected_x(2 * SPEEDS, 1e-4, 120), rtol=1e-9)
    assert seen == [30, 30, 60, 60, 90, 90, 120, 120]
    with pytest.raises(ValueError, match="edit must be a callable or a list of 2"):
        run_batch([_scene(1.0), _scene(2.0)], 120, edit=[None])


def _halt_at(step: int, inner=None):
    """An edit that ends the run (StopRun) at ``step``; before it, ``inner`` or nothing."""
    from jaxdem.engine.loop import StopRun

    def edit(scene, st):
        if int(st.step) >= step:
            raise StopRun(f"halted at step {int(st.step)}")
        return st if inner is None else inner(scene, st)

    return edit


def test_an_edit_that_raises_stoprun_ends_its_member_keeping_its_records():
    """StopRun from an edit ends that run after the chunk just kept (records to it, the state
    before the edit, its message as stopped_by), alone or in a batch, where the other
    members go on."""
    alone = run(_scene(1.0), STEPS, chunk_records=CHUNK, edit=_halt_at(60))
    assert alone.stopped_by == "halted at step 60" and alone.steps == 60
    np.testing.assert_array_equal(alone.records["step"], np.arange(10, 61, 10))
    np.testing.assert_allclose(_x(alone), SPEEDS * 60 * DT, rtol=1e-9)
    a, b = run_batch([_scene(1.0), _scene(2.0)], STEPS, chunk_records=CHUNK,
                     edit=[_stop_past(1e-4, []), _halt_at(90)], compact=False)
    assert b.stopped_by == "halted at step 90"
    np.testing.assert_array_equal(b.records["step"], np.arange(10, 91, 10))
    np.testing.assert_allclose(_x(b), 2 * SPEEDS * 90 * DT, rtol=1e-9)
    assert a.stopped_by == "steps" and len(a.records["step"]) == STEPS // EVERY
    np.testing.assert_allclose(_x(a), _expected_x(SPEEDS, 1e-4, STEPS), rtol=1e-9)
