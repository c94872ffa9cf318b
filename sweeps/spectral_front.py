"""The spectral time step on the time–error front (issue 19): the scenes of
:mod:`jaxdem.studies.accuracy` at their default loading, with PFC's critical-step estimate at
safety 0.8 and 1.0 and with the spectral limit 2/ω_max at safety 0.3–0.7, each against the
scene's converged reference (run here, or read from ``--json`` when a previous run wrote it).
Writes the records as a JSON list (atomically) and prints one line per run::

    nice taskset -c 1 python sweeps/spectral_front.py --json results/spectral_front.json
"""

from __future__ import annotations

import argparse
import json
import os

from jaxdem.bench.throughput import write_json

GRID = (("pfc", 0.8), ("pfc", 1.0), ("spectral", 0.3), ("spectral", 0.4), ("spectral", 0.5),
        ("spectral", 0.6), ("spectral", 0.7))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default="results/spectral_front.json")
    ap.add_argument("--scenes", default="ucs2d,uts2d,bts2d")
    args = ap.parse_args(argv)
    import jax

    jax.config.update("jax_enable_x64", True)
    import jaxdem.studies.accuracy as acc

    records = []
    if os.path.exists(args.json):
        with open(args.json) as f:
            records = json.load(f)
    done = {(r["scene"], r["label"]): r for r in records}
    for scene in args.scenes.split(","):
        todo = [("reference", acc.reference_setting(scene))] + [
            (f"{rule} {s:g}", acc.make_setting(scene, "default", time_step=rule, safety=s))
            for rule, s in GRID]
        for label, setting in todo:
            if (scene, label) not in done:
                rec = dict(acc.run_setting(scene, setting), label=label)
                done[(scene, label)] = rec
                write_json(list(done.values()), args.json)
            rec = done[(scene, label)]
            ref = done[(scene, "reference")]["values"]
            err = {k: 100 * (v / ref[k] - 1) for k, v in rec["values"].items()}
            print(f"{scene} {label:13s} " + " ".join(f"{k} {v:+.2f} %" for k, v in err.items())
                  + f" | steps to stop {rec['steps_to_stop']} | dt {rec['dt_s']:.4g} s",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
