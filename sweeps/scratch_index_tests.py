"""The index tests of Chapter V's materials (Tables 5.2 and 5.8): unconfined compression and
direct tension of a 3D cylinder packed with the scratch prisms' radii (§5.2: uniform
0.8–1.33 mm), for S1, M1, M2 (Table 5.1/5.7) and the layer materials 'hard' and 'soft'
(Table 5.7, columns read as :func:`jaxdem.labtests.scratch.scratch_material` says), with the
thesis' loading speed V = 0.05 m/s (§5.2) for both tests.

    taskset -c 1 python sweeps/scratch_index_tests.py --materials S1 \\
        --assembly-dir specimens --json results/scratch_index_tests.json

The thesis does not give the index specimen's size; the default is a 25 × 50 mm cylinder
(H/D = 2, as Chapter II's), made by the genesis and kept in ``--assembly-dir``. The other
loading knobs are the uniaxial tests' defaults (density scaling × 2;
:func:`jaxdem.labtests.uniaxial.default_loading`), with the platen and grip speed replaced by
the thesis' 0.05 m/s: jaxdem's own tension default is 0.0125 m/s, because the UTS rises with
the rate (docs/design_notes.md), so the UTS here is the thesis' set-up, not the converged
one. The JSON is rewritten (atomically) after each material.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import time

#: Tables 5.2 and 5.8: UCS, UTS [MPa], E [GPa], ν of each material (None: not printed)
THESIS = {"S1": (62.55, 11.92, 6.92, 0.20), "M1": (19.5, 3.9, None, None),
          "M2": (231.06, 47.46, None, None), "hard": (98.4, 20.0, 9.79, 0.16),
          "soft": (26.53, 5.52, 3.77, 0.16)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--materials", default="S1", help="comma-separated, among " +
                    ", ".join(THESIS))
    ap.add_argument("--diameter-mm", type=float, default=25.0)
    ap.add_argument("--height-mm", type=float, default=50.0)
    ap.add_argument("--seed", type=int, default=0, help="packing and bond-strength seed")
    ap.add_argument("--speed-m-per-s", type=float, default=0.05,
                    help="platen and grip speed (§5.2: 0.05 m/s)")
    ap.add_argument("--contact-3d", choices=("series", "literal"), default="series",
                    help="the 3D point-contact convention (jaxdem.physics.materials.Material)")
    ap.add_argument("--assembly-dir", default="specimens")
    ap.add_argument("--json", required=True)
    args = ap.parse_args()
    names = args.materials.split(",")
    bad = [n for n in names if n not in THESIS]
    if bad:
        ap.error(f"--materials: {bad[0]!r} is not one of {', '.join(THESIS)}")

    from jaxdem.labtests.scratch import scratch_material
    from jaxdem.labtests.uniaxial import default_loading, uniaxial
    from jaxdem.specimens.assembly import load, save
    from jaxdem.specimens.genesis import make_assembly
    from jaxdem.specimens.prism import RMAX, RMIN

    d, h = args.diameter_mm * 1e-3, args.height_mm * 1e-3
    path = os.path.join(args.assembly_dir, f"cyl3d_{args.diameter_mm:g}x{args.height_mm:g}mm_"
                                           f"r{RMIN * 1e3:g}-{RMAX * 1e3:g}mm_seed{args.seed}.nc")
    t0 = time.perf_counter()
    if os.path.exists(path):
        a = load(path)
    else:
        a = make_assembly((d, d, h), rmin=RMIN, rmax=RMAX, container="disk", seed=args.seed,
                          progress=True)
        os.makedirs(args.assembly_dir, exist_ok=True)
        save(a, path)
    genesis_s = time.perf_counter() - t0
    rows = {}
    for name in names:
        mat, strengths = scratch_material(name)
        mat = dataclasses.replace(mat, contact_3d=args.contact_3d)
        row, t1 = {}, time.perf_counter()
        for mode in ("compression", "tension"):
            loading = dataclasses.replace(default_loading(mode), velocity=args.speed_m_per_s)
            ds = uniaxial(a, mode=mode, beta=math.inf, material=mat, strengths=strengths,
                          seed=args.seed, loading=loading, progress=True)
            at = ds.attrs
            key = "ucs_mpa" if mode == "compression" else "uts_mpa"
            row[key] = float(at["peak_stress_pa"]) / 1e6
            row[f"{mode}_stopped_by"] = str(at.get("stopped_by", ""))
            if mode == "compression":
                row.update(e_gpa=float(at["young_modulus_pa"]) / 1e9,
                           nu=float(at["poisson_ratio"]))
        ucs, uts, e, nu = THESIS[name]
        row.update(ratio=row["ucs_mpa"] / row["uts_mpa"], wall_time_s=time.perf_counter() - t1,
                   thesis=dict(ucs_mpa=ucs, uts_mpa=uts, e_gpa=e, nu=nu),
                   vs_thesis={k: (row[k] / v - 1 if v else None) for k, v in
                              (("ucs_mpa", ucs), ("uts_mpa", uts), ("e_gpa", e))})
        rows[name] = row
        print(json.dumps({name: row}), flush=True)
        tmp = args.json + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(dict(specimen=path, n_particles=a.n_particles, genesis_s=genesis_s,
                           speed_m_per_s=args.speed_m_per_s, contact_3d=args.contact_3d,
                           rows=rows), fh, indent=1)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
