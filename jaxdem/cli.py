"""Command line: ``jaxdem demo`` (a small bonded compression run) and ``jaxdem bench``.

The command line speaks the user's units (mm, MPa, m/s) with the unit in the flag name; the
library inside is SI.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time


def _cache() -> None:
    import jax

    path = os.environ.get("JAXDEM_CACHE", os.path.join(os.path.expanduser("~"), ".cache",
                                                       "jaxdem-xla"))
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


def _beta(text: str) -> float:
    b = float(text)
    if not b > 0:
        raise argparse.ArgumentTypeError(f"--beta must be > 0 (or 'inf'), got {text}")
    return b


def cmd_demo(args: argparse.Namespace) -> int:
    """Unconfined compression of a small bonded 2D block between two platens."""
    import numpy as np

    from jaxdem.genesis import install_bonds, pack_box
    from jaxdem.loop import load_below, run
    from jaxdem.materials import Strength, scaled_strength
    from jaxdem.particles import make_particles
    from jaxdem.scene import build_scene
    from jaxdem.walls import Wall

    w, h = args.width_mm * 1e-3, args.height_mm * 1e-3
    x, r = pack_box((w, h), seed=args.seed)
    pairs = install_bonds(x, r)
    v = args.platen_speed_m_per_s
    walls = [Wall.plane((0.0, 0.0), (0.0, 1.0), velocity=(0.0, v)),
             Wall.plane((0.0, h), (0.0, -1.0), velocity=(0.0, -v))]
    sigma = scaled_strength(50e6, args.beta)
    sc = build_scene(make_particles(x, r), pairs, beta=args.beta,
                     normal_strength=Strength.gaussian(sigma, 0.1 * sigma), seed=args.seed,
                     walls=walls, ramp_steps=2000, record_every=200,
                     records=("step", "wall_load", "wall_position", "bond_counts"))
    print(f"{sc.n_particles} disks, {sc.n_bonds} bonds, dt = {float(sc.params.dt):.3e} s "
          f"(critical {sc.dt_crit:.3e} s), beta = {args.beta}")
    t0 = time.perf_counter()
    res = run(sc, args.max_steps, stop=load_below(0.7, min_peak=1.0), progress=True)
    load = 0.5 * (res.records["wall_load"][:, 0] + res.records["wall_load"][:, 1])
    gap = res.records["wall_position"][:, 1, 1] - res.records["wall_position"][:, 0, 1]
    strain = (h - gap) / h
    stress = load / w  # 2D, unit thickness
    k = int(np.argmax(stress))
    counts = res.records["bond_counts"]
    summary = dict(n_particles=sc.n_particles, n_bonds=sc.n_bonds, steps=res.steps,
                   peak_stress_mpa=float(stress[k] / 1e6), strain_at_peak=float(strain[k]),
                   broken_at_end=int(counts[-1, 2]), ever_softened_at_end=int(counts[-1, 1]),
                   stopped_by=res.stopped_by, compile_s=res.compile_s,
                   wall_time_s=time.perf_counter() - t0)
    print(json.dumps(summary, indent=1))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from jaxdem.bench import pin_to_cores, run_bench

    if not args.all_cores:
        pin_to_cores(1)
    records = run_bench(quick=args.quick, json_path=args.json)
    if args.markdown:
        from jaxdem.bench import machine, markdown_table

        text = f"Machine: {machine()}\n\n" + markdown_table(records)
        tmp = args.markdown + ".tmp"
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, args.markdown)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="jaxdem", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="small 2D bonded compression test (the default job)")
    d.add_argument("--width-mm", type=float, default=30.0)
    d.add_argument("--height-mm", type=float, default=60.0)
    d.add_argument("--beta", type=_beta, default=math.inf)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--platen-speed-m-per-s", type=float, default=0.05)
    d.add_argument("--max-steps", type=int, default=200_000)
    d.set_defaults(func=cmd_demo)
    b = sub.add_parser("bench", help="engine throughput benchmark")
    b.add_argument("--quick", action="store_true", help="a few-minute subset")
    b.add_argument("--json", default=None, help="write the figures to this JSON file")
    b.add_argument("--markdown", default=None, help="write the table as markdown to this file")
    b.add_argument("--all-cores", action="store_true",
                   help="let XLA use every core (default: one core, measured faster here)")
    b.set_defaults(func=cmd_bench)
    args = parser.parse_args(argv)
    _cache()
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
