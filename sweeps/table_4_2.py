"""Table 4.2 on the shipped 60 × 120 mm specimens: UCS, UTS, E′ and ν′ of Chapter IV's
material (Table 4.1: E_c = Ē_c = 50 GPa, k̄_n/k̄_s = 1, σ̄_c = 50 ± 5, τ̄_c = 20 ± 2 MPa,
β = ∞), unconfined compression and direct tension of each packing (seeds 0, 1, 2; each
packing's bond strengths drawn with its own seed), the tests' default loadings.

    taskset -c 1 python sweeps/table_4_2.py --json results/table_4_2.json

Prints one line per packing and the mean ± std against the thesis' Table 4.2
(reference/seed_reference.yaml, ``ch4_table_4_2_macro``) and writes them as JSON
(atomically).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

# Table 4.2 of the thesis: UCS [MPa], UTS [MPa], E' [GPa], nu'
THESIS = {"ucs_mpa": 42.4, "uts_mpa": 15.0, "e_gpa": 23.24, "nu": 0.38}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=3, help="packings 0 ... N-1 (at most 3)")
    ap.add_argument("--json", default="table_4_2.json")
    args = ap.parse_args()

    from jaxdem.bench.throughput import write_json
    from jaxdem.labtests.bending import chapter4_material, chapter4_strengths
    from jaxdem.labtests.uniaxial import macro_properties
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path

    material, strengths = chapter4_material(math.inf), chapter4_strengths(math.inf)
    t0 = time.perf_counter()
    rows = []
    for s in range(args.seeds):
        a = load(shipped_path(f"rect2d_60x120mm_seed{s}.nc"))
        row = {"seed": s, "particles": int(a.n_particles), "bonds": int(a.n_bonds),
               **macro_properties(a, math.inf, material, strengths, s)}
        print(f"packing {s} ({row['particles']} disks): UCS {row['ucs_mpa']:.2f} MPa, UTS "
              f"{row['uts_mpa']:.2f} MPa, E' {row['e_gpa']:.2f} GPa, nu' {row['nu']:.3f} "
              f"({row['compression_stopped_by']} / {row['tension_stopped_by']}; "
              f"{row['compression_wall_s']:.0f} + {row['tension_wall_s']:.0f} s)", flush=True)
        rows.append(row)
    summary = {}
    for key, ref in THESIS.items():
        v = np.array([r[key] for r in rows])
        summary[key] = {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1
                        else 0.0, "thesis": ref, "ratio": float(v.mean() / ref)}
        print(f"{key}: {v.mean():.3f} ± {summary[key]['std']:.3f} (thesis {ref}; ratio "
              f"{v.mean() / ref:.3f})")
    ratio = np.array([r["ucs_mpa"] / r["uts_mpa"] for r in rows])
    summary["ucs_over_uts"] = {"mean": float(ratio.mean()), "thesis": 42.4 / 15.0}
    print(f"UCS/UTS {ratio.mean():.2f} (thesis {42.4 / 15.0:.2f}); "
          f"{time.perf_counter() - t0:.0f} s in all")
    write_json({"rows": rows, "summary": summary, "wall_time_s": time.perf_counter() - t0},
               args.json)


if __name__ == "__main__":
    main()
