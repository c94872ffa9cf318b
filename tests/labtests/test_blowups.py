"""Bounded blow-ups in a laboratory test (issue 17, section 2): a time step above the critical
one set after the build, in a real lab test (unconfined compression of the shipped 25 × 50 mm
specimen and a Brazilian test of the shipped 40 mm disk, β = 0.1, a few thousand steps at
most).

The time step is raised in the loading stage's ``Stage.tune`` hook (applied to the scene after
``build_scene``), to a multiple of the scene's critical step ``dt_crit``.

* The door: ``run_batch`` refuses such a scene before any compute
  (:func:`jaxdem.engine.loop.check_time_step`), naming dt and the critical step.
* Forced past the door (``check_dt=False``, as tests/engine/test_stability.py does), a fast
  blow-up stops with :class:`SimulationUnstable` naming the step and the cause, and the runner
  keeps what the loading recorded before it (``e.result``, ``unstable = 1``).
* A bounded blow-up (the step 2.5–3 × ``dt_crit``: the motion grows, bonds break, nothing
  overflows) is caught by the energy cause in a scene that keeps the energy ledger within a
  few steps; without the ledger (the lab tests' default) by the same cause read from the
  kinetic-energy records after the chunk (:mod:`jaxdem.labtests.energy`).
"""

from __future__ import annotations

import dataclasses
import functools

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import SMALL_2D, shipped_disk

from jaxdem.engine.loop import SimulationUnstable, run_batch
from jaxdem.engine.state import CAUSE_ENERGY, CAUSE_PAIR_OVERLAP, CAUSES, LEDGER_RECORDS
from jaxdem.labtests import Loading, Setup, Uniaxial, run_test, runner
from jaxdem.labtests.brazilian import Brazilian, default_loading
from jaxdem.specimens.assembly import load


def raised(test, factor: float, ledger: bool = False):
    """``test`` whose loading stage's scene gets ``dt = factor × dt_crit`` after the build (its
    ``Stage.tune`` hook), and the energy-ledger records when ``ledger``."""

    class Raised(type(test)):
        def stage(self, setup, geo, name, dt):
            st = super().stage(setup, geo, name, dt)
            if name != self.stages(setup)[-1]:
                return st
            before = st.tune

            def tune(sc):
                sc = before(sc) if before is not None else sc
                return dataclasses.replace(sc, params=sc.params.set(
                    dt=jnp.asarray(factor * sc.dt_crit, sc.params.dt.dtype)))

            records = tuple(st.records) + (LEDGER_RECORDS if ledger else ())
            return dataclasses.replace(st, tune=tune, records=records)

    return Raised(**{f.name: getattr(test, f.name) for f in dataclasses.fields(test)})


def case(kind: str, steps: int, every: int):
    """(test, set-up with the loading's own time step fixed) of a small run."""
    if kind == "compression":
        test = Uniaxial("compression")
        setup = Setup(load(SMALL_2D), beta=0.1, loading=Loading(
            max_steps=steps, stop_fraction=0.0, record_every=every))
    else:
        test = Brazilian()
        setup = Setup(shipped_disk(0), beta=0.1, loading=dataclasses.replace(
            default_loading(), max_steps=steps, stop_fraction=0.0, record_every=every))
    # the time step the run would take (safety × dt_crit), fixed so that raising it in the
    # loading scene's tune hook does not feed back into the build
    return test, setup.replace(dt=runner.time_step(test, setup)[0])


@pytest.fixture
def past_the_door(monkeypatch):
    """The runner's ``run_batch`` with the time-step check off."""
    monkeypatch.setattr(runner, "run_batch", functools.partial(run_batch, check_dt=False))


@pytest.mark.parametrize("kind", ["compression", "brazilian"])
def test_a_time_step_raised_after_the_build_is_refused_before_any_compute(kind, tmp_path):
    test, setup = case(kind, 400, 2)
    with pytest.raises(ValueError, match=r"dt = .* s is above the scene's critical time step "
                                         r".* s \(set after the build\?\)"):
        run_test(raised(test, 1.5), setup, save_state=tmp_path / "s.nc")
    assert not list(tmp_path.iterdir())


