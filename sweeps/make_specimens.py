"""Regenerate the shipped specimens (jaxdem/specimens/data/) with the genesis of issue 16.

Each specimen is made in its own container by jaxdem.specimens.genesis.make_assembly (the
rectangles in boxes, the cylinders and disks inside circular walls) and written atomically;
its packing measures are printed as one JSON line. Run pinned to one core, e.g.

    taskset -c 1 python sweeps/make_specimens.py [NAME ...]

(no NAME: all of them; the 3D cylinder of 40 x 80 mm takes the longest).
"""

from __future__ import annotations

import json
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

from jaxdem.specimens.assembly import save  # noqa: E402
from jaxdem.specimens.disks import disk_specimen  # noqa: E402
from jaxdem.specimens.genesis import make_assembly  # noqa: E402
from jaxdem.specimens.shipped import shipped_dir  # noqa: E402

MM = 1e-3
SPECIMENS = {
    "rect2d_25x50mm_seed0.nc": lambda: make_assembly((25 * MM, 50 * MM), seed=0),
    "rect2d_60x120mm_seed0.nc": lambda: make_assembly((60 * MM, 120 * MM), seed=0),
    "rect2d_60x120mm_seed1.nc": lambda: make_assembly((60 * MM, 120 * MM), seed=1),
    "rect2d_60x120mm_seed2.nc": lambda: make_assembly((60 * MM, 120 * MM), seed=2),
    # Lac du Bonnet granite's 2D specimen (Table 2.7: W x H = 60 x 150 mm)
    "rect2d_60x150mm_seed0.nc": lambda: make_assembly((60 * MM, 150 * MM), seed=0),
    "cyl3d_20x25mm_seed0.nc": lambda: make_assembly((20 * MM, 20 * MM, 25 * MM), seed=0,
                                                    container="disk"),
    "disks/disk2d_D40mm_seed0.nc": lambda: disk_specimen(40 * MM, seed=0),
    "disks/disk2d_D40mm_seed1.nc": lambda: disk_specimen(40 * MM, seed=1),
    "disks/disk2d_D80mm_seed0.nc": lambda: disk_specimen(80 * MM, seed=0),
    "disks/disk3d_D24mm_t10mm_seed0.nc": lambda: disk_specimen(24 * MM, dim=3, seed=0,
                                                               thickness=10 * MM),
    # 6,900 spheres at 5 ms per minimiser step here: at most 8 floater rounds of 5,000 steps
    # (× √(n/2000)), the floaters left after them are counted in its info
    "cyl3d_40x80mm_seed0.nc": lambda: make_assembly((40 * MM, 40 * MM, 80 * MM), seed=0,
                                                    container="disk", max_expansions=8,
                                                    floater_steps=5000, progress=True),
    # Lac du Bonnet granite's 3D specimen (Table 2.7: D x H = 40 x 100 mm), as the 40 x 80 mm
    "cyl3d_40x100mm_seed0.nc": lambda: make_assembly((40 * MM, 40 * MM, 100 * MM), seed=0,
                                                     container="disk", max_expansions=8,
                                                     floater_steps=5000, progress=True),
}

KEYS = ("porosity", "coordination", "mechanical_coordination", "bond_coordination",
        "floaters_before", "floaters_left", "floater_expansions", "fabric_anisotropy",
        "isotropic_stress_reached_pa", "wall_stress_pa", "equilibrium_reached",
        "equilibrium_steps")


def main(names: list[str]) -> None:
    root = shipped_dir()
    for name in names or list(SPECIMENS):
        t0 = time.perf_counter()
        a = SPECIMENS[name]()
        save(a, root / name)
        out = dict(name=name, n_particles=a.n_particles, n_bonds=a.n_bonds,
                   time_s=round(time.perf_counter() - t0, 1),
                   **{k: a.info[k] for k in KEYS})
        print(json.dumps(out, default=float), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
