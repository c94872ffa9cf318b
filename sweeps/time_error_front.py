"""Run time against error (issue 5 §3): the time–error front of the accuracy knobs.

For the uniaxial compression (E, UCS) and tension (UTS) scenes and the Brazilian disk (BTS)
of :mod:`jaxdem.studies.accuracy`, runs the converged reference, the project's defaults and one knob
at a time from the defaults (:data:`jaxdem.studies.accuracy.VARIATIONS`), float32 at the reference
(its own error, apart from the time step's), then candidates combining every knob's cheapest
value that stayed under the threshold (backing off, one knob at a time, while a candidate
exceeds it). Writes the records as a JSON list (atomically, after every run, so that a
restarted sweep reuses what is done) and a figure of error against cost (stepping time and
steps), prints a table, and reports the fastest setting whose errors all stay under the
threshold and its speed-up over the reference (the conservative setting) and the defaults::

    nice -n 10 taskset -c 1 python sweeps/time_error_front.py \\
        --json results/time_error_front.json --figure results/time_error_front.png

``--knobs`` limits the front to some knobs (``--knobs safety,velocity_factor``); ``--plot-only``
redraws the figure and the table from the JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import os

THRESHOLD = 0.02
# from the reference: float32 alone (its own error, at the reference's small steps) and half
# the reference's speed (how far the reference itself is from convergence)
REFERENCE_VARIATIONS = {"dtype": ("float32",), "velocity_factor": (0.125,)}


def _jax_cache() -> None:
    """The persistent XLA cache of the tests (``.jax_cache``): a rerun skips compilation."""
    import jax

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    jax.config.update("jax_compilation_cache_dir",
                      os.environ.get("JAXDEM_JAX_CACHE", os.path.join(root, ".jax_cache")))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def write_json(records: list[dict], path: str) -> None:
    """Write ``records`` as a JSON list atomically (a temporary file renamed into place)."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(records, f, indent=1, default=float)
    os.replace(tmp, path)


def _label(rec: dict) -> str:
    k = rec.get("knob", "run")
    if k == "candidate":
        return "candidate " + rec.get("changes", "")
    if k not in rec["setting"]:
        return k
    v = rec["setting"][k]
    tail = " @ref" if rec.get("base") == "reference" else ""
    return f"{k}={v:g}{tail}" if isinstance(v, (int, float)) else f"{k}={v}{tail}"


def table(records: list[dict]) -> str:
    """The records as a fixed-width table: errors in %, costs as steps and seconds."""
    from jaxdem.studies.accuracy import PROPERTIES

    lines = [f"{'scene':6} {'setting':34} {'errors (%)':26} {'steps':>8} {'to stop':>8} "
             f"{'step s':>7} {'wall s':>7} {'n':>4} {'dt ns':>6}"]
    for r in records:
        err = r.get("rel_error")
        es = (" ".join(f"{p}={100 * err.get(p, math.nan):.3g}" for p in PROPERTIES[r["scene"]])
              if err is not None else  # a run not yet compared: its values in MPa
              " ".join(f"{p}:{v / 1e6:.5g}" for p, v in r["values"].items()))
        if r.get("failed"):
            es = "FAILED " + r["failed"][:19]
        lines.append(f"{r['scene']:6} {_label(r)[:34]:34} {es:26} {r['steps']:8d} "
                     f"{r['steps_to_stop']:8d} {r['stepping_time_s']:7.2f} "
                     f"{r['wall_time_s']:7.1f} {r.get('n_particles', 0):4d} "
                     f"{1e9 * r.get('dt_s', math.nan):6.1f}")
    return "\n".join(lines)


MARKERS = {"reference": ("*", "k"), "default": ("D", "tab:gray"), "safety": ("o", "tab:blue"),
           "velocity_factor": ("s", "tab:orange"), "ramp_steps": ("^", "tab:green"),
           "density_scale": ("v", "tab:red"), "dtype": ("P", "tab:purple"),
           "skin": ("<", "tab:brown"), "rebuild_at": (">", "tab:pink"),
           "record_every": ("h", "tab:olive"), "candidate": ("X", "tab:cyan")}
FLOOR = 1e-5  # errors below this (the reference itself, bit-identical runs) sit on the floor