def _stopped(err: SimulationUnstable, code: int, every: int, max_broken: int | None = None):
    """The error names its step and cause; the runner kept the records up to the step as a
    result marked unstable, finite, with at most ``max_broken`` bonds broken."""
    assert err.step > 0 and f"step {err.step}" in str(err)
    assert err.cause.startswith(CAUSES[code])
    ds = err.result
    assert ds is not None and ds.attrs["unstable"] == 1
    assert ds.attrs["stopped_by"] == f"unstable at step {err.step}: {err.cause}"
    assert ds.sizes["record"] == len(err.records["step"]) >= 1
    assert int(ds.step[-1]) <= err.step  # the state after err.step steps went bad
    assert len(err.records["step"]) == err.step // every
    assert np.all(np.isfinite(ds.kinetic_energy.values))
    if max_broken is not None:
        assert int(ds.n_broken[-1]) <= max_broken


# the Brazilian case in the slow run: the same stop on the compression case by default
@pytest.mark.parametrize(("kind", "factor"), [("compression", 4.0), pytest.param(
    "brazilian", 6.0, marks=pytest.mark.slow)])
def test_a_blow_up_past_the_door_stops_with_its_step_cause_and_records(kind, factor,
                                                                      past_the_door):
    """4 and 6 × dt_crit: particles are driven half a radius into each other within tens of
    steps (measured: steps 13 and 8); recorded every 2 steps, the records before it are
    kept. The cause is named, but it comes late in the compression: its last record (step
    12) already counts 373 of its 377 bonds broken (measured)."""
    test, setup = case(kind, 400, 2)
    with pytest.raises(SimulationUnstable) as info:
        run_test(raised(test, factor), setup)
    _stopped(info.value, CAUSE_PAIR_OVERLAP, 2)


@pytest.mark.parametrize(("kind", "factor"), [("compression", 3.0), ("brazilian", 2.5)])
def test_a_bounded_blow_up_is_stopped_by_the_energy_cause_with_the_ledger(kind, factor,
                                                                         past_the_door):
    """3 and 2.5 × dt_crit with the ledger records added: the kinetic energy passes 100 ×
    what the loading supplied within a few steps (measured, recorded every 100 steps: steps
    4 and 14)."""
    test, setup = case(kind, 400, 2)
    with pytest.raises(SimulationUnstable) as info:
        run_test(raised(test, factor, ledger=True), setup)
    _stopped(info.value, CAUSE_ENERGY, 2, max_broken=setup.specimen.n_bonds // 10)
    assert info.value.step < 40


@pytest.mark.parametrize(("kind", "factor"), [("compression", 3.0), pytest.param(
    "brazilian", 2.5, marks=pytest.mark.slow)])  # the Brazilian case in the slow run
def test_a_bounded_blow_up_without_the_ledger_stops(kind, factor, past_the_door):
    """The cases above with the lab tests' own records, 4,000 steps recorded every 100.
    Without the records' energy cause (jaxdem.labtests.energy) they ran to step 4,000
    (measured: the compression with 263 of 377 bonds broken and a kinetic energy of 21.1 J
    at the first record, 1.1e-3 J at most in the same run at 1.0 × dt_crit; the Brazilian
    test with 182 of 385 broken and up to 13.9 J, 1.5e-4 J at 1.0 × dt_crit). Now the
    kinetic-energy records are checked against the loading's work after every chunk: the
    run stops with the energy cause at the first record over the bound, its records kept."""
    test, setup = case(kind, 4000, 100)
    with pytest.raises(SimulationUnstable) as info:
        run_test(raised(test, factor), setup)
    err = info.value
    _stopped(err, CAUSE_ENERGY, 100)
    assert "read from the kinetic-energy records" in err.cause
    assert err.step <= 50 * 100  # within the first chunk of 50 records


def test_cumulative_work_of_a_linear_spring_is_half_k_u_squared():
    """The trapezoid rule is exact for a linear load: W = ½ k u² at every record (the first
    record at the start, u = 0)."""
    from jaxdem.labtests.energy import cumulative_work

    u = np.linspace(0.0, 1e-3, 40)
    k = 3e8
    np.testing.assert_allclose(cumulative_work(k * u, u), 0.5 * k * u**2, rtol=1e-12)
