"""Run time against error (issue 5 §3): how the accuracy knobs of a quasi-static test move
its measured properties, and what they cost.

Three scenes, each on a small fixed 2D specimen with Table 2.1 micro-parameters, Table 2.2
bond strengths at β = 0.1 (the softening branch compiled) and bond-strength seed 0:

* ``ucs2d``: unconfined compression (:func:`jaxdem.labtests.uniaxial.uniaxial`) of the shipped
  25 × 50 mm rectangle ``data/specimens/rect2d_25x50mm_seed0.nc`` (198 disks, 349 bonds); measures
  E (pre-peak fit over 10–50 % of the peak) and the UCS (peak axial stress);
* ``uts2d``: direct tension of the same rectangle by grips; measures the UTS;
* ``bts2d``: the Brazilian test (:mod:`jaxdem.labtests.brazilian`: seating at 0.02 MPa, then
  walls at
  ±V/2 with friction 0.5) of a 40 mm disk carved from a dense random packing
  (``disk_specimen(0.04, packing='pack', seed=0)``); measures the BTS (peak 2P/(πDt)).

A *setting* gives every knob (:data:`KNOBS`): the time-step ``safety`` factor, the platen
(grip, wall) ``velocity_factor`` over the scene's default speed (0.05 m/s uniaxial, 0.025 m/s
per Brazilian wall), its ``ramp_steps``, ``density_scale`` (density scaling, ×s on the time
step), ``dtype``, the neighbor ``skin`` (in mean radii) and its rebuild test ``rebuild_at``
(the fraction of the skin a particle may move between rebuilds), and ``record_every``. The
errors of a setting are relative to the converged :func:`reference_setting` (float64, a
quarter of the default safety factor, a quarter of the default speed, a long ramp).

Cost is kept twice: the stepping time measured (compilation apart; on a loaded machine this
is noisy) and the steps, which do not depend on the machine's load: ``steps`` the steps run
(the loop checks the stop condition every chunk of 50 records, so a run overshoots its stop
by up to a chunk) and ``steps_to_stop`` the step of the first record at which the stop
condition held (what a per-record check would have run).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Iterable, Mapping

import jax.numpy as jnp
import numpy as np

from jaxdem.common.validation import check_range
from jaxdem.labtests.brazilian import Brazilian
from jaxdem.labtests.brazilian import default_loading as brazilian_loading
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.result import result_dataset
from jaxdem.labtests.runner import run_staged
from jaxdem.labtests.setup import Setup
from jaxdem.labtests.uniaxial import uniaxial
from jaxdem.specimens.assembly import load
from jaxdem.specimens.disks import disk_specimen
from jaxdem.specimens.shipped import shipped_path

SCENES = ("ucs2d", "uts2d", "bts2d")
PROPERTIES = {"ucs2d": ("E", "UCS"), "uts2d": ("UTS",), "bts2d": ("BTS",)}
KNOBS = ("safety", "velocity_factor", "ramp_steps", "density_scale", "dtype", "skin",
         "rebuild_at", "record_every", "time_step")
# knobs added after the first fronts were written, with the value the runs before had
LATER_KNOBS = {"time_step": "pfc"}
DTYPES = ("float64", "float32")
COSTS = ("stepping_time_s", "steps", "steps_to_stop", "wall_time_s")
BETA = 0.1
SEED = 0
DISK_DIAMETER = 0.04  # [m]
RECT_FILE = "rect2d_25x50mm_seed0.nc"  # a shipped specimen (jaxdem.specimens.shipped)

# One knob at a time around a base setting (the values of the front of issue 5 §3).
VARIATIONS: dict[str, tuple] = {
    "safety": (0.4, 0.6, 1.0),
    "velocity_factor": (0.25, 0.5, 2.0, 4.0),
    "ramp_steps": (0, 500, 8000),
    "density_scale": (2.0, 4.0, 8.0),
    "dtype": ("float32",),
    "skin": (0.05, 0.3),
    "rebuild_at": (0.25, 1.0),
    "record_every": (25, 50, 200, 400),
}
# the spectral rule is measured over its own safety factors (sweeps/spectral_front.py): the
# defaults' safety factor is PFC's and may exceed what the spectral rule allows


def _check_scene(scene: str) -> None:
    if scene not in SCENES:
        raise ValueError(f"scene must be one of {SCENES}, got {scene!r}")


def _base_loading(scene: str):
    """The project's default loading of ``scene``."""
    _check_scene(scene)
    return brazilian_loading() if scene == "bts2d" else Loading()


