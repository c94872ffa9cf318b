"""The time–error front's bookkeeping (jaxdem.studies.accuracy) on synthetic records, and the
accuracy knobs exposed in the scene and loading builders (a two-disk scene)."""

from __future__ import annotations

import math
import types

import numpy as np
import pytest

from jaxdem.studies import accuracy as acc


def _fake_runner(calls: list):
    """A runner whose UTS moves with the velocity and the safety factor, and whose cost is the
    number of steps a real run would take (∝ 1 / (velocity × safety))."""

    def runner(scene: str, setting: dict) -> dict:
        calls.append(dict(setting))
        v, s = setting["velocity_factor"], setting["safety"]
        steps = int(1e4 / (v * s))
        return dict(scene=scene, setting=dict(setting),
                    values={"UTS": 7e6 * (1.0 + 0.05 * v + 0.01 * s)}, steps=steps,
                    steps_to_stop=steps, stepping_time_s=steps * 1e-4, wall_time_s=1.0)

    return runner


def test_front_errors_are_against_the_reference():
    calls: list = []
    knobs = {"velocity_factor": (0.5, 2.0), "safety": (0.4,)}
    rows = acc.front("uts2d", knobs, runner=_fake_runner(calls))
    ref_setting = acc.reference_setting("uts2d")
    assert rows[0]["knob"] == "reference" and rows[0]["setting"] == ref_setting
    assert rows[1]["knob"] == "default" and rows[1]["setting"] == acc.default_setting("uts2d")
    assert [r["knob"] for r in rows[2:]] == ["velocity_factor", "velocity_factor", "safety"]
    ref = 7e6 * (1.0 + 0.05 * 0.25 + 0.01 * 0.2)
    for r in rows:
        v = r["values"]["UTS"]
        assert r["rel_error"]["UTS"] == pytest.approx(abs(v - ref) / ref, rel=1e-12)
        assert r["max_rel_error"] == r["rel_error"]["UTS"]
    assert rows[0]["rel_error"]["UTS"] == 0.0
    assert len(calls) == 5  # reference, default, three variations
    # a second front from the reference reuses the reference record and what is done
    done = {("uts2d", acc.setting_key(r["setting"])): r for r in rows}
    more = acc.front("uts2d", {"dtype": ("float32",)}, "reference", reference=rows[0],
                     runner=_fake_runner(calls), done=done)
    assert [r["knob"] for r in more] == ["reference", "dtype"]
    assert more[1]["base"] == "reference" and more[1]["setting"]["safety"] == 0.2
    assert len(calls) == 6


def test_failed_run_is_kept_with_infinite_error():
    def runner(scene, setting):
        if setting["safety"] == 1.0:
            raise RuntimeError("simulation became unstable at step 12")
        return _fake_runner([])(scene, setting)

    rows = acc.front("uts2d", {"safety": (1.0,)}, runner=runner)
    bad = rows[-1]
    assert "unstable" in bad["failed"] and math.isinf(bad["max_rel_error"])


def _rec(scene: str, errs: dict, cost: float, **knobs) -> dict:
    return dict(scene=scene, setting=acc.make_setting(scene, **knobs), values={},
                rel_error=errs, stepping_time_s=cost, steps=int(cost * 1e4),
                steps_to_stop=int(cost * 1e4), wall_time_s=cost)


