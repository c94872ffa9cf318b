"""Benchmarks (``jaxdem bench``): throughput of the thesis' scenes, batch scaling, memory, the
roofline, what each trace-time specialisation saves, and the YADE peer (issue 5).

Not part of the test suite. Each scene is stepped in chunks after one warm-up chunk that
compiles; compile time is kept apart. The figures are printed as a table and written as JSON
records (a list of dicts with at least ``scene``, ``dim``, ``dtype``, ``batch``,
``n_particles``, ``n_bonds``, ``steps``, ``particle_steps_per_s`` and ``compile_s``).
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

from jaxdem.bench.map_time import map_rows, map_table
from jaxdem.engine.chunks import compiled_chunk
from jaxdem.engine.loop import run, stack_members
from jaxdem.engine.scene import Scene, build_scene
from jaxdem.engine.step import make_step
from jaxdem.labtests.brazilian import Brazilian
from jaxdem.labtests.brazilian import default_loading as brazilian_loading
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.runner import build_stage
from jaxdem.labtests.setup import Setup
from jaxdem.labtests.uniaxial import Uniaxial
from jaxdem.physics.materials import Strength, scaled_strength
from jaxdem.physics.particles import make_particles
from jaxdem.physics.walls import Wall
from jaxdem.specimens.assembly import Assembly, load
from jaxdem.specimens.disks import cached_disk
from jaxdem.specimens.genesis import install_bonds, pack_box
from jaxdem.specimens.shipped import shipped_path


@functools.lru_cache(maxsize=8)
def _packed(size: tuple[float, ...], seed: int):
    x, r = pack_box(size, seed=seed)
    return x, r, install_bonds(x, r)


def block_scene(dim: int, size: tuple[float, ...], beta: float, dtype, seed: int = 0,
                platens: bool = True, platen_speed: float = 0.05, record_every: int = 100,
                free_contacts: bool = True) -> Scene:
    """A bonded block packed by :func:`jaxdem.specimens.genesis.pack_box` (Table 2.1 parameters),
    optionally between two frictionless platens loading it at ``platen_speed`` each."""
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
    return build_scene(p, pairs, beta=beta, normal_strength=Strength.gaussian(sigma, 0.1 * sigma),
                       seed=seed, walls=walls, ramp_steps=1000, record_every=record_every,
                       records=("wall_load", "bond_counts") if walls else ("bond_counts",),
                       free_contacts=free_contacts)


def _specimen(name: str) -> Assembly:
    return load(shipped_path(f"{name}.nc"))


def _disk280() -> Assembly:
    cache = os.environ.get("JAXDEM_DISKS", os.path.join(os.path.expanduser("~"), ".cache",
                                                        "jaxdem-disks"))
    return cached_disk(cache, 2, 0.28, 0, packing="pack")


def lab_scene(scene: str, beta: float, dtype, records: tuple[str, ...] | None = None,
              free_contacts: bool = True, record_every: int | None = None,
              wall_lists: bool = True) -> Scene:
    """The loading stage of a thesis scene, walls or grips moving at the test's velocity:

    * ``uniaxial2d``: unconfined compression of the shipped 60 × 120 mm specimen (genesis of
      Section 2.3);
    * ``brazilian2d-D280``: the 280 mm Brazilian disk (packed, 10,133 disks), made and cached
      in ``$JAXDEM_DISKS`` on first use;
    * ``cylinder3d``: unconfined compression of the shipped 40 × 80 mm cylinder.

    ``records`` replaces the scene's records (``()`` records the step number only),
    ``free_contacts=False`` leaves the neighbor list out (and with it the walls' candidate
    lists), ``wall_lists=False`` the walls' candidate lists only (every wall evaluated on
    every particle), ``record_every`` overrides the recording interval."""
    if scene == "brazilian2d-D280":
        test, a, loading = Brazilian(), _disk280(), brazilian_loading()
    else:
        a = _specimen({"uniaxial2d": "rect2d_60x120mm_seed0",
                       "cylinder3d": "cyl3d_40x80mm_seed0"}[scene])
        test, loading = Uniaxial("compression"), Loading()
    if record_every is not None:
        loading = dataclasses.replace(loading, record_every=record_every)
    setup = Setup(a, beta=beta, loading=loading, dtype=str(jnp.dtype(dtype)))
    sc, _ = build_stage(test, setup, test.geometry(setup), "load", None)
    if not (wall_lists and free_contacts) and sc.state.walls is not None:
        sc = dataclasses.replace(sc, state=sc.state.set(walls=sc.state.walls.set(near=None)))
    if records is None and free_contacts:
        return sc
    cfg = sc.config
    if records is not None:
        cfg = dataclasses.replace(cfg, records=tuple(records) or ("step",))
    if not free_contacts:
        cfg = dataclasses.replace(cfg, neighbors=None)
        sc = dataclasses.replace(sc, state=sc.state.set(free=None), neighbor_fns=None)
    return dataclasses.replace(sc, config=cfg)


def uniaxial_post_peak(beta: float, dtype, fraction: float = 0.7):
    """The ``uniaxial2d`` scene run (untimed) past its peak until the load has fallen to
    ``fraction`` of it: returns (scene, state, steps run) to time the cracked specimen as a
    real test leaves it (broken bonds, free contacts, neighbor rebuilds)."""
    test = Uniaxial("compression")
    setup = Setup(_specimen("rect2d_60x120mm_seed0"), beta=beta,
                  loading=Loading(stop_fraction=fraction), dtype=str(jnp.dtype(dtype)))
    g = test.geometry(setup)
    sc, _ = build_stage(test, setup, g, "load", None)
    res = run(sc, 2_000_000, stop=test.stop(setup, g))
    if res.stopped_by != "stop condition":
        raise RuntimeError(f"the uniaxial scene did not pass its peak ({res.stopped_by})")
    return res.scene, res.state, res.steps


def break_at_random(sc: Scene, fraction: float, seed: int = 1) -> Scene:
    """``sc`` with ``fraction`` of its bonds broken at random (a cracked specimen's cost:
    point contacts of broken pairs, more free contacts, neighbor rebuilds)."""
    rng = np.random.default_rng(seed)
    cut = jnp.asarray(rng.random(sc.n_bonds) < fraction)
    bs = sc.state.bonds
    bs = bs.set(break_step=jnp.where(cut, 0, bs.break_step),
                break_mode=jnp.where(cut, 1, bs.break_mode).astype(jnp.int8))
    return dataclasses.replace(sc, state=sc.state.set(bonds=bs))


def _analysis(fn) -> dict:
    """XLA's buffer sizes of a compiled chunk (arguments, outputs, temporaries) [bytes]."""
    try:
        m = fn.memory_analysis()
        return {"memory_bytes": int(m.argument_size_in_bytes + m.output_size_in_bytes
                                    + m.temp_size_in_bytes - m.alias_size_in_bytes),
                "temp_bytes": int(m.temp_size_in_bytes)}
    except Exception:  # noqa: BLE001 - not every backend reports it
        return {"memory_bytes": None}


