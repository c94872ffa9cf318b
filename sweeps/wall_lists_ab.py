"""The 280 mm Brazilian disk with and without the walls' candidate lists, and the 2D block
(no walls), side by side in one process: three rounds of `time_scene` on each, the best of
each kept, pinned to core 0 (BENCHMARKS.md, 2026-12-24).

    python sweeps/wall_lists_ab.py   # writes results/wall_lists_disk_ab.json
"""

from __future__ import annotations

import json
import os


def main() -> None:
    os.sched_setaffinity(0, {0})
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from jaxdem.bench import throughput as tp

    f64 = jnp.float64
    scenes = {"disk lists": tp.lab_scene("brazilian2d-D280", 0.1, f64),
              "disk every particle": tp.lab_scene("brazilian2d-D280", 0.1, f64,
                                                  wall_lists=False),
              "block2d": tp.block_scene(2, tp.BLOCKS["block2d"], 0.1, f64, platens=False)}
    rounds: dict[str, list[float]] = {}
    for rep in range(3):
        for name, sc in scenes.items():
            res = tp.time_scene(sc, 2000 if "disk" in name else 8000, repeats=3)
            rounds.setdefault(name, []).append(res["particle_steps_per_s"])
            print(rep, name, f"{res['particle_steps_per_s']:.3e}", flush=True)
    out = {name: max(v) for name, v in rounds.items()}
    out["disk lists / block2d"] = out["disk lists"] / out["block2d"]
    out["disk every particle / block2d"] = out["disk every particle"] / out["block2d"]
    out["machine"] = tp.machine()
    out["rounds"] = rounds
    print(json.dumps(out, indent=1))
    tmp = "results/.wall_lists_disk_ab.json.partial"
    with open(tmp, "w") as fh:
        json.dump(out, fh, indent=1)
    os.replace(tmp, "results/wall_lists_disk_ab.json")


if __name__ == "__main__":
    main()
