"""The wall time of a whole Brazilian map (issue 19, goal 4), timed end to end by one command.

The map is Fig. 3.3's: seven β × D = 40, 80, …, 320 mm × three seeds in 2D, at the thesis'
loading (``jaxdem sweep brazilian --loading thesis``). Its disks are made first (or found in
the assembly folder, or among the shipped ones) and timed apart: a genesis is made once per
disk and kept, a map is run again for every material. The map itself is then run by the
command a user types, in a child process on every core the benchmark was started with, and
timed from its start to its exit.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

#: Fig. 3.3's β (Section 3.3) and diameters [mm]; the goal's wall time [s] (issue 19)
MAP_BETAS = (0.015, 0.02, 0.05, 0.1, 1.0, 100.0, math.inf)
MAP_DIAMETERS_MM = (40.0, 80.0, 120.0, 160.0, 200.0, 240.0, 280.0, 320.0)
GOAL_WALL_S = 7200.0


@dataclasses.dataclass(frozen=True)
class MapSpec:
    """The map timed: ``betas``, ``diameters_mm`` [mm], ``seeds`` (a count: seeds 0 … n−1),
    ``dim`` and the ``loading`` of ``jaxdem sweep brazilian``."""

    betas: tuple[float, ...]
    diameters_mm: tuple[float, ...]
    seeds: int
    dim: int = 2
    loading: str = "thesis"

    @property
    def members(self) -> int:
        return len(self.betas) * len(self.diameters_mm) * self.seeds


def map_spec(quick: bool) -> MapSpec:
    """Fig. 3.3's whole map with three seeds; with ``quick`` β = 0.015 and ∞ × 40, 80 mm
    × one seed (the shipped disks)."""
    if quick:
        return MapSpec((0.015, math.inf), (40.0, 80.0), 1)
    return MapSpec(MAP_BETAS, MAP_DIAMETERS_MM, 3)


def _num(v: float) -> str:
    return "inf" if math.isinf(v) else f"{v:g}"


def sweep_command(spec: MapSpec, assembly_dir: str, out: str, devices: int) -> list[str]:
    """The ``jaxdem sweep brazilian`` command line of the map, sharded over ``devices`` CPU
    devices (one per core)."""
    cmd = [sys.executable, "-m", "jaxdem.cli.main", "sweep", "brazilian",
           "--dim", str(spec.dim), "--beta", ",".join(_num(b) for b in spec.betas),
           "--diameter-mm", ",".join(_num(d) for d in spec.diameters_mm),
           "--seeds", str(spec.seeds), "--loading", spec.loading,
           "--assembly-dir", assembly_dir, "--out", out]
    if devices > 1:
        cmd += ["--cpu-devices", str(devices)]
    return cmd


def make_disks(spec: MapSpec, assembly_dir: str) -> tuple[float, int]:
    """Make the map's disks that are neither in ``assembly_dir`` nor shipped; returns the
    seconds it took and how many were made."""
    from jaxdem.specimens.disks import cached_disk, found_disk

    made, t0 = 0, time.perf_counter()
    for d in spec.diameters_mm:
        for s in range(spec.seeds):
            if found_disk(assembly_dir, spec.dim, d * 1e-3, s) is None:
                cached_disk(assembly_dir, spec.dim, d * 1e-3, s, "genesis")
                made += 1
    return time.perf_counter() - t0, made


def map_row(spec: MapSpec, ds, wall_s: float, genesis_s: float, made: int,
            devices: int) -> dict:
    """The benchmark's record of a finished map ``ds`` (:func:`jaxdem.studies.maps.sweep`'s
    Dataset) that ran in ``wall_s`` [s] on ``devices`` devices."""
    n = np.asarray(ds["n_particles"].values, float)
    steps = np.asarray(ds["steps"].values, float)
    psteps = float(np.nansum(n * steps))
    kin = np.asarray(ds["kinetic_fraction_at_peak"].values, float)
    return {"map": f"brazilian{spec.dim}d", "loading": spec.loading,
            "betas": [_num(b) for b in spec.betas], "diameters_mm": list(spec.diameters_mm),
            "seeds": spec.seeds, "members": spec.members, "devices": devices,
            "wall_s": wall_s, "genesis_s": genesis_s, "disks_made": made,
            "member_stepping_s": float(np.nansum(ds["stepping_time"].values)),
            "particle_steps": psteps, "particle_steps_per_s": psteps / wall_s,
            "largest_particles": int(np.nanmax(n)),
            "kinetic_fraction_at_peak_max": float(np.nanmax(kin)),
            "goal_wall_s": GOAL_WALL_S, "meets_goal": bool(wall_s <= GOAL_WALL_S)}


def map_rows(quick: bool, assembly_dir: str = "specimens", cores: list[int] | None = None,
             out: str | None = None) -> list[dict]:
    """Make the disks, then run and time the map (:func:`map_spec`) by its command line on
    ``cores`` (default: this process's), one CPU device per core; returns its record.

    The map runs in a fresh temporary folder (so nothing is resumed) and is copied to
    ``out`` when given (atomically: a temporary name renamed into place).

    Raises:
        RuntimeError: the sweep command failed (its last output lines are in the message).
    """
    from jaxdem.studies.maps import open_map

    spec = map_spec(quick)
    pin = hasattr(os, "sched_setaffinity")  # not on macOS or Windows: every core
    if cores is None:
        cores = sorted(os.sched_getaffinity(0)) if pin else list(range(os.cpu_count() or 1))
    cores = list(cores)
    genesis_s, made = make_disks(spec, assembly_dir)
    with tempfile.TemporaryDirectory(prefix="jaxdem_map_") as tmp:
        tmp_out = os.path.join(tmp, "map.nc")
        cmd = sweep_command(spec, assembly_dir, tmp_out, len(cores))
        print("map: " + " ".join(cmd[2:]), flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True,
                              preexec_fn=(lambda: os.sched_setaffinity(0, set(cores)))
                              if pin else None)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            tail = " | ".join((proc.stdout + proc.stderr).strip().splitlines()[-5:])
            raise RuntimeError(f"map: the sweep command exited {proc.returncode}: {tail}")
        ds = open_map(tmp_out)
        row = map_row(spec, ds, wall, genesis_s, made, len(cores))
        ds.close()
        if out is not None:
            shutil.copyfile(tmp_out, out + ".tmp")
            os.replace(out + ".tmp", out)
            row["map_file"] = out
    print(f"map: {row['members']} members in {wall:.0f} s on {len(cores)} core(s) "
          f"(goal {GOAL_WALL_S:.0f} s), {made} disks made first in {genesis_s:.0f} s",
          flush=True)
    return [row]


def map_table(records: list[dict]) -> str:
    """The map records as a markdown table ('' when there are none)."""
    rows = [r for r in records if "map" in r]
    if not rows:
        return ""
    head = ("| map | loading | β | D mm | seeds | members | cores | wall s | goal s | "
            "particle-steps/s | member stepping s | disks made (s) | largest disk | "
            "max kinetic fraction at peak |\n|" + "---|" * 14 + "\n")
    return head + "".join(
        f"| {r['map']} | {r['loading']} | {len(r['betas'])} | "
        f"{_num(min(r['diameters_mm']))}–{_num(max(r['diameters_mm']))} | {r['seeds']} | "
        f"{r['members']} | {r['devices']} | {r['wall_s']:.0f} | {r['goal_wall_s']:.0f} | "
        f"{r['particle_steps_per_s']:.3g} | {r['member_stepping_s']:.0f} | "
        f"{r['disks_made']} ({r['genesis_s']:.0f}) | {r['largest_particles']:,} | "
        f"{r['kinetic_fraction_at_peak_max']:.2g} |\n" for r in rows)