def test_pick_is_the_fastest_setting_under_the_threshold_in_every_scene():
    recs = [
        _rec("ucs2d", {"E": 0.0, "UCS": 0.0}, 100.0, safety=0.2, velocity_factor=0.25,
             ramp_steps=32_000),
        _rec("uts2d", {"UTS": 0.0}, 50.0, safety=0.2, velocity_factor=0.25,
             ramp_steps=32_000),
        _rec("ucs2d", {"E": 0.001, "UCS": 0.015}, 10.0, velocity_factor=0.5),
        _rec("uts2d", {"UTS": 0.019}, 5.0, velocity_factor=0.5),
        # faster, but over 2 % in one scene
        _rec("ucs2d", {"E": 0.001, "UCS": 0.001}, 2.0, velocity_factor=2.0),
        _rec("uts2d", {"UTS": 0.03}, 1.0, velocity_factor=2.0),
        # fastest of all, but never run for uts2d
        _rec("ucs2d", {"E": 0.0, "UCS": 0.0}, 0.5, record_every=400),
        # a NaN error (not measured) never qualifies
        _rec("ucs2d", {"E": math.nan, "UCS": 0.0}, 0.1, safety=1.0),
        _rec("uts2d", {"UTS": 0.0}, 0.1, safety=1.0),
    ]
    best = acc.pick(recs, 0.02)
    assert best["setting"]["velocity_factor"] == 0.5 and best["cost"] == pytest.approx(15.0)
    assert set(best["records"]) == {"ucs2d", "uts2d"}
    # one scene alone: its fastest record under 2 %
    assert acc.pick(recs, 0.02, scenes=["ucs2d"])["setting"]["record_every"] == 400
    assert acc.pick(recs, 0.001)["setting"]["safety"] == 0.2
    assert acc.pick(recs, 0.0) is None
    assert acc.setting_cost(recs, acc.reference_setting("ucs2d")) == pytest.approx(150.0)
    with pytest.raises(ValueError, match="cost must be one of"):
        acc.pick(recs, cost="seconds")


def _uts(value: float, cost: float, **knobs) -> dict:
    ref = 100.0
    return dict(scene="uts2d", setting=acc.make_setting("uts2d", **knobs),
                values={"UTS": value}, rel_error={"UTS": abs(value - ref) / ref},
                stepping_time_s=cost, steps=int(cost), steps_to_stop=int(cost),
                wall_time_s=cost)


def test_combined_fixes_failing_defaults_and_adds_knobs_that_barely_move_them():
    recs = [
        _uts(103.0, 10.0),  # the defaults: 3 % off the reference
        _uts(100.5, 40.0, velocity_factor=0.25),
        _uts(101.0, 20.0, velocity_factor=0.5),  # the cheapest fix
        _uts(103.1, 9.8, skin=0.3),  # saves less than the timing margin
        _uts(103.5, 6.0, record_every=400),  # 0.5 % from the defaults: taken
        _uts(105.0, 5.0, safety=1.0),  # 1.9 % from the defaults: not taken
        _uts(103.2, 20.0, density_scale=4.0),  # dearer than the defaults
    ]
    cand = acc.combined(recs, 0.02, margin=0.1)
    assert cand == acc.make_setting("uts2d", velocity_factor=0.5, record_every=400)
    assert acc.combined(recs, 0.02, margin=0.0)["skin"] == 0.3
    assert acc.combined(recs, 0.02, margin=0.1, own=0.03)["safety"] == 1.0
    held = acc.combined(recs, 0.02, margin=0.1, hold=("record_every",))
    assert held == acc.make_setting("uts2d", velocity_factor=0.5)
    held = acc.combined(recs, 0.02, margin=0.1, hold=("velocity_factor",))  # no fix left
    assert held == acc.make_setting("uts2d", record_every=400)
    assert acc.departure(recs, "safety", 1.0, ["uts2d"]) == pytest.approx(2.0 / 103.0)
    assert math.isinf(acc.departure(recs, "safety", 0.4, ["uts2d"]))  # never run
    # defaults under the threshold: every knob's cheapest value under it
    ok = [_uts(101.0, 10.0), _uts(101.9, 5.0, safety=1.0), _uts(102.5, 2.0, record_every=400),
          _uts(100.5, 20.0, velocity_factor=0.5)]
    assert acc.combined(ok, 0.02, margin=0.1) == acc.make_setting("uts2d", safety=1.0)
    with pytest.raises(ValueError, match="defaults were not run"):
        acc.combined(ok[1:], 0.02)


