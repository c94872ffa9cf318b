"""A batch on one CPU core against its members run alone: the loading stage of the shipped
40 × 80 mm cylinder (``cylinder3d`` of ``jaxdem bench``, float64, β = 0.1) through the serial
chunk, and through the batched chunk with 1 and with 3 members (identical copies), in
alternating rounds; prints the particle-steps/s of all members together and writes them as
JSON (atomically).

    taskset -c 0 python sweeps/batch_vs_serial.py --json results/batch_vs_serial_cylinder3d.json

``--token-ab`` adds the batched chunks as they were before the chunk's materialisation token
(:func:`jaxdem.common.struct.materialize_token` replaced by a null context: the 3D
kinematics' conditional turns into a select under ``vmap``), side by side. ``--walls-ab``
adds the batched chunks with the walls evaluated on every particle (the state's wall
candidate lists removed), as the batched chunk did before it kept the lists.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="cylinder3d",
                    help="a jaxdem.bench.throughput.lab_scene name")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--token-ab", action="store_true",
                    help="also the batched chunks without the materialisation token")
    ap.add_argument("--walls-ab", action="store_true",
                    help="also the batched chunks with the walls on every particle")
    ap.add_argument("--json", default="batch_vs_serial.json")
    args = ap.parse_args()

    import contextlib

    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from jaxdem.bench.throughput import lab_scene, machine, write_json
    from jaxdem.engine import chunks
    from jaxdem.engine.loop import stack_members

    sc = lab_scene(args.scene, 0.1, jnp.float64)
    every = sc.config.record_every

    token = chunks.materialize_token

    def make(batch: int, with_token: bool = True, wall_lists: bool = True):
        chunks.materialize_token = token if with_token else (
            lambda t: contextlib.nullcontext())
        chunks.batched_chunk_fn.cache_clear()
        chunks.compiled_chunk.cache_clear()
        prm, st = sc.params, sc.state
        if not wall_lists:
            st = st.set(walls=st.walls.set(near=None))
        if batch:
            prm, st = stack_members([prm] * batch), stack_members([st] * batch)
        fn, _ = chunks.compiled_chunk(sc.config, 2, prm, st, batched=bool(batch))
        chunks.materialize_token = token
        st, _ = fn(prm, st)
        jax.block_until_ready(st)
        return fn, prm, st, max(batch, 1)

    runs = {"serial chunk": make(0), "batched chunk, 1 member": make(1),
            "batched chunk, 3 members": make(3)}
    if args.token_ab:
        runs["batched chunk, 1 member, no token"] = make(1, False)
        runs["batched chunk, 3 members, no token"] = make(3, False)
    if args.walls_ab:
        runs["batched chunk, 1 member, walls on every particle"] = make(1, wall_lists=False)
        runs["batched chunk, 3 members, walls on every particle"] = make(3, wall_lists=False)
    out: dict = {}
    for rnd in range(args.rounds):
        for name, (fn, prm, st, b) in runs.items():
            t = time.perf_counter()
            for _ in range(3):
                st, _ = fn(prm, st)
            jax.block_until_ready(st)
            rate = 3 * 2 * every * b * sc.n_particles / (time.perf_counter() - t)
            out.setdefault(name, []).append(rate)
            print(f"round {rnd}: {name}: {rate:.3g} particle-steps/s", flush=True)
    write_json({"scene": args.scene, "particles": sc.n_particles, "machine": machine(),
                "unit": "particle-steps/s of all members together", "rounds": out},
               args.json)


if __name__ == "__main__":
    main()
