"""Benchmarks (``jaxdem bench``): throughput of bonded blocks, compile time apart.

Not part of the test suite. Each scene is stepped in chunks after one warm-up chunk that
compiles; the figures are printed as a table and written as JSON records.
"""

from __future__ import annotations

import dataclasses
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


def block_scene(dim: int, size: tuple[float, ...], beta: float, dtype, seed: int = 0,
                broken_fraction: float = 0.0, platens: bool = True, platen_speed: float = 0.05,
                record_every: int = 100, free_contacts: bool = True) -> Scene:
    """A bonded block (Table 2.1 parameters) between two frictionless platens that load it
    at 0.05 m/s each; optionally a fraction of its bonds broken at random beforehand."""
    x, r = pack_box(size, seed=seed)
    pairs = install_bonds(x, r)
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


def time_scene(sc: Scene, steps: int, chunk_records: int = 20) -> dict:
    """Compile once, then time ``steps`` steps (whole chunks)."""
    every = sc.config.record_every
    fn, compile_s = compiled_chunk(sc.config, chunk_records, sc.params, sc.state)
    st, _ = fn(sc.params, sc.state)  # warm-up
    jax.block_until_ready(st)
    n_chunks = max(1, steps // (every * chunk_records))
    t0 = time.perf_counter()
    for _ in range(n_chunks):
        st, rec = fn(sc.params, st)
    jax.block_until_ready(st)
    dt = time.perf_counter() - t0
    n = n_chunks * every * chunk_records
    free = 0 if st.free is None else int(st.free.count)
    return dict(steps=n, seconds=dt, steps_per_s=n / dt,
                particle_steps_per_s=n * sc.n_particles / dt,
                bond_steps_per_s=n * sc.n_bonds / dt, compile_s=compile_s, free_contacts=free,
                neighbor_builds=0 if st.free is None else int(st.free.n_builds),
                broken=int(jnp.sum(st.bonds.break_step >= 0)))


def machine() -> str:
    return f"{platform.machine()} {os.cpu_count()} cores, {jax.devices()[0].device_kind}"


SCENES = {
    "block2d": dict(dim=2, size=(0.08, 0.15)),
    "block3d": dict(dim=3, size=(0.04, 0.04, 0.08)),
}


def run_bench(quick: bool = False, json_path: str | None = None) -> list[dict]:
    """The engine benchmark: 2D block (~2,000 disks) and 3D block (~8,000 spheres), intact and
    with half the bonds broken, float64 and float32."""
    out = []
    steps = {2: 20000 if quick else 60000, 3: 4000 if quick else 10000}
    for name, kw in SCENES.items():
        for state_kind, frac in (("intact", 0.0), ("broken", 0.5)):
            for dtype in (jnp.float64, jnp.float32):
                for beta in ((0.1,) if quick else (0.1, math.inf)):
                    sc = block_scene(kw["dim"], kw["size"], beta, dtype, broken_fraction=frac)
                    res = time_scene(sc, steps[kw["dim"]])
                    rec = dict(scene=f"{name}-{state_kind}", dim=kw["dim"],
                               dtype=jnp.dtype(dtype).name, beta=beta, batch=1,
                               n_particles=sc.n_particles, n_bonds=sc.n_bonds, machine=machine(),
                               **res)
                    out.append(rec)
                    print(f"{rec['scene']:16s} {rec['dtype']:8s} beta={beta:<5} "
                          f"n={rec['n_particles']:6d} bonds={rec['n_bonds']:6d} "
                          f"steps/s={rec['steps_per_s']:9.0f} "
                          f"particle-steps/s={rec['particle_steps_per_s']:.3e} "
                          f"compile={rec['compile_s']:.2f}s free={rec['free_contacts']}",
                          flush=True)
    if json_path:
        tmp = json_path + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(out, fh, indent=1, default=float)
        os.replace(tmp, json_path)
    return out
