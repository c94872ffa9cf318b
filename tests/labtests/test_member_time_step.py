"""Members of one batch at their own time steps (issue 20): a batch of two members whose solo
time steps differ (the shipped 40 mm disk and the same disk 1.69 times as dense, a step 1.3
times as long) gives each member the records of its run alone, at its own step, in one
compiled program; batch padding (fixed ghosts and their bonds) does not lower a member's
step."""

import numpy as np
import pytest
from helpers import shipped_disk

from jaxdem.engine.scene import build_scene
from jaxdem.labtests import Brazilian, Setup
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.runner import run_test, run_tests, stage_scene
from jaxdem.physics.particles import make_particles, prescribe
from jaxdem.specimens.assembly import Assembly
from jaxdem.specimens.disks import pad

STEPS = 2000
HEAVIER = 1.69  # density factor of the second member: its PFC step is 1.3 x the first's
# A batch member and its lone run are not bitwise equal on every CPU (the vmapped program
# rounds differently), and the seating disk's contacts amplify any roundoff: one ulp in one
# coordinate of a lone run moves its force records by up to ~1e-3 of their largest value
# by step 2,000, with no bond broken (docs/engine_notes.md, "Batch members and lone runs").
EARLY = 300  # [steps] records compared at roundoff level
CHAOS = 1e-2  # relative tolerance of the whole record and the peak


def _denser(a: Assembly, factor: float) -> Assembly:
    return Assembly(a.position, a.radius, a.bonds, a.density * factor, dict(a.info))


def _loading() -> Loading:
    return Loading(velocity=0.1, ramp_steps=500, max_steps=STEPS, record_every=100)


@pytest.fixture(scope="module")
def pair():
    """The two members run alone and as one batch."""
    disk = shipped_disk(0)
    setups = [Setup(disk, loading=_loading()),
              Setup(_denser(disk, HEAVIER), seed=1, loading=_loading())]
    alone = [run_test(Brazilian(), s) for s in setups]
    batch = run_tests(Brazilian(), setups)
    return setups, alone, batch


def test_each_member_of_a_batch_runs_at_its_own_time_step_as_alone(pair):
    """The members' steps, times and records are those of their runs alone."""
    _, alone, batch = pair
    dts = [ds.attrs["dt_s"] for ds in batch]
    assert dts[1] / dts[0] == pytest.approx(np.sqrt(HEAVIER), rel=1e-12)
    for one, ds in zip(alone, batch, strict=True):
        assert ds.attrs["batch_size"] == 2
        assert ds.attrs["dt_s"] == one.attrs["dt_s"]
        np.testing.assert_array_equal(ds["step"].values, one["step"].values)
        assert ds.sizes["record"] == STEPS // 100
        np.testing.assert_allclose(ds["time"].values, ds["step"].values * ds.attrs["dt_s"],
                                   rtol=1e-15)
        early = one["step"].values <= EARLY
        assert early.sum() >= 3
        for v in ("force", "displacement"):
            top = float(np.max(np.abs(one[v].values)))
            assert top > 0
            # roundoff-level until the contacts' chaos amplifies it: a member at another
            # member's step (1.3x apart) would be off by tens of % from the first record
            np.testing.assert_allclose(ds[v].values[early], one[v].values[early], rtol=1e-9,
                                       atol=1e-9 * top)
            np.testing.assert_allclose(ds[v].values, one[v].values, rtol=0,
                                       atol=CHAOS * top)
        assert ds.attrs["bts_peak_pa"] == pytest.approx(one.attrs["bts_peak_pa"], rel=CHAOS)
    # the longer step moves the walls further in the same steps: the members differ
    travel = [float(ds["displacement"].values[-1]) for ds in batch]
    assert travel[1] / travel[0] == pytest.approx(np.sqrt(HEAVIER), rel=0.05)


def test_a_batch_of_other_time_steps_compiles_nothing_new(pair):
    """The time step is a traced parameter: members of other steps (denser disks) reuse the
    batch's compiled chunks."""
    setups, _, first = pair
    others = [s.replace(specimen=_denser(s.specimen, 2.0)) for s in setups]
    again = run_tests(Brazilian(), others)
    for ds, before in zip(again, first, strict=True):
        assert ds.attrs["dt_s"] == pytest.approx(before.attrs["dt_s"] * np.sqrt(2.0),
                                                 rel=1e-12)
        assert ds.attrs["compile_s"] == 0.0


def test_padding_ghosts_do_not_lower_a_members_time_step():
    """Two ghosts holding 60 ghost bonds each would set the PFC step (their springs' sum); left
    out as padding, the padded disk keeps the step of the disk alone. A padding particle
    that is not held fixed is refused."""
    disk = shipped_disk(0)
    alone = stage_scene(Brazilian(), Setup(disk, loading=_loading()))[0]
    p, ghosts, extra = pad(disk, disk.n_particles + 2, disk.n_bonds + 120)
    padded = stage_scene(Brazilian(), Setup(p, loading=_loading(), ghosts=ghosts,
                                            padded_bonds=extra))[0]
    assert float(padded.params.dt) == float(alone.params.dt)
    parts = make_particles(p.position, p.radius, density=p.density)
    mask = np.arange(p.n_particles) >= disk.n_particles
    held = prescribe(parts, mask, (0.0, 0.0))
    counted = build_scene(held, p.bonds, free_contacts=False)
    assert counted.dt_crit < 0.9 * build_scene(held, p.bonds, free_contacts=False,
                                               padding=mask).dt_crit
    with pytest.raises(ValueError, match="padding: particle 0 is not held fixed"):
        build_scene(held, p.bonds, free_contacts=False, padding=np.arange(p.n_particles) < 1)
    with pytest.raises(ValueError, match="padding must be a bool mask"):
        build_scene(held, p.bonds, free_contacts=False, padding=mask[:-1])