def default_setting(scene: str) -> dict:
    """The knobs as the project's defaults set them for ``scene`` (float64; the loading of
    :class:`jaxdem.labtests.loading.Loading` or
    :func:`jaxdem.labtests.brazilian.default_loading`)."""
    ld = _base_loading(scene)
    return dict(safety=ld.safety, velocity_factor=1.0, ramp_steps=ld.ramp_steps,
                density_scale=ld.density_scale, dtype="float64",
                skin=0.1 if ld.skin is None else ld.skin, rebuild_at=ld.rebuild_at,
                record_every=ld.record_every, time_step=ld.time_step)


def reference_setting(scene: str) -> dict:
    """The converged reference: float64, safety factor 0.25 × the default (0.2), platens at
    0.25 × the default speed, ramped over 16 × the default steps (32,000: the ramp covers the
    same platen travel as the default's, at 1/16 of its acceleration)."""
    d = default_setting(scene)
    return {**d, "safety": 0.25 * d["safety"], "velocity_factor": 0.25,
            "ramp_steps": 16 * d["ramp_steps"]}


def make_setting(scene: str, base: Mapping | str = "default", **knobs) -> dict:
    """A complete setting for ``scene``: ``base`` ('default', 'reference' or a setting) with
    ``knobs`` changed; an unknown knob name or a bad value is refused (``ValueError``)."""
    _check_scene(scene)
    if isinstance(base, str):
        if base not in ("default", "reference"):
            raise ValueError(f"base must be 'default', 'reference' or a setting, got {base!r}")
        base = default_setting(scene) if base == "default" else reference_setting(scene)
    unknown = sorted(set(base) - set(KNOBS)) + sorted(set(knobs) - set(KNOBS))
    if unknown:
        raise ValueError(f"unknown knob(s) {unknown}; the knobs are {KNOBS}")
    s = {**base, **knobs}
    missing = [k for k in KNOBS if k not in s]
    if missing:
        raise ValueError(f"setting lacks knob(s) {missing}")
    if s["dtype"] not in DTYPES:
        raise ValueError(f"dtype must be one of {DTYPES}, got {s['dtype']!r}")
    check_range("velocity_factor", s["velocity_factor"], 0.0, 100.0, low_open=True)
    loading(scene, s)  # the Loading checks the other knobs' ranges
    return {k: s[k] for k in KNOBS}


def loading(scene: str, setting: Mapping):
    """The :class:`jaxdem.labtests.loading.Loading` of ``setting`` for ``scene``; the step limits
    (``max_steps``, ``confine_steps``) grow with the steps a slower platen or a smaller
    safety factor needs."""
    ld = _base_loading(scene)
    slower = max(1.0, ld.safety / (float(setting["safety"]) * float(setting["velocity_factor"])))
    return dataclasses.replace(
        ld, max_steps=int(math.ceil(ld.max_steps * slower)),
        confine_steps=int(math.ceil(ld.confine_steps * slower)),
        velocity=ld.velocity * float(setting["velocity_factor"]),
        safety=float(setting["safety"]), ramp_steps=int(setting["ramp_steps"]),
        record_every=int(setting["record_every"]),
        density_scale=float(setting["density_scale"]),
        skin=None if setting["skin"] == 0.1 else float(setting["skin"]),
        rebuild_at=float(setting["rebuild_at"]),
        time_step=str(setting.get("time_step", LATER_KNOBS["time_step"])))


