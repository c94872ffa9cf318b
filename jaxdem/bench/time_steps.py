"""The time step each critical-step rule gives the benchmark's scenes: PFC's per-particle
estimate min √(m/Σk) against the spectral limit 2/ω_max of the scene's own springs
(:func:`jaxdem.engine.stability.spectral_time_step`), and what the spectral solve costs."""

from __future__ import annotations

import time

import jax.numpy as jnp

from jaxdem.engine.stability import spectral_time_step

#: the scenes of :func:`jaxdem.bench.throughput.lab_scene` and the engine blocks
SCENES = ("uniaxial2d", "brazilian2d-D280", "cylinder3d", "block2d", "block3d")


def time_step_rows(quick: bool) -> list[dict]:
    """One record per scene (float64, β = 0.1, the loading stage as built): ``dt_crit_pfc_s``
    and ``dt_crit_spectral_s`` [s], their ratio, ``spectral_solve_s`` [s] (the jvp's
    compilation and the ARPACK iterations together). ``quick`` leaves the 280 mm disk out."""
    from jaxdem.bench.throughput import BLOCKS, block_scene, lab_scene, machine

    out = []
    for name in SCENES:
        if quick and name == "brazilian2d-D280":
            continue
        if name in BLOCKS:
            sc = block_scene(len(BLOCKS[name]), BLOCKS[name], 0.1, jnp.float64, platens=False)
        else:
            sc = lab_scene(name, 0.1, jnp.float64)
        t = time.perf_counter()
        spec = spectral_time_step(sc.config, sc.params, sc.state)
        solve = time.perf_counter() - t
        rec = dict(scene=name, time_step_rule="pfc vs spectral", dim=sc.config.dim,
                   n_particles=sc.n_particles, n_bonds=sc.n_bonds, dt_crit_pfc_s=sc.dt_crit,
                   dt_crit_spectral_s=spec, ratio=spec / sc.dt_crit, spectral_solve_s=solve,
                   machine=machine())
        print(f"{name:18s} n={rec['n_particles']:6d} dt_crit pfc {sc.dt_crit:.4g} s, spectral "
              f"{spec:.4g} s ({rec['ratio']:.2f}x), solve {solve:.1f} s", flush=True)
        out.append(rec)
    return out


def time_step_table(records: list[dict]) -> str:
    """The records of :func:`time_step_rows` as a markdown table ('' when there are none)."""
    rows = [r for r in records if "time_step_rule" in r]
    if not rows:
        return ""
    lines = ["| scene | particles | bonds | dt_crit PFC (s) | dt_crit spectral (s) | ratio | "
             "spectral solve (s) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['n_particles']:,} | {r['n_bonds']:,} | "
                     f"{r['dt_crit_pfc_s']:.4g} | {r['dt_crit_spectral_s']:.4g} | "
                     f"{r['ratio']:.2f} | {r['spectral_solve_s']:.1f} |")
    return "\n".join(lines)
