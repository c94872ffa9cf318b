"""Benchmarks (``jaxdem bench``): throughput of bonded blocks, compile time apart.

Not part of the test suite. Each scene is stepped in chunks after one warm-up chunk that
compiles; the figures are printed as a table and written as JSON records.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxdem.genesis import install_bonds, pack_box
from jaxdem.loop import compiled_chunk
from jaxdem.materials import Strength, scaled_strength
from jaxdem.particles import make_particles
from jaxdem.scene import Scene, build_scene
from jaxdem.walls import Wall


@functools.lru_cache(maxsize=8)
def _packed(size: tuple[float, ...], seed: int):
    x, r = pack_box(size, seed=seed)
    return x, r, install_bonds(x, r)


def block_scene(dim: int, size: tuple[float, ...], beta: float, dtype, seed: int = 0,
                broken_fraction: float = 0.0, platens: bool = True, platen_speed: float = 0.05,
                record_every: int = 100, free_contacts: bool = True) -> Scene:
    """A bonded block (Table 2.1 parameters) between two frictionless platens that load it
    at 0.05 m/s each; optionally a fraction of its bonds broken at random beforehand."""
    x, r, pairs = _packed(tuple(size), seed)
    p = make_particles(x, r, dtype=dtype)
    walls = []
    if platens:
        top = np.zeros(dim)
        top[-1] = size[-1]
        down = np.zeros(dim)
        down[-1] = -1.0
        walls = [Wall.plane(np.zeros(dim), -down, velocity=-platen_speed * down),
                 Wall.plane(top, down, velocity=platen_speed * down)]
    sigma = scaled_strength(50e6, beta)
    sc = build_scene(p, pairs, beta=beta, normal_strength=Strength.gaussian(sigma, 0.1 * sigma),
                     seed=seed, walls=walls, ramp_steps=1000, record_every=record_every,
                     records=("wall_load", "bond_counts") if walls else ("bond_counts",),
                     free_contacts=free_contacts)
    if broken_fraction > 0:
        rng = np.random.default_rng(seed + 1)
        m = sc.n_bonds
        cut = rng.random(m) < broken_fraction
        bs = sc.state.bonds
        bs = bs.set(break_step=jnp.where(jnp.asarray(cut), 0, bs.break_step),
                    break_mode=jnp.where(jnp.asarray(cut), 1, bs.break_mode).astype(jnp.int8))
        sc = dataclasses.replace(sc, state=sc.state.set(bonds=bs))
    return sc


def time_scene(sc: Scene, steps: int, chunk_records: int = 10, repeats: int = 5) -> dict:
    """Compile once, warm up, then time ``repeats`` runs of about ``steps`` steps each and keep
    the best (the machine's noise only ever adds time); the median is reported beside it."""
    every = sc.config.record_every
    fn, compile_s = compiled_chunk(sc.config, chunk_records, sc.params, sc.state)
    st, _ = fn(sc.params, sc.state)  # warm-up
    jax.block_until_ready(st)
    n_chunks = max(1, steps // (every * chunk_records))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n_chunks):
            st, _ = fn(sc.params, st)
        jax.block_until_ready(st)
        times.append(time.perf_counter() - t0)
    best = min(times)
    med = float(np.median(times))
    n = n_chunks * every * chunk_records
    return dict(steps=n, seconds=best, seconds_median=med, steps_per_s=n / best,
                particle_steps_per_s=n * sc.n_particles / best,
                particle_steps_per_s_median=n * sc.n_particles / med,
                bond_steps_per_s=n * sc.n_bonds / best, compile_s=compile_s,
                free_contacts=0 if st.free is None else int(st.free.count),
                neighbor_builds=0 if st.free is None else int(st.free.n_builds),
                broken=int(jnp.sum(st.bonds.break_step >= 0)))


def machine() -> str:
    cores = len(os.sched_getaffinity(0))
    return (f"{platform.machine()} {platform.processor() or 'cpu'}, {os.cpu_count()} cores "
            f"({cores} used by this process), {jax.devices()[0].device_kind}")


def pin_to_cores(n: int = 1) -> None:
    """Confine this process (and the XLA thread pool it starts) to ``n`` cores.

    Measured here: with both of this machine's 2 cores XLA:CPU splits every small fusion across
    two threads and a step of the 2D block takes about twice as long as on one core, so one XLA
    process per core is the faster layout (sweeps use several processes or devices).
    """
    cores = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, set(cores[:max(1, n)]))


def scene_specs(quick: bool) -> dict:
    return {
        "block2d": dict(dim=2, size=(0.08, 0.15), steps=10000 if quick else 30000),
        "block3d": dict(dim=3, size=(0.03, 0.03, 0.06) if quick else (0.04, 0.04, 0.08),
                        steps=1000 if quick else 3000),
    }


def markdown_table(records: list[dict]) -> str:
    """The benchmark records as a markdown table (for BENCHMARKS.md)."""
    head = ("| scene | dtype | β | particles | bonds | steps/s | particle-steps/s (best) | "
            "particle-steps/s (median) | bond-steps/s | compile (s) | free contacts |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|\n")
    rows = "".join(
        f"| {r['scene']} | {r['dtype']} | {r['beta']} | {r['n_particles']:,} | "
        f"{r['n_bonds']:,} | {r['steps_per_s']:,.0f} | {r['particle_steps_per_s']:.3g} | "
        f"{r['particle_steps_per_s_median']:.3g} | {r['bond_steps_per_s']:.3g} | "
        f"{r['compile_s']:.2f} | {r['free_contacts']} |\n" for r in records)
    return head + rows


def run_bench(quick: bool = False, json_path: str | None = None) -> list[dict]:
    """The engine benchmark: a 2D block (~2,000 disks) and a 3D block (~8,000 spheres; ~3,700
    with ``quick``) between two platens, intact and with half the bonds broken, float64 and
    float32, β = 0.1 (softening compiled) and, unless ``quick``, β = ∞."""
    out = []
    for name, kw in scene_specs(quick).items():
        # intact: the free block with its point contacts; +platens: two platen walls touching
        # it; broken: half the bonds broken at random, platens loading at 0.05 m/s
        for state_kind, frac, platens in (("intact", 0.0, False), ("intact+platens", 0.0, True),
                                          ("broken", 0.5, True)):
            for dtype in (jnp.float64, jnp.float32):
                for beta in ((0.1,) if quick else (0.1, math.inf)):
                    sc = block_scene(kw["dim"], kw["size"], beta, dtype, broken_fraction=frac,
                                     platens=platens, platen_speed=0.0 if frac == 0 else 0.05)
                    res = time_scene(sc, kw["steps"])
                    rec = dict(scene=f"{name}-{state_kind}", dim=kw["dim"],
                               dtype=jnp.dtype(dtype).name, beta=beta, batch=1,
                               n_particles=sc.n_particles, n_bonds=sc.n_bonds, machine=machine(),
                               **res)
                    out.append(rec)
                    print(f"{rec['scene']:22s} {rec['dtype']:8s} beta={beta:<5} "
                          f"n={rec['n_particles']:6d} bonds={rec['n_bonds']:6d} "
                          f"steps/s={rec['steps_per_s']:8.0f} "
                          f"particle-steps/s={rec['particle_steps_per_s']:.3e} "
                          f"(median {rec['particle_steps_per_s_median']:.3e}) "
                          f"compile={rec['compile_s']:.2f}s free={rec['free_contacts']}",
                          flush=True)
    if json_path:
        tmp = json_path + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(out, fh, indent=1, default=float)
        os.replace(tmp, json_path)
    return out