def setting_key(setting: Mapping) -> tuple:
    """A hashable key of a setting (knob values in :data:`KNOBS` order; a knob added after a
    record was written takes its value of then, :data:`LATER_KNOBS`)."""
    return tuple(setting[k] if k in setting else LATER_KNOBS[k] for k in KNOBS)


@functools.lru_cache(maxsize=4)
def specimen(scene: str):
    """The fixed specimen of ``scene`` (see the module docstring)."""
    _check_scene(scene)
    if scene == "bts2d":
        return disk_specimen(DISK_DIAMETER, dim=2, seed=0, packing="pack")
    return load(shipped_path(RECT_FILE))


def steps_to_stop_uniaxial(step: np.ndarray, stress: np.ndarray, fraction: float) -> int:
    """Step of the first record at which the uniaxial stop rule holds
    (:meth:`jaxdem.labtests.uniaxial.Uniaxial.stop`; stress in
    the loading sense past its positive peak and below ``fraction`` of it); the last record's
    step when it never held."""
    for i in range(len(stress)):
        s = stress[: i + 1]
        top = s.max(initial=0.0)
        if top > 0 and int(np.argmax(s)) < i and s[i] < fraction * top:
            return int(step[i])
    return int(step[-1]) if len(step) else 0


def steps_to_stop(rec: dict, stop: Callable[[dict], bool]) -> int:
    """Step of the first record at which ``stop`` holds on the records so far; the last
    record's step when it never held."""
    n = len(rec["step"])
    for i in range(n):
        if stop({k: v[: i + 1] for k, v in rec.items()}):
            return int(rec["step"][i])
    return int(rec["step"][-1]) if n else 0


def _brazilian(a, setting: Mapping, ld, dtype) -> tuple:
    """The single-disk Brazilian test (seat, then load; :func:`jaxdem.labtests.runner.run_staged`)
    with each stage's run kept. Returns (Dataset, seating RunResult, loading RunResult, stop
    condition)."""
    t0 = time.perf_counter()
    test = Brazilian()
    setup = Setup(a, beta=BETA, seed=SEED, loading=ld, dtype=str(jnp.dtype(dtype)))
    ((r2, g, stages),) = run_staged(test, [setup])
    ds = result_dataset(test, setup, r2, g, stages, time.perf_counter() - t0)
    return ds, stages["seating"], r2, test.stop(setup, g)