def step_cost(sc: Scene) -> dict:
    """XLA's cost model of one step of ``sc`` (jitted alone; the chunk's loops hide their
    bodies from the cost model): floating-point operations and bytes accessed per step."""
    step = make_step(sc.config, rebuild=False) if sc.config.neighbors is not None else \
        make_step(sc.config)
    try:
        c = jax.jit(step).lower(sc.params, sc.state).compile().cost_analysis()
        c = c[0] if isinstance(c, list | tuple) else c
        return {"xla_flops_per_step": float(c["flops"]),
                "xla_bytes_per_step": float(c["bytes accessed"])}
    except Exception:  # noqa: BLE001 - a backend without a cost model
        return {}


def step_parts(sc: Scene, repeats: int = 5, calls: int = 10) -> dict:
    """Where one step of ``sc`` goes: each piece of :func:`jaxdem.engine.step.make_step`
    jitted alone and timed on the scene's state [µs per call, best of ``repeats`` runs of
    ``calls`` calls]: ``step`` (the whole step, no rebuild test), ``bonds`` (the bond law with
    its point contacts, loads not summed), ``bond_scatter`` (the bonds' loads summed onto the
    particles, the difference of two timings), ``free`` and ``free_scatter`` alike for the
    free contacts, ``rebuild`` (one neighbor-list rebuild), ``rebuild_test``, ``walls`` and
    ``integrate``. Each piece alone also writes its outputs to fresh buffers, which the step
    inside a chunk does in place, so the pieces add up to more than ``step``."""
    from jaxdem.engine import step as stp
    from jaxdem.physics import neighbors as nbl
    from jaxdem.physics.integrator import integrate
    from jaxdem.physics.walls import wall_forces

    cfg, prm, st = sc.config, sc.params, sc.state
    p = st.particles
    x = p.ref + p.disp
    n = sc.n_particles
    inc = prm.dt

    def best(fn, *args, k=calls):
        jax.block_until_ready(fn(*args))
        out = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(k):
                r = fn(*args)
            jax.block_until_ready(r)
            out = min(out, (time.perf_counter() - t0) / k)
        return 1e6 * out

    def summed(loads):
        return stp._scatter_pairs(n, [loads])

    res = {"step": best(jax.jit(stp.make_step(cfg, rebuild=False)), prm, st)}
    res["bonds"] = best(jax.jit(lambda prm, st: stp.bonded_forces(cfg, prm, st, inc)), prm, st)
    both = jax.jit(lambda prm, st: (lambda b: (b[0], summed(b[1])))(
        stp.bonded_forces(cfg, prm, st, inc)))
    res["bond_scatter"] = best(both, prm, st) - res["bonds"]
    if cfg.neighbors is not None:
        def free(prm, st, x):
            return stp.free_forces(cfg, prm, st, x, inc, rebuild=False)

        res["free"] = best(jax.jit(free), prm, st, x)
        res["free_scatter"] = best(jax.jit(lambda prm, st, x: (lambda f: (f[0], summed(f[1])))(
            free(prm, st, x))), prm, st, x) - res["free"]
        res["rebuild"] = best(jax.jit(lambda st, x: nbl.rebuild(
            cfg.neighbors, st.free, x, p.radius, prm.bond_keys)), st, x, k=2)
        res["rebuild_test"] = best(jax.jit(lambda st: stp.rebuild_due(cfg, st)), st)
    if cfg.walls:
        res["walls"] = best(jax.jit(lambda prm, st, x: wall_forces(
            cfg.walls, prm.walls, st.walls, x, st.particles.vel, st.particles.angvel,
            st.particles.radius, prm.kn_self, prm.ks_self, inc)), prm, st, x)
    res["integrate"] = best(jax.jit(lambda q, f, m: integrate(q, f, m, prm.dt, prm.damping, 1.0)),
                            p, p.force, p.moment)
    return res