def test_unknown_knobs_and_bad_values_are_refused():
    with pytest.raises(ValueError, match=r"unknown knob\(s\) \['timestep'\]"):
        acc.make_setting("ucs2d", timestep=0.5)
    with pytest.raises(ValueError, match="unknown knob"):
        acc.front("ucs2d", {"platen_speed": (1.0,)}, runner=_fake_runner([]))
    with pytest.raises(ValueError, match="unknown knob"):
        acc.variations("bts2d", {"skin": (0.2,), "cfl": (1,)})
    with pytest.raises(ValueError, match="scene must be one of"):
        acc.make_setting("ucs3d")
    with pytest.raises(ValueError, match="dtype"):
        acc.make_setting("ucs2d", dtype="float16")
    with pytest.raises(ValueError, match="safety"):
        acc.make_setting("ucs2d", safety=1.5)
    with pytest.raises(ValueError, match="rebuild_at"):
        acc.make_setting("bts2d", rebuild_at=0.0)
    with pytest.raises(ValueError, match="density_scale"):
        acc.make_setting("uts2d", density_scale=0.5)


def test_settings_map_onto_the_loading():
    ld = acc.loading("bts2d", acc.reference_setting("bts2d"))
    assert ld.velocity == pytest.approx(0.25 * 0.025) and ld.safety == pytest.approx(0.2)
    assert ld.ramp_steps == 32_000 and ld.skin is None and ld.seating_stress > 0
    ld = acc.loading("ucs2d", acc.make_setting("ucs2d", skin=0.3, density_scale=4.0))
    assert ld.velocity == 0.05 and ld.skin == 0.3 and ld.density_scale == 4.0


def test_density_scale_and_rebuild_test_in_the_scene():
    """Two bonded disks: density scaling multiplies the critical (and default) step, the
    rebuild test reaches the neighbor spec and moves the rebuild threshold."""
    from jaxdem.engine.scene import build_scene
    from jaxdem.labtests.loading import Loading
    from jaxdem.physics import neighbors as nbl
    from jaxdem.physics.particles import make_particles

    r = 1.23e-3
    pos = np.array([[0.0, 0.0], [2 * r, 0.0]])
    p = make_particles(pos, [r, r])
    plain = build_scene(p, np.array([[0, 1]]), free_contacts=False)
    scaled = build_scene(p, np.array([[0, 1]]), free_contacts=False, density_scale=4.0)
    assert scaled.dt_crit == pytest.approx(4.0 * plain.dt_crit, rel=1e-12)
    assert float(scaled.params.dt) == pytest.approx(4.0 * float(plain.params.dt), rel=1e-12)
    assert float(scaled.state.particles.mass[0]) == pytest.approx(
        16.0 * float(plain.state.particles.mass[0]), rel=1e-9)
    with pytest.raises(ValueError, match="give one"):
        build_scene(p, np.array([[0, 1]]), free_contacts=False, mass_scaling=True, dt=1e-8,
                    density_scale=2.0)
    spec = nbl.NeighborSpec(skin=1e-4, cutoff=4 * r, origin=(0.0, 0.0), box=(1.0, 1.0),
                            capacity=8, rebuild_at=0.25)
    fc = types.SimpleNamespace(ref_position=pos)
    moved = pos + np.array([[0.3e-4, 0.0], [0.0, 0.0]])
    assert bool(nbl.rebuild_due(spec, fc, moved))
    assert not bool(nbl.rebuild_due(nbl.NeighborSpec(**{**spec.__dict__, "rebuild_at": 0.5}),
                                    fc, moved))
    kw = Loading(skin=0.2, rebuild_at=0.25, density_scale=2.0).scene_kwargs(np.array([r, r]))
    assert kw == dict(density_scale=2.0, rebuild_at=0.25, skin=pytest.approx(0.2 * r),
                time_step="pfc")
    assert Loading().scene_kwargs(np.array([r]))["skin"] is None