def run_setting(scene: str, setting: Mapping | None = None, assembly=None) -> dict:
    """Run ``scene`` once with ``setting`` (default :func:`default_setting`) and return a
    record: the setting, the measured ``values`` (E and UCS [Pa] for 'ucs2d', UTS for
    'uts2d', BTS for 'bts2d'), ``steps`` (all stages), ``steps_to_stop``, the particle and
    bond counts, ``wall_time_s`` (all of it: building, compiling, stepping, read-outs),
    ``stepping_time_s`` (stepping only, all stages), ``compile_s``, the time step and how
    the run stopped. ``assembly`` replaces the fixed specimen (tests)."""
    setting = make_setting(scene, setting if setting is not None else "default")
    a = specimen(scene) if assembly is None else assembly
    ld = loading(scene, setting)
    dtype = jnp.float32 if setting["dtype"] == "float32" else jnp.float64
    t0 = time.perf_counter()
    if scene == "bts2d":
        ds, r1, r2, stop = _brazilian(a, setting, ld, dtype)
        at = ds.attrs
        values = {"BTS": float(at["bts_peak_pa"])}
        steps = r1.steps + r2.steps
        to_stop = r1.steps + steps_to_stop(r2.records, stop)
        stepping = r1.wall_time_s + r2.wall_time_s
        compile_s = r1.compile_s + r2.compile_s
        stopped_by = r2.stopped_by
        extra = dict(seating_steps=r1.steps)
    else:
        mode = "compression" if scene == "ucs2d" else "tension"
        ds = uniaxial(a, mode=mode, beta=BETA, seed=SEED, loading=ld, dtype=dtype,
                      softening=True)
        at = ds.attrs
        sign = 1.0 if mode == "compression" else -1.0
        values = ({"E": float(at["young_modulus_pa"]), "UCS": float(at["peak_stress_pa"])}
                  if scene == "ucs2d" else {"UTS": float(at["peak_stress_pa"])})
        steps = int(at["steps"])
        to_stop = steps_to_stop_uniaxial(ds["step"].values, sign * ds["axial_stress"].values,
                                         ld.stop_fraction)
        stepping = float(at["stepping_time_s"])
        compile_s = float(at["compile_s"])
        stopped_by = str(at["stopped_by"])
        extra = {}
    if stopped_by != "stop condition":  # the peak may lie beyond the run
        raise RuntimeError(f"{scene}: {steps} steps (max_steps) ran out before the stop "
                           "condition held")
    return dict(scene=scene, setting=dict(setting), values=values, steps=int(steps),
                steps_to_stop=int(to_stop), n_particles=int(a.n_particles),
                n_bonds=int(a.n_bonds), n_records=int(ds.sizes["record"]),
                wall_time_s=time.perf_counter() - t0, stepping_time_s=float(stepping),
                compile_s=float(compile_s), dt_s=float(at["dt_s"]),
                velocity_m_s=float(ld.velocity), stopped_by=stopped_by, **extra)


def relative_errors(values: Mapping[str, float], reference: Mapping[str, float]
                    ) -> dict[str, float]:
    """|x − x_ref| / |x_ref| for every property of ``reference`` (NaN where ``values`` lacks
    it, or either is not finite)."""
    out = {}
    for k, ref in reference.items():
        v = values.get(k, math.nan)
        ok = math.isfinite(v) and math.isfinite(ref) and ref != 0
        out[k] = abs(v - ref) / abs(ref) if ok else math.nan
    return out


def max_error(rec: Mapping) -> float:
    """The largest relative error of a record (inf when any is NaN: not measured)."""
    errs = list(rec.get("rel_error", {}).values())
    if not errs or any(not math.isfinite(e) for e in errs):
        return math.inf
    return max(errs)


def _failed(scene: str, setting: Mapping, err: Exception) -> dict:
    return dict(scene=scene, setting=dict(setting), values={p: math.nan for p in
                                                            PROPERTIES[scene]},
                failed=f"{type(err).__name__}: {err}", steps=0, steps_to_stop=0,
                stepping_time_s=math.nan, wall_time_s=math.nan)


def variations(scene: str, knobs: Mapping[str, Iterable] | None = None,
               base: str = "default") -> list[tuple[str, dict]]:
    """(knob, setting) pairs: ``base`` with one knob at a time at each of its values in
    ``knobs`` (default :data:`VARIATIONS`); values equal to the base's are skipped."""
    knobs = VARIATIONS if knobs is None else knobs
    unknown = sorted(set(knobs) - set(KNOBS))
    if unknown:
        raise ValueError(f"unknown knob(s) {unknown}; the knobs are {KNOBS}")
    b = make_setting(scene, base)
    out = []
    for k, vals in knobs.items():
        for v in vals:
            if v != b[k]:
                out.append((k, make_setting(scene, b, **{k: v})))
    return out