def _tree_bytes(tree) -> int:
    return int(sum(x.size * x.dtype.itemsize for x in jax.tree_util.tree_leaves(tree)
                   if hasattr(x, "dtype")))


def time_scene(sc: Scene, steps: int, chunk_records: int = 10, repeats: int = 5,
               batch: int = 1, state=None) -> dict:
    """Compile once, warm up, then time ``repeats`` runs of about ``steps`` steps each and keep
    the best (the machine's noise only ever adds time); the median is reported beside it.
    ``batch`` > 1 runs that many copies of the scene as one ``vmap``ped call (the sweep's
    batched chunk); its throughput counts every member's particles."""
    every = sc.config.record_every
    prm, st = sc.params, sc.state if state is None else state
    if batch > 1:
        prm, st = stack_members([prm] * batch), stack_members([st] * batch)
    fn, compile_s = compiled_chunk(sc.config, chunk_records, prm, st, batched=batch > 1)
    st, _ = fn(prm, st)  # warm-up
    jax.block_until_ready(st)
    n_chunks = max(1, steps // (every * chunk_records))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n_chunks):
            st, _ = fn(prm, st)
        jax.block_until_ready(st)
        times.append(time.perf_counter() - t0)
    best = min(times)
    med = float(np.median(times))
    n = n_chunks * every * chunk_records
    npart = sc.n_particles * batch
    free = st.free
    res = dict(steps=n, seconds=best, seconds_median=med, steps_per_s=n / best,
               particle_steps_per_s=n * npart / best,
               particle_steps_per_s_median=n * npart / med,
               bond_steps_per_s=n * sc.n_bonds * batch / best, compile_s=compile_s,
               free_contacts=0 if free is None else int(np.max(free.count)),
               neighbor_builds=0 if free is None else int(np.max(free.n_builds)),
               broken=int(jnp.sum(st.bonds.break_step >= 0)) // batch,
               state_bytes=_tree_bytes(sc.state), params_bytes=_tree_bytes(sc.params))
    a = _analysis(fn)
    res.update(a)
    if batch == 1:
        res.update(step_cost(sc))
    if a.get("memory_bytes"):
        res["bytes_per_particle"] = a["memory_bytes"] / npart
    return res


def machine() -> str:
    cores = len(os.sched_getaffinity(0))
    return (f"{platform.machine()} {platform.processor() or 'cpu'}, {os.cpu_count()} cores "
            f"({cores} used by this process), {jax.devices()[0].device_kind}")


def pin_to_cores(n: int = 1) -> None:
    """Confine this process (and the XLA thread pool it starts) to ``n`` cores: one XLA
    process per core is the faster layout on a CPU, so sweeps shard over one device per core
    (docs/design_notes.md)."""
    cores = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, set(cores[:max(1, n)]))


