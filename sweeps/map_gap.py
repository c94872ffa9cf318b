"""Where a Brazilian map's time goes (issue 19): one diameter bucket of Fig. 3.3's map run in
this process as `jaxdem sweep brazilian` runs it, profiled, its wall time split into set-up,
compilation, stepping, the host's work between chunks and the read-outs; beside it, the
bench's bare stepping (:func:`jaxdem.bench.throughput.time_scene`) of the bucket's first
member scene, alone and as a batch of one member per device (the vmapped chunk and the
per-device one side by side), on the same cores in the same run.

    python sweeps/map_gap.py --assembly-dir DISKS --diameter-mm 160 [--seeds 0,1,2]
        [--beta 0.015,0.02,0.05,0.1,1,100,inf] [--cpu-devices 2] [--json OUT]

The disks must be made (``jaxdem sweep brazilian`` or the map bench makes them). Prints one
JSON object (and writes it to ``--json``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import threading
import time

# what the time is spent on, and the functions that mark it: a sample of the main thread's
# stack goes to the category of its innermost frame that names one, so an XLA compilation
# inside a scene's set-up counts as compilation, and the categories do not overlap
CATEGORIES = (
    ("XLA compilation (chunk programs and set-up code)", ("compiler.py", "compile_or_get_cached")),
    ("chunk execution", ("loop.py", "_timed")),
    ("tracing and lowering the chunk programs", ("chunks.py", "compiled_chunk")),
    ("reading the disks", ("disks.py", "cached_disk")),
    ("building the scenes (set-up, time steps, neighbor lists)",
     ("runner.py", "stage_scene"), ("runner.py", "time_step"), ("runner.py", "build_stage"),
     ("loop.py", "share_neighbors")),
    ("result datasets (read-outs, crack catalog)", ("result.py", "result_dataset")),
    ("writing the member files", ("netcdf.py", "write_netcdf")),
)
REST = "the rest (host work between chunks: records, stop rules, guards, batching)"


class Sampler:
    """Samples a thread's Python stack every ``interval`` s from a daemon thread and adds
    the time since the last sample to the category of the innermost frame that names one
    (:data:`CATEGORIES`; :data:`REST` when none does)."""

    def __init__(self, thread_id: int, interval: float = 0.005):
        self.thread_id, self.interval = thread_id, interval
        self.seconds = {label: 0.0 for label, *_ in CATEGORIES} | {REST: 0.0}
        self.marks = {(f, n): label for label, *fns in CATEGORIES for f, n in fns}
        self.compiles: dict[str, float] = {}  # XLA compilation by its innermost jaxdem frame
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def _category(self, frame) -> tuple[str, str | None]:
        """(category, the innermost jaxdem frame ``file:function`` above it)."""
        label, caller = None, None
        while frame is not None:
            code = frame.f_code
            name = os.path.basename(code.co_filename), code.co_name
            if label is None:
                label = self.marks.get(name)
            elif caller is None and f"{os.sep}jaxdem{os.sep}" in code.co_filename:
                caller = ":".join(name)
            if label is not None and caller is not None:
                break
            frame = frame.f_back
        return label or REST, caller

    def _loop(self) -> None:
        last = time.perf_counter()
        while not self._stop.wait(self.interval):
            frame = sys._current_frames().get(self.thread_id)
            now = time.perf_counter()
            label, caller = self._category(frame)
            self.seconds[label] += now - last
            if label == CATEGORIES[0][0]:
                self.compiles[str(caller)] = self.compiles.get(str(caller), 0.0) + now - last
            last = now

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--assembly-dir", required=True)
    ap.add_argument("--diameter-mm", type=float, default=160.0)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--beta", default="0.015,0.02,0.05,0.1,1,100,inf")
    ap.add_argument("--cpu-devices", type=int, default=2)
    ap.add_argument("--bare-steps", type=int, default=4000,
                    help="steps of each bare-stepping timing (the bench's chunks)")
    ap.add_argument("--xla-cache", default=None,
                    help="XLA's persistent cache folder (default: a fresh one)")
    ap.add_argument("--bare-only", action="store_true", help="leave the bucket's run out")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()

    import jax

    jax.config.update("jax_num_cpu_devices", a.cpu_devices)
    # XLA's persistent cache as the CLI sets it (every program kept), in a fresh folder
    # unless one is given: a first run's compilations, and the repeats it loads
    jax.config.update("jax_compilation_cache_dir",
                      a.xla_cache or tempfile.mkdtemp(prefix="map_gap_xla_"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)

    import jax_md  # noqa: F401  (imported before the profile: a map imports it once)
    from jax.sharding import NamedSharding, PartitionSpec

    from jaxdem.bench.throughput import time_scene
    from jaxdem.common.netcdf import write_netcdf
    from jaxdem.engine.chunks import compiled_chunk, member_mesh
    from jaxdem.engine.loop import stack_members
    from jaxdem.labtests.brazilian import Brazilian, thesis_loading
    from jaxdem.labtests.runner import build_stage
    from jaxdem.labtests.setup import Setup
    from jaxdem.specimens.disks import cached_disk
    from jaxdem.studies.maps import Member, plan, run_members

    d = a.diameter_mm * 1e-3
    betas = [math.inf if b == "inf" else float(b) for b in a.beta.split(",")]
    seeds = [int(s) for s in a.seeds.split(",")]
    members = [m for m in plan(2, betas, [d], seeds) if isinstance(m, Member)]
    loading = thesis_loading()
    out: dict = dict(diameter_mm=a.diameter_mm, betas=a.beta, seeds=seeds,
                     members=len(members), devices=jax.local_device_count(),
                     loading="thesis")

    # the bucket as the sweep runs it, profiled
    if not a.bare_only:
        parts = tempfile.mkdtemp(prefix="map_gap_")
        done: list = []

        def keep(m, ds):
            write_netcdf(ds, os.path.join(parts, f"{m.key}.nc"))
            done.append(ds)

        t0 = time.perf_counter()
        with Sampler(threading.get_ident()) as sampler:
            run_members(members, a.assembly_dir, loading, jax.local_device_count(), False,
                        {d: seeds}, on_done=keep, devices=jax.local_device_count())
        wall = time.perf_counter() - t0
        psteps = sum(float(ds.attrs["steps"]) * float(ds.attrs["n_particles"]) for ds in done)
        # a batch's members share its stepping time and compile time: each member's share
        stepping = sum(float(ds.attrs["stepping_time_s"]) / int(ds.attrs["batch_size"])
                       for ds in done)
        compiling = sum(float(ds.attrs["compile_s"]) / int(ds.attrs["batch_size"]) for ds in done)
        out.update(wall_s=wall, split_s=sampler.seconds,
                   compilation_by_caller_s=dict(sorted(sampler.compiles.items(),
                                                       key=lambda kv: -kv[1])),
                   member_particle_steps=psteps,
                   batches_stepping_s=stepping, batches_compile_s=compiling,
                   particle_steps_per_wall_s=psteps / wall,
                   particle_steps_per_stepping_s=psteps / stepping if stepping else math.nan)

    # bare stepping of the bucket's first member's loading scene, same cores, same run
    test = Brazilian()
    disk = cached_disk(a.assembly_dir, 2, d, seeds[0], "genesis")
    setup = Setup(disk, beta=betas[-1], seed=seeds[0], loading=loading)
    sc, _ = build_stage(test, setup, test.geometry(setup), "load", None)
    r = time_scene(sc, a.bare_steps, repeats=3)
    bare = {"plain path, one member on one device": dict(
        particle_steps_per_s=r["particle_steps_per_s"], compile_s=r["compile_s"])}
    n_dev = jax.local_device_count()
    if n_dev > 1:  # a batch of one member per device, the vmapped chunk against per device
        sharding = NamedSharding(member_mesh(n_dev), PartitionSpec("member"))
        prm, st = (jax.device_put(stack_members([t] * n_dev), sharding)
                   for t in (sc.params, sc.state))
        k = 10
        for label, per_device in ((f"vmapped chunk, {n_dev} members sharded over "
                                   f"{n_dev} devices", 0),
                                  (f"one member per device, {n_dev} devices", n_dev)):
            fn, c_s = compiled_chunk(sc.config, k, prm, st, batched=True,
                                     per_device=per_device)
            s1, _ = fn(prm, st)
            jax.block_until_ready(s1)
            chunks = max(1, a.bare_steps // (k * sc.config.record_every))
            best = math.inf
            for _ in range(3):
                s1, t0 = st, time.perf_counter()
                for _ in range(chunks):
                    s1, _ = fn(prm, s1)
                jax.block_until_ready(s1)
                best = min(best, time.perf_counter() - t0)
            steps = chunks * k * sc.config.record_every
            bare[label] = dict(particle_steps_per_s=steps * n_dev * sc.n_particles / best,
                               compile_s=c_s)
    out.update(bare_first_member=bare, n_particles=int(sc.n_particles),
               bare_beta=str(betas[-1]))
    text = json.dumps(out, indent=1, default=float)
    print(text)
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            f.write(text + "\n")
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