def front(scene: str, knobs: Mapping[str, Iterable] | None = None, base: str = "default",
          runner: Callable[[str, dict], dict] = run_setting, reference: Mapping | None = None,
          done: Mapping[tuple, dict] | None = None,
          on_record: Callable[[dict], None] | None = None) -> list[dict]:
    """The time–error front of ``scene``: the reference run, the ``base`` run ('default' or
    'reference') and one run per value of one knob at a time (:func:`variations`), each
    record with ``rel_error`` per property against the reference, ``max_rel_error``, the
    ``knob`` it varies ('reference', 'default', or a knob name) and its ``base``.

    ``runner(scene, setting)`` runs one setting (default :func:`run_setting`); a run that
    raises is kept as a failed record (errors NaN). ``reference`` a reference record already
    run; ``done`` records already run, keyed by (scene, :func:`setting_key`), are reused;
    ``on_record`` is called with every new record (e.g. to write progress)."""
    _check_scene(scene)
    done = {} if done is None else done

    def one(setting: dict) -> dict:
        key = (scene, setting_key(setting))
        if key in done:
            return dict(done[key])
        try:
            rec = runner(scene, setting)
        except Exception as e:  # an unstable or unfinished run is a point of the front
            rec = _failed(scene, setting, e)
        if on_record is not None:
            on_record(rec)
        return rec

    ref_setting = make_setting(scene, "reference")
    ref = dict(reference) if reference is not None else one(ref_setting)
    if ref.get("failed") or ref["setting"] != ref_setting:
        raise RuntimeError(f"the reference run of {scene} is not usable: "
                           f"{ref.get('failed', ref['setting'])}")
    todo = [("reference", ref_setting)]
    if base == "default":
        todo.append(("default", make_setting(scene, "default")))
    todo += variations(scene, knobs, base)
    return [annotated(ref if knob == "reference" else one(setting), ref, knob,
                      knob if knob in ("reference", "default") else base)
            for knob, setting in todo]


def annotated(rec: Mapping, reference: Mapping, knob: str, base: str) -> dict:
    """A copy of run record ``rec`` with the ``knob`` it varies, its ``base``, ``rel_error``
    per property against the ``reference`` record and ``max_rel_error``."""
    if rec["scene"] != reference["scene"]:
        raise ValueError(f"a {rec['scene']} record against a {reference['scene']} reference")
    out = dict(rec, knob=knob, base=base,
               rel_error=relative_errors(rec["values"], reference["values"]))
    out["max_rel_error"] = max_error(out)
    return out


def groups(records: Iterable[Mapping]) -> dict[tuple, dict[str, Mapping]]:
    """Records grouped by setting: {setting_key: {scene: record}} (a later record of the same
    scene and setting replaces an earlier one)."""
    out: dict[tuple, dict[str, Mapping]] = {}
    for r in records:
        out.setdefault(setting_key(r["setting"]), {})[r["scene"]] = r
    return out


def pick(records: Iterable[Mapping], threshold: float = 0.02, cost: str = "stepping_time_s",
         scenes: Iterable[str] | None = None) -> dict | None:
    """The fastest setting whose errors all stay under ``threshold`` in every scene of
    ``scenes`` (default: every scene the records hold): the settings run for all of them, each
    costed as the sum of ``cost`` over the scenes. Returns {'setting', 'cost', 'records'} or
    None when no setting qualifies."""
    if cost not in COSTS:
        raise ValueError(f"cost must be one of {COSTS}, got {cost!r}")
    records = list(records)
    want = sorted({r["scene"] for r in records} if scenes is None else set(scenes))
    best = None
    for by_scene in groups(records).values():
        if any(s not in by_scene for s in want):
            continue
        rs = [by_scene[s] for s in want]
        if any(r.get("failed") or not max_error(r) < threshold for r in rs):
            continue
        c = float(sum(r[cost] for r in rs))
        if not math.isfinite(c):
            continue
        if best is None or c < best["cost"]:
            best = dict(setting=dict(rs[0]["setting"]), cost=c,
                        records={s: by_scene[s] for s in want})
    return best


def setting_cost(records: Iterable[Mapping], setting: Mapping, cost: str = "stepping_time_s",
                 scenes: Iterable[str] | None = None) -> float:
    """The ``cost`` of ``setting`` summed over ``scenes`` (NaN unless run for all)."""
    records = list(records)
    want = sorted({r["scene"] for r in records} if scenes is None else set(scenes))
    by_scene = groups(records).get(setting_key(setting), {})
    if any(s not in by_scene for s in want):
        return math.nan
    return float(sum(by_scene[s][cost] for s in want))


