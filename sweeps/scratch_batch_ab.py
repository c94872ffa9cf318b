"""The L cutter's members one at a time against batched over two CPU devices, side by side in
one process (issue 21's batched L cutter): two bond-strength seeds of the same cut
(d = 10 mm, w = 25 mm, S1, 5 m/s) on one prism, to a short distance; the wall time of each
sweep (compilation included) and the members' stepping time, and how far the batched
members' window means lie from the lone ones (round-off grows through the contacts once the
cutter bites, so they agree only roughly).

    taskset -c 0,1 python sweeps/scratch_batch_ab.py \\
        --prism specimens/prism3d_L100xW25xH50mm_seed0.nc --distance-mm 5 \\
        --json results/scratch_batch_ab.json
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--prism", required=True)
    ap.add_argument("--distance-mm", type=float, default=5.0)
    ap.add_argument("--json", required=True)
    args = ap.parse_args()

    import jax

    jax.config.update("jax_num_cpu_devices", 2)
    jax.config.update("jax_enable_x64", True)
    import numpy as np

    from jaxdem.specimens.assembly import load
    from jaxdem.studies import scratch_sweep

    a = load(args.prism)
    d = args.distance_mm * 1e-3
    members = scratch_sweep.plan([0.01], [0.025], ["S1"], [0, 1])
    cut = scratch_sweep.Cut("L", distance=d, window=(0.2 * d, d))
    out = dict(prism=os.path.basename(args.prism), n_particles=int(a.n_particles),
               distance_mm=args.distance_mm, devices=jax.local_device_count(), runs={})
    for name, batch, devices in (("one at a time", 1, 1), ("batched, 2 devices", 2, 2)):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            ds = scratch_sweep.sweep(members, os.path.join(tmp, "s.nc"), prism=a, cut=cut,
                                     batch_size=batch, devices=devices)
            wall = time.perf_counter() - t0
        out["runs"][name] = dict(
            wall_time_s=wall, steps=[int(v) for v in ds.steps.values.ravel()],
            stepping_time_s=[float(v) for v in ds.stepping_time.values.ravel()],
            mean_force_h_n=[float(v) for v in ds.mean_force_h.values.ravel()],
            n_broken_end=[float(v) for v in ds.n_broken_end.values.ravel()])
        print(name, json.dumps(out["runs"][name]), flush=True)
    lone, bat = (np.array(out["runs"][k]["mean_force_h_n"]) for k in out["runs"])
    out["batched_over_lone_wall"] = (out["runs"]["batched, 2 devices"]["wall_time_s"]
                                     / out["runs"]["one at a time"]["wall_time_s"])
    out["mean_force_h_batched_over_lone"] = (bat / lone).tolist()
    print(json.dumps({k: out[k] for k in ("batched_over_lone_wall",
                                          "mean_force_h_batched_over_lone")}))
    tmp = args.json + ".partial"
    with open(tmp, "w") as f:
        json.dump(out, f, indent=1)
    os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
