"""The spectral time step on a 3D compression (issue 19): the shipped 20 × 25 mm cylinder
under the uniaxial test's default loading, with PFC's rule at 0.8 (the default) and the
spectral rule at 0.5 and 0.7, against a converged reference (PFC's rule at 0.2, the platens
at a quarter of the speed, ramped over 16 × the steps). Writes the records as a JSON list
(atomically, after every run; a rerun reuses them) and prints one line per run::

    nice taskset -c 0 python sweeps/spectral_front_3d.py --json results/spectral_front_3d.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

from jaxdem.bench.throughput import write_json

RUNS = (("reference", "pfc", 0.2, 0.25), ("pfc 0.8", "pfc", 0.8, 1.0),
        ("spectral 0.5", "spectral", 0.5, 1.0), ("spectral 0.7", "spectral", 0.7, 1.0))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default="results/spectral_front_3d.json")
    ap.add_argument("--specimen", default="cyl3d_20x25mm_seed0")
    ap.add_argument("--beta", type=float, default=0.1)
    args = ap.parse_args(argv)
    import jax

    jax.config.update("jax_enable_x64", True)
    from jaxdem.labtests.runner import run_test
    from jaxdem.labtests.setup import Setup
    from jaxdem.labtests.uniaxial import Uniaxial, default_loading
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path

    a = load(shipped_path(f"{args.specimen}.nc"))
    base = default_loading("compression")
    done = {}
    if os.path.exists(args.json):
        with open(args.json) as f:
            done = {r["label"]: r for r in json.load(f)}
    for label, rule, safety, speed in RUNS:
        if label not in done:
            ramp = base.ramp_steps * (16 if speed < 1 else 1)
            ld = dataclasses.replace(base, time_step=rule, safety=safety,
                                     velocity=base.velocity * speed, ramp_steps=ramp,
                                     max_steps=int(base.max_steps * 16))
            t = time.perf_counter()
            ds = run_test(Uniaxial("compression"), Setup(a, beta=args.beta, loading=ld))
            done[label] = dict(label=label, time_step=rule, safety=safety,
                               velocity_m_s=ld.velocity, ucs_pa=float(ds.attrs["peak_stress_pa"]),
                               e_pa=float(ds.attrs.get("young_modulus_pa", float("nan"))),
                               steps=int(ds.attrs["steps"]), dt_s=float(ds.attrs["dt_s"]),
                               wall_s=time.perf_counter() - t, n_particles=a.n_particles)
            write_json(list(done.values()), args.json)
        r, ref = done[label], done.get("reference")
        err = "" if ref is None else f" ({100 * (r['ucs_pa'] / ref['ucs_pa'] - 1):+.2f} %)"
        print(f"{label:13s} UCS {r['ucs_pa'] / 1e6:.2f} MPa{err}, E {r['e_pa'] / 1e9:.2f} GPa, "
              f"{r['steps']} steps, dt {r['dt_s']:.4g} s, {r['wall_s']:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