def combined(records: Iterable[Mapping], threshold: float = 0.02,
             cost: str = "stepping_time_s", scenes: Iterable[str] | None = None,
             margin: float = 0.0, own: float | None = None, hold: Iterable[str] = ()
             ) -> dict:
    """A candidate setting from the one-at-a-time front around the defaults (records of every
    scene, with ``rel_error``); run it to check it, since the knobs' errors may add up.

    When the defaults stay under ``threshold`` in every scene, every knob takes the value of
    its own cheapest setting that stays under it. When they do not, the cheapest setting of
    one knob that does (the fix, e.g. a slower platen) is taken, and every other knob the
    value of its cheapest setting whose properties stay within ``own`` (default half the
    threshold) of the defaults' own in every scene (a knob that barely moves the result).
    A value is taken only when it costs less than (1 − ``margin``) × the defaults' cost
    (so that timing noise does not pick a knob that changes nothing). The knobs are
    scene-free (the velocity is a factor of each scene's default): one setting serves all.
    The knobs in ``hold`` stay at their defaults."""
    records = list(records)
    scenes = sorted({r["scene"] for r in records} if scenes is None else set(scenes))
    own = 0.5 * threshold if own is None else own
    base = default_setting(scenes[0])
    by = groups(records)
    dflt = by.get(setting_key(base), {})
    if any(s not in dflt for s in scenes):
        raise ValueError(f"the defaults were not run for every scene of {scenes}")
    base_cost = setting_cost(records, base, cost, scenes)

    def one_knob(k: str) -> list[dict]:  # settings that differ from the default in k only
        return [g for g in by.values() if all(s in g for s in scenes)
                and all(g[scenes[0]]["setting"][q] == base[q] for q in KNOBS if q != k)
                and g[scenes[0]]["setting"][k] != base[k]]

    def passes(g: dict) -> bool:
        return all(not g[s].get("failed") and max_error(g[s]) < threshold for s in scenes)

    def near_default(g: dict) -> bool:
        return all(not g[s].get("failed") and all(
            e < own for e in relative_errors(g[s]["values"], dflt[s]["values"]).values())
            for s in scenes)

    def price(g: dict) -> float:
        return float(sum(g[s][cost] for s in scenes))

    hold = set(hold)
    out = dict(base)
    fixed = None
    if not passes(dflt):
        fixes = [(price(g), k, g) for k in KNOBS if k not in hold for g in one_knob(k)
                 if passes(g)]
        if fixes:
            _, fixed, g = min(fixes, key=lambda t: t[0])
            out[fixed] = g[scenes[0]]["setting"][fixed]
    ok = passes if passes(dflt) else near_default
    for k in KNOBS:
        if k == fixed or k in hold:
            continue
        good = [g for g in one_knob(k) if ok(g) and price(g) < (1.0 - margin) * base_cost]
        if good:
            out[k] = min(good, key=price)[scenes[0]]["setting"][k]
    return out


def departure(records: Iterable[Mapping], knob: str, value, scenes: Iterable[str]) -> float:
    """How far the one-knob setting (``knob`` = ``value``, the rest at the defaults) moves
    the properties from the defaults' run: the largest relative change over ``scenes``
    (inf when either was not run or failed)."""
    scenes = list(scenes)
    base = default_setting(scenes[0])
    by = groups(records)
    a = by.get(setting_key(base), {})
    b = by.get(setting_key({**base, knob: value}), {})
    worst = 0.0
    for s in scenes:
        if s not in a or s not in b or a[s].get("failed") or b[s].get("failed"):
            return math.inf
        errs = relative_errors(b[s]["values"], a[s]["values"]).values()
        worst = max([worst, *[e if math.isfinite(e) else math.inf for e in errs]])
    return worst