def memory_bandwidth(mbytes: int = 256, repeats: int = 5) -> dict:
    """This core's memory bandwidth [B/s], measured as a numpy copy of ``mbytes`` MB (read +
    write counted), best of ``repeats``; and its float64 matrix-multiply rate [flop/s]."""
    n = mbytes * 2**20 // 8
    a = np.ones(n)
    b = np.empty(n)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.copyto(b, a)
        best = min(best, time.perf_counter() - t0)
    m = 1024
    x = np.random.default_rng(0).random((m, m))
    fbest = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        x @ x
        fbest = min(fbest, time.perf_counter() - t0)
    return {"copy_bytes_per_s": 2 * n * 8 / best, "matmul_flops_per_s": 2 * m**3 / fbest}


def roofline(rec: dict, bw: dict) -> dict:
    """Each scene's throughput as a fraction of the ceilings the machine sets: memory (the
    step must at least read the parameters and read and write the state once,
    ``params_bytes + 2 state_bytes`` per step; and XLA's cost-model bytes accessed per step),
    at the measured copy bandwidth; and XLA's flops per step at the measured float64
    matrix-multiply rate. A fraction is measured steps/s over the ceiling's steps/s."""
    out = {}
    least = (rec["params_bytes"] + 2 * rec["state_bytes"]) * rec["batch"]
    out["min_bytes_per_step"] = least
    out["roofline_min_bytes_fraction"] = rec["steps_per_s"] * least / bw["copy_bytes_per_s"]
    if rec.get("xla_bytes_per_step"):
        out["roofline_xla_bytes_fraction"] = (rec["steps_per_s"] * rec["xla_bytes_per_step"]
                                              / bw["copy_bytes_per_s"])
    if rec.get("xla_flops_per_step"):
        out["roofline_flops_fraction"] = (rec["steps_per_s"] * rec["xla_flops_per_step"]
                                          / bw["matmul_flops_per_s"])
    return out


def scene_specs(quick: bool) -> dict:
    """Steps per timed run of each scene (full / quick)."""
    return {"uniaxial2d": 4000 if quick else 20000,
            "brazilian2d-D280": 1000 if quick else 4000,
            "cylinder3d": 300 if quick else 1500,
            "block2d": 4000 if quick else 20000,
            "block3d": 150 if quick else 600}


#: issue 2's engine blocks (packed by genesis.pack_box): about 2,000 disks and 8,500 spheres
BLOCKS = {"block2d": (0.08, 0.15), "block3d": (0.04, 0.04, 0.08)}