def figure(records: list[dict], path: str, threshold: float = THRESHOLD) -> None:
    """Error against cost, one panel per scene and cost (stepping time, steps to stop), one
    marker per knob setting, log scales; the threshold as a dashed line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jaxdem.plots.figures import save_figure
    from jaxdem.studies.accuracy import SCENES

    scenes = [s for s in SCENES if any(r["scene"] == s for r in records)]
    from jaxdem.studies.accuracy import pick, setting_key

    best = pick(records, threshold, "steps_to_stop", scenes)
    best_key = None if best is None else setting_key(best["setting"])
    fig, axes = plt.subplots(2, len(scenes), figsize=(5.2 * len(scenes), 8.4), squeeze=False)
    costs = (("stepping_time_s", "stepping time [s] (loaded machine)"),
             ("steps_to_stop", "steps to the stop condition"))
    for col, scene in enumerate(scenes):
        rs = [r for r in records if r["scene"] == scene and not r.get("failed")]
        for row, (cost, xlabel) in enumerate(costs):
            ax = axes[row][col]
            seen = set()
            for r in rs:
                knob = r.get("knob", "candidate")
                m, c = MARKERS.get(knob, ("x", "k"))
                y = max(r["max_rel_error"], FLOOR) if math.isfinite(r["max_rel_error"]) else None
                if y is None:
                    continue
                face = "none" if r.get("base") == "reference" and knob != "reference" else c
                ax.scatter(r[cost], y, marker=m, s=60 if knob != "reference" else 140,
                           facecolors=face, edgecolors=c,
                           label=knob if knob not in seen else None, zorder=3)
                seen.add(knob)
                if setting_key(r["setting"]) == best_key:
                    ax.scatter(r[cost], y, marker="o", s=320, facecolors="none",
                               edgecolors="k", lw=1.5, zorder=4,
                               label="picked (fewest steps under the threshold)"
                               if "picked" not in seen else None)
                    seen.add("picked")
                if knob not in ("reference", "default", "candidate"):
                    v = r["setting"][knob]
                    ax.annotate(f"{v:g}" if isinstance(v, (int, float)) else str(v),
                                (r[cost], y), fontsize=7, xytext=(3, 3),
                                textcoords="offset points")
            ax.axhline(threshold, color="k", ls="--", lw=0.8)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("largest relative error vs reference")
            props = ", ".join(next(iter(rs))["values"]) if rs else ""
            ax.set_title(f"{scene} ({props})")
            ax.grid(True, which="both", alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"time–error front; dashed: {100 * threshold:g} %; errors below {FLOOR:g} "
                 "drawn at it; open markers: from the reference", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def summary(records: list[dict], threshold: float = THRESHOLD) -> str:
    """The fastest setting under the threshold, per cost, and its speed-up over the
    reference and the defaults; which scenes refuse float32."""
    from jaxdem.studies import accuracy as acc
    scenes = sorted({r["scene"] for r in records})
    ref = acc.reference_setting(scenes[0])
    dflt = acc.default_setting(scenes[0])
    out = []
    for cost in ("stepping_time_s", "steps_to_stop", "steps"):
        best = acc.pick(records, threshold, cost, scenes)
        if best is None:
            out.append(f"{cost}: no setting stays under {100 * threshold:g} % in {scenes}")
            continue
        changed = {k: v for k, v in best["setting"].items() if v != dflt[k]}
        errs = {s: {p: round(100 * e, 3) for p, e in r["rel_error"].items()}
                for s, r in best["records"].items()}
        c_ref = acc.setting_cost(records, ref, cost, scenes)
        c_def = acc.setting_cost(records, dflt, cost, scenes)
        out.append(f"{cost}: fastest under {100 * threshold:g} %: changes from the defaults "
                   f"{changed or 'none'}; cost {best['cost']:.4g} (reference {c_ref:.4g}, "
                   f"defaults {c_def:.4g}); {c_ref / best['cost']:.2f}x faster than the "
                   f"reference, {c_def / best['cost']:.2f}x than the defaults; errors % {errs}")
    for s in scenes:
        slow = [r for r in records if r["scene"] == s and r.get("base") == "reference"
                and r.get("knob") == "velocity_factor"]
        if slow:
            out.append(f"reference convergence on {s}: at velocity factor "
                       f"{slow[-1]['setting']['velocity_factor']:g} the largest change is "
                       f"{100 * slow[-1]['max_rel_error']:.3g} %")
        for base in ("default", "reference"):
            f32 = [r for r in records if r["scene"] == s and r.get("knob") == "dtype"
                   and r.get("base") == base]
            if f32:
                e = f32[-1]["max_rel_error"]
                verdict = "under" if e < threshold else "OVER"
                out.append(f"float32 from the {base} on {s}: largest error {100 * e:.3g} % "
                           f"({verdict} {100 * threshold:g} %)")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default="results/time_error_front.json")
    ap.add_argument("--figure", default="results/time_error_front.png")
    ap.add_argument("--scenes", default="ucs2d,uts2d,bts2d")
    ap.add_argument("--knobs", default=None, help="comma-separated knobs (default: all)")
    ap.add_argument("--threshold", type=float, default=THRESHOLD)
    ap.add_argument("--cost", default="stepping_time_s",
                    help="cost that ranks the knob values of a candidate")
    ap.add_argument("--margin", type=float, default=0.1,
                    help="a knob enters a candidate only when it saves this fraction of the "
                         "defaults' cost (timing noise)")
    ap.add_argument("--candidates", type=int, default=4, help="most candidate rounds")
    ap.add_argument("--convergence-scenes", default="ucs2d,uts2d,bts2d",
                    help="scenes where the reference is checked at half its speed")
    ap.add_argument("--setting", action="append", default=[], metavar="K=V,K=V",
                    help="also run this setting (knobs changed from the defaults) on every "
                         "scene, as a candidate; repeatable")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args(argv)

    records: list[dict] = []
    if os.path.exists(args.json):
        with open(args.json) as f:
            records = json.load(f)
    if not args.plot_only:
        records = sweep(records, args)
    print(table(records))
    print(summary(records, args.threshold))
    if records:
        figure(records, args.figure, args.threshold)
        print(f"wrote {args.json} and {args.figure}")
    return 0


def sweep(records: list[dict], args) -> list[dict]:
    """Run (or reuse from ``records``) the fronts and the candidates; returns the annotated
    records, also written to ``args.json``."""
    _jax_cache()
    from jaxdem.studies import accuracy as acc
    scenes = args.scenes.split(",")
    knobs = acc.VARIATIONS if args.knobs is None else {
        k: acc.VARIATIONS.get(k, ()) for k in args.knobs.split(",")}
    acc.variations(scenes[0], knobs)  # refuses an unknown knob before anything runs
    done = {(r["scene"], acc.setting_key(r["setting"])): r for r in records
            if not r.get("failed") and r.get("stopped_by") == "stop condition"}
    rows: list[dict] = []

    def keep(rec: dict) -> None:
        rec.update(load_average=os.getloadavg()[0], cores=sorted(os.sched_getaffinity(0)))
        done[(rec["scene"], acc.setting_key(rec["setting"]))] = rec
        # progress: the annotated rows so far and the runs not yet annotated
        shown = {(r["scene"], acc.setting_key(r["setting"])) for r in rows}
        write_json(rows + [r for k, r in done.items() if k not in shown], args.json)
        print(table([rec]).splitlines()[1], flush=True)

    refs = {}
    for scene in scenes:
        f = acc.front(scene, knobs, "default", done=done, on_record=keep)
        refs[scene] = f[0]
        rows += f
        at_ref = {k: v for k, v in REFERENCE_VARIATIONS.items()
                  if k != "velocity_factor" or scene in args.convergence_scenes.split(",")}
        rows += acc.front(scene, at_ref, "reference", reference=f[0], done=done,
                          on_record=keep)[1:]
        write_json(rows, args.json)
    dflt = acc.default_setting(scenes[0])
    front_rows = [r for r in rows if r["base"] != "reference"]

    def candidate(cand: dict) -> list[dict]:
        """Run (or reuse) ``cand`` on every scene; its annotated rows, added to ``rows``."""
        label = ",".join(f"{k}={cand[k]}" for k in acc.KNOBS if cand[k] != dflt[k])
        out = []
        for scene in scenes:
            key = (scene, acc.setting_key(cand))
            if key not in done:
                try:
                    keep(acc.run_setting(scene, cand))
                except Exception as e:  # noqa: BLE001 - a failed candidate is a result
                    keep(acc._failed(scene, cand, e))
            out.append(dict(acc.annotated(done[key], refs[scene], "candidate", "default"),
                            changes=label))
        shown = {(r["scene"], acc.setting_key(r["setting"])) for r in rows}
        rows.extend(r for r in out if (r["scene"], acc.setting_key(r["setting"])) not in shown)
        write_json(rows, args.json)
        return out

    # candidates of earlier sweeps (kept in the JSON) stay candidates
    shown = {acc.setting_key(r["setting"]) for r in rows}
    for key in dict.fromkeys(k for s, k in done if k not in shown):
        cand = dict(zip(acc.KNOBS, key, strict=True))
        if all((s, key) in done for s in scenes):
            candidate(cand)
    for text in args.setting:
        knobs = dict(kv.split("=", 1) for kv in text.split(","))
        candidate(acc.make_setting(scenes[0], **{
            k: v if k == "dtype" else float(v) if "." in v or "e" in v else int(v)
            for k, v in knobs.items()}))
    held: set[str] = set()  # knobs sent back to their defaults after a failed candidate
    for _ in range(args.candidates):
        cand = acc.combined(front_rows, args.threshold, args.cost, scenes, args.margin,
                            hold=held)
        changed = [k for k in acc.KNOBS if cand[k] != dflt[k]]
        if len(changed) < 2:  # the default, or a setting of the one-at-a-time front
            break
        out = candidate(cand)
        if all(r["max_rel_error"] < args.threshold for r in out):
            break
        # the knob that moved the defaults' result most goes back, but not the one that
        # fixes the defaults (whose own setting stays under the threshold)
        fix = acc.pick([r for r in front_rows if r["knob"] in changed], args.threshold,
                       args.cost, scenes)
        movers = [k for k in changed if fix is None or fix["setting"][k] == dflt[k]
                  or len(changed) == 1]
        if not movers:
            break
        held.add(max(movers, key=lambda k: acc.departure(front_rows, k, cand[k], scenes)))
    return rows


if __name__ == "__main__":
    raise SystemExit(main())
