"""How a β × D sweep should use a CPU's cores: the same Brazilian members run four ways.

- ``serial``:  one process on one core, the members one after another (plain ``jit``);
- ``vmap``:    one process on one core, the members as one ``vmap`` batch;
- ``sharded``: one process on all cores with ``jax_num_cpu_devices`` = cores, the batch's
  member axis sharded over the devices (``jaxdem.engine.loop.run_batch(devices=...)``);
- ``dask``:    ``jaxdem.studies.maps.sweep`` on a Dask ``LocalCluster`` of one single-threaded
  worker per core, each member a task of one (``jaxdem sweep --workers N``).

Every member runs a fixed number of steps (no stop condition), so each layout does the same
work. Prints a table and writes JSON records (``--json``). Each layout runs in its own
process (the device count and the core pinning must be set before JAX starts)::

    python sweeps/cpu_layouts.py --diameter-mm 80 --steps 20000 --json layouts.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

BETAS = (0.015, 0.1, 1.0, float("inf"))


def _members(diameter_mm: float):
    from jaxdem.studies.maps import plan

    return plan(2, BETAS, [diameter_mm * 1e-3], [0])


def _loading(steps: int):
    import dataclasses

    from jaxdem.labtests.brazilian import default_loading

    # a stop fraction of 0 never stops a run: every member runs ``steps`` steps
    return dataclasses.replace(default_loading(), stop_fraction=0.0, max_steps=steps)


def one(layout: str, diameter_mm: float, steps: int, disks: str) -> dict:
    """Run the members in this process with ``layout`` and return the timings."""
    cores = sorted(os.sched_getaffinity(0))
    if layout in ("serial", "vmap"):
        os.sched_setaffinity(0, {cores[0]})
    import jax

    if layout == "sharded":
        jax.config.update("jax_num_cpu_devices", len(cores))
    jax.config.update("jax_enable_x64", True)
    from jaxdem.studies.maps import run_members, sweep

    members = _members(diameter_mm)
    loading = _loading(steps)
    t0 = time.perf_counter()
    if layout == "dask":
        with tempfile.TemporaryDirectory() as tmp:
            ds = sweep(members, os.path.join(tmp, "map.nc"), disks, workers=len(cores),
                       loading=loading, batch_size=1)
            stepping = float(ds["stepping_time"].sum()) if "stepping_time" in ds else None
    else:
        batch = 1 if layout == "serial" else len(members)
        devices = jax.local_device_count() if layout == "sharded" else 1
        res = run_members(members, disks, loading=loading, batch_size=batch, devices=devices)
        stepping = (sum(float(r.attrs["stepping_time_s"]) for r in res) if batch == 1
                    else float(res[0].attrs["stepping_time_s"]))
    wall = time.perf_counter() - t0
    return dict(layout=layout, members=len(members), diameter_mm=diameter_mm, steps=steps,
                cores=len(os.sched_getaffinity(0)), devices=jax.local_device_count(), wall_s=wall,
                stepping_s=stepping)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diameter-mm", type=float, default=80.0)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--assembly-dir", default="data/specimens/disks")
    ap.add_argument("--layouts", default="serial,vmap,sharded,dask")
    ap.add_argument("--json")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.one:
        print(json.dumps(one(a.one, a.diameter_mm, a.steps, a.assembly_dir)))
        return 0
    out = []
    for layout in a.layouts.split(","):
        cmd = [sys.executable, __file__, "--one", layout, "--diameter-mm", str(a.diameter_mm),
               "--steps", str(a.steps), "--assembly-dir", a.assembly_dir]
        r = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if r.returncode:
            print(r.stderr[-3000:], file=sys.stderr)
            raise SystemExit(f"layout {layout} failed")
        rec = json.loads(r.stdout.strip().splitlines()[-1])
        out.append(rec)
        step = "" if rec["stepping_s"] is None else f"  stepping {rec['stepping_s']:7.1f} s"
        print(f"{layout:8s} members={rec['members']} cores={rec['cores']} "
              f"devices={rec['devices']}  wall {rec['wall_s']:7.1f} s{step}", flush=True)
    base = out[0]["wall_s"]
    for rec in out:
        rec["wall_vs_first"] = rec["wall_s"] / base
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(out, fh, indent=1)
        os.replace(tmp, a.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