def _record(scene: str, sc: Scene, dtype, beta: float, batch: int, state: str, res: dict,
            **extra) -> dict:
    rec = dict(scene=scene, state=state, dim=sc.config.dim, dtype=jnp.dtype(dtype).name,
               beta=beta, batch=batch, n_particles=sc.n_particles, n_bonds=sc.n_bonds,
               chunk_steps=sc.config.record_every * 10, machine=machine(), **res, **extra)
    print(f"{scene:18s} {state:9s} {rec['dtype']:8s} beta={beta:<5} batch={batch:<3} "
          f"n={rec['n_particles']:6d} bonds={rec['n_bonds']:6d} "
          f"steps/s={rec['steps_per_s']:8.0f} particle-steps/s={rec['particle_steps_per_s']:.3e}"
          f" compile={rec['compile_s']:.2f}s free={rec['free_contacts']}", flush=True)
    return rec


def _timed_rows(name: str, make, quick: bool, post_peak=None) -> list[dict]:
    """The rows of one scene, float64 and float32: ``make(dtype)`` intact, then past the
    peak: ``post_peak(dtype)`` -> (scene, state, steps run) where given, else the scene with
    half its bonds broken at random."""
    steps = scene_specs(quick)[name]
    reps = 3 if quick else 5
    out = []
    for dtype in (jnp.float64, jnp.float32):
        sc = make(dtype)
        out.append(_record(name, sc, dtype, 0.1, 1, "intact",
                           time_scene(sc, steps, repeats=reps)))
        if post_peak is not None:
            s, st, n = post_peak(dtype)
            out.append(_record(name, s, dtype, 0.1, 1, "post-peak", time_scene(
                s, steps, repeats=reps, state=st), steps_to_post_peak=n))
        else:
            s = break_at_random(sc, 0.5)
            out.append(_record(name, s, dtype, 0.1, 1, "half-broken",
                               time_scene(s, steps, repeats=reps)))
    return out


def throughput(quick: bool) -> list[dict]:
    """§1: each scene intact, float64 and float32, β = 0.1 (softening compiled); past the
    peak: the uniaxial scene as its own test leaves it at 70 % of the peak, the two large
    scenes with half their bonds broken at random (running them past the peak takes too long
    for a benchmark: docs/design_notes.md)."""
    out = []
    for scene in ("uniaxial2d", "brazilian2d-D280", "cylinder3d"):
        post = (lambda dt: uniaxial_post_peak(0.1, dt)) if scene == "uniaxial2d" else None
        out += _timed_rows(scene, lambda dt, scene=scene: lab_scene(scene, 0.1, dt), quick,
                           post)
    return out


def blocks(quick: bool) -> list[dict]:
    """Issue 2's engine figures: the free bonded blocks of :data:`BLOCKS` with their point
    contacts (no walls), β = 0.1, float64 and float32, intact and with half their bonds broken
    at random."""
    out = []
    for name, size in BLOCKS.items():
        out += _timed_rows(name, lambda dt, size=size: block_scene(len(size), size, 0.1, dt,
                                                                     platens=False), quick)
    return out


def batch_scaling(quick: bool) -> list[dict]:
    """§1: the uniaxial scene as one ``vmap``ped batch of 1, 4, 16 and 64 members (float64,
    one core): the batch's particle-steps/s against the single member's."""
    out = []
    steps = scene_specs(quick)["uniaxial2d"]
    sc = lab_scene("uniaxial2d", 0.1, jnp.float64)
    for b in ((1, 4, 16) if quick else (1, 4, 16, 64)):
        res = time_scene(sc, max(200 * 10, steps // b), repeats=3, batch=b)
        out.append(_record("uniaxial2d", sc, jnp.float64, 0.1, b, "intact", res))
    one = out[0]["particle_steps_per_s"]
    for r in out:
        r["batch_speedup"] = r["particle_steps_per_s"] / one
    return out


def specialisations(quick: bool) -> list[dict]:
    """§4: what each trace-time specialisation saves, on the uniaxial scene (float64), each
    pair timed side by side: the softening branch (β = 0.1 against β = ∞, which compiles
    none), the neighbor list (on against off: an intact specimen needs none), the records
    (every 100 steps against only the step number), and a finished sweep member still
    computed (a batch of 4 with 2 members done against the batch of 2 the sweep keeps), and
    the walls evaluated on every particle against their candidate lists."""
    steps = scene_specs(quick)["uniaxial2d"]
    out = []

    def pair(what: str, on: Scene, off: Scene, label_on: str, label_off: str, batch=(1, 1)):
        ra = time_scene(on, steps // batch[0], repeats=3, batch=batch[0])
        rb = time_scene(off, steps // batch[1], repeats=3, batch=batch[1])
        for lab, r, s, b in ((label_on, ra, on, batch[0]), (label_off, rb, off, batch[1])):
            out.append(_record("uniaxial2d", s, jnp.float64, math.inf if "inf" in lab else 0.1,
                               b, "intact", r, specialisation=what, variant=lab))
        # the time of one step of the whole call saved by the specialisation
        out[-1]["saving"] = 1.0 - ra["steps_per_s"] / rb["steps_per_s"]
        print(f"  {what}: {label_off} saves {100 * out[-1]['saving']:.1f} % of {label_on}")

    pair("softening branch", lab_scene("uniaxial2d", 0.1, jnp.float64),
         lab_scene("uniaxial2d", math.inf, jnp.float64), "beta=0.1", "beta=inf")
    pair("neighbor list", lab_scene("uniaxial2d", 0.1, jnp.float64),
         lab_scene("uniaxial2d", 0.1, jnp.float64, free_contacts=False), "free contacts on",
         "free contacts off")
    pair("records", lab_scene("uniaxial2d", 0.1, jnp.float64),
         lab_scene("uniaxial2d", 0.1, jnp.float64, records=()), "all records",
         "step number only")
    sc = lab_scene("uniaxial2d", 0.1, jnp.float64)
    pair("finished members", sc, sc, "batch 4 (2 finished)", "batch 2", batch=(4, 2))
    pair("wall lists", lab_scene("uniaxial2d", 0.1, jnp.float64, wall_lists=False), sc,
         "every particle", "candidate lists")
    return out


PARTS = ("throughput", "blocks", "batch", "specialisations", "time-steps", "map")
#: the parts run when none are named: all but ``map``, which runs a whole map (an hour or more)
DEFAULT_PARTS = PARTS[:-1]


def run_bench(quick: bool = False, json_path: str | None = None, peer: bool = False,
              parts: tuple[str, ...] = DEFAULT_PARTS, peer_quick: bool | None = None,
              map_options: dict | None = None) -> list[dict]:
    """The benchmark of issue 5: ``throughput`` (§1 scenes), ``blocks`` (issue 2's engine
    blocks), ``batch`` (vmap scaling), ``specialisations`` (§4), ``time-steps`` (each
    scene's critical step by PFC's rule and by the spectral one,
    :mod:`jaxdem.bench.time_steps`), with the roofline (§1) on every timed record; ``map``
    (issue 19, goal 4: a whole Brazilian map timed end to end,
    :func:`jaxdem.bench.map_time.map_rows` with the keywords ``map_options``); and with
    ``peer`` the YADE comparison (§2, :func:`jaxdem.bench.peers.run_peer_comparison`; its
    small cylinder with ``quick`` unless ``peer_quick`` says otherwise)."""
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        raise ValueError(f"parts: unknown {unknown}; allowed: {', '.join(PARTS)}")
    bw = memory_bandwidth()
    print(f"memory copy bandwidth {bw['copy_bytes_per_s'] / 1e9:.2f} GB/s, float64 matmul "
          f"{bw['matmul_flops_per_s'] / 1e9:.2f} Gflop/s", flush=True)
    out: list[dict] = []
    from jaxdem.bench.time_steps import time_step_rows

    runs = {"throughput": throughput, "blocks": blocks, "batch": batch_scaling,
            "specialisations": specialisations, "time-steps": time_step_rows,
            "map": lambda q: map_rows(q, **(map_options or {}))}
    for part in PARTS:
        if part in parts:
            recs = runs[part](quick)
            for r in recs:
                # a time-step record times no stepping; a map's is a whole command's
                if "time_step_rule" not in r and "map" not in r:
                    r.update(roofline(r, bw))
                r.update({"machine_" + k: v for k, v in bw.items()})
            out += recs
            if json_path:  # after every part, so that a later failure keeps these figures
                write_json(out, json_path)
    if peer:
        # lazy: the YADE peer run is optional and shells out to another program
        from jaxdem.bench.peers import PeerUnavailable, run_peer_comparison

        # the full cylinder's packing, run as the peer script has it, can take hours: stop
        # it at the 1e-3 stress tolerance the script means (the quick one packs in seconds)
        try:
            pq = quick if peer_quick is None else peer_quick
            out += run_peer_comparison(pq, pack_stress_tol=None if pq else 1e-3)
        except PeerUnavailable as e:
            print(f"peer comparison skipped: {e}", flush=True)
    if json_path:
        write_json(out, json_path)
    return out


def write_json(records: list[dict], path: str) -> None:
    """Write the records atomically (a temporary file renamed into place)."""
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(records, fh, indent=1, default=float)
    os.replace(tmp, path)


def markdown_table(records: list[dict]) -> str:
    """The benchmark records as markdown tables (for BENCHMARKS.md)."""
    thr = [r for r in records if "specialisation" not in r and "peer" not in r
           and "time_step_rule" not in r and "map" not in r]
    head = ("| scene | state | dtype | batch | particles | bonds | steps/s | particle-steps/s "
            "(best) | (median) | batch speed-up | bond-steps/s | compile (s) | bytes/particle | "
            "free contacts | min-bytes roofline | XLA-bytes roofline | XLA-flops roofline |\n|"
            + "---|" * 17 + "\n")
    rows = "".join(
        f"| {r['scene']} | {r['state']} | {r['dtype']} | {r['batch']} | {r['n_particles']:,} | "
        f"{r['n_bonds']:,} | {r['steps_per_s']:,.0f} | {r['particle_steps_per_s']:.3g} | "
        f"{r['particle_steps_per_s_median']:.3g} | {_fmt(r.get('batch_speedup'), '.2f')} | "
        f"{r['bond_steps_per_s']:.3g} | "
        f"{r['compile_s']:.2f} | {_fmt(r.get('bytes_per_particle'), '.0f')} | "
        f"{r['free_contacts']} | {_fmt(r.get('roofline_min_bytes_fraction'), '.3f')} | "
        f"{_fmt(r.get('roofline_xla_bytes_fraction'), '.3f')} | "
        f"{_fmt(r.get('roofline_flops_fraction'), '.3f')} |\n" for r in thr)
    text = head + rows if thr else ""
    spec = [r for r in records if "specialisation" in r]
    if spec:
        text += ("\n| specialisation | variant | batch | steps/s | particle-steps/s | saving |\n"
                 "|---|---|---|---|---|---|\n")
        text += "".join(
            f"| {r['specialisation']} | {r['variant']} | {r['batch']} | {r['steps_per_s']:,.0f}"
            f" | {r['particle_steps_per_s']:.3g} | "
            f"{_fmt(100 * r['saving'] if 'saving' in r else None, '.1f')} % |\n"
            for r in spec)
    peer = [r for r in records if "peer" in r]
    if peer:
        text += ("\n| scene | dtype | particles | bonds | particle-steps/s | peer | peer "
                 "particle-steps/s | ratio | time-to-peak ratio | peak stress ratio |\n|"
                 + "---|" * 10 + "\n")
        text += "".join(
            f"| {r['scene']} | {r['dtype']} | {r['n_particles']:,} | {r['n_bonds']:,} | "
            f"{r['particle_steps_per_s']:.3g} | {r['peer']} | "
            f"{r['peer_particle_steps_per_s']:.3g} | "
            f"{r['particle_steps_per_s'] / r['peer_particle_steps_per_s']:.2f} | "
            f"{_fmt(r.get('time_to_peak_speedup'), '.2f')} | "
            f"{_fmt(r.get('peak_stress_ratio'), '.3f')} |\n"
            for r in peer)
    maps = map_table(records)
    if maps:
        text += ("\n" if text else "") + maps
    return text


def _fmt(v, spec: str) -> str:
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)
