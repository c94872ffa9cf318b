"""Table A.8 on the shipped 60 × 120 mm specimens: do the refined particles of Appendix A
change the material? Each packing (seeds 0, 1, 2) is tested as made (the baseline) and with a
refined band (Eqs. 42–43, level 2, φ = 1: the band's disks split twice, Table A.7's refined
mean radius half the baseline's), both under unconfined compression and direct tension with
Table A.7's micro-parameters and bond strengths at β = 0.1; each run draws its bond strengths
with the packing's seed.

The thesis' samples for Table A.8 are not described beyond "samples without refined zone";
the band here spans the whole width at mid-height and is half a width tall (|y − H/2| ≤ W/4,
a quarter of the sample), so that a failure plane in either test crosses it.

    taskset -c 1 python sweeps/table_a8.py --json results/table_a8.json

Prints one line per packing and variant, then the means and the refined-over-baseline
differences against Table A.8 (reference/seed_reference.yaml,
``appA_table_A_8_macro_2d_refined``), and writes them as JSON (atomically).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

# Table A.8 of the thesis: baseline and refined UCS [MPa], UTS [MPa], E [GPa], nu
THESIS = {"baseline": {"ucs_mpa": 34.33, "uts_mpa": 3.02, "e_gpa": 50.9, "nu": 0.31},
          "refined": {"ucs_mpa": 33.45, "uts_mpa": 2.97, "e_gpa": 51.5, "nu": 0.29}}
BETA = 0.1  # Table A.7 leaves beta blank; its strength ratio 11.37 needs a finite one
LEVEL, PHI = 2, 1.0  # the refinement (Section A.4.1; the notched beam's default level)
BAND = 0.25  # half height of the refined band, as a fraction of the width W


def refined_band(a, seed: int):
    """The packing with its band |y − y_c| ≤ BAND W refined (jaxdem.specimens.refine)."""
    from jaxdem.specimens.refine import refine

    lo, hi = a.bounds()
    yc, w = 0.5 * (lo[1] + hi[1]), float(hi[0] - lo[0])
    zone = np.abs(a.position[:, 1] - yc) <= BAND * w
    return refine(a, zone, level=LEVEL, phi=PHI, seed=seed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="packings 0 ... N-1 (at most 3)")
    ap.add_argument("--json", default="table_a8.json")
    args = ap.parse_args()

    from jaxdem.bench.throughput import write_json
    from jaxdem.labtests.notched_beam import appendix_a_material, appendix_a_strengths
    from jaxdem.labtests.uniaxial import macro_properties
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path

    material, strengths = appendix_a_material(), appendix_a_strengths()
    t0 = time.perf_counter()
    rows = []
    for s in range(args.seeds):
        base = load(shipped_path(f"rect2d_60x120mm_seed{s}.nc"))
        for variant, a in (("baseline", base), ("refined", refined_band(base, s))):
            row = {"seed": s, "variant": variant, "particles": int(a.n_particles),
                   "bonds": int(a.n_bonds),
                   "refined_max_overlap_m": float(a.info.get("refined_max_overlap_m", 0.0)),
                   "refined_unbonded": int(a.info.get("refined_unbonded", 0)),
                   **macro_properties(a, BETA, material, strengths, s)}
            print(f"packing {s} {variant} ({row['particles']} disks): UCS {row['ucs_mpa']:.2f} "
                  f"MPa, UTS {row['uts_mpa']:.3f} MPa, E {row['e_gpa']:.2f} GPa, nu "
                  f"{row['nu']:.3f} ({row['compression_stopped_by']} / "
                  f"{row['tension_stopped_by']}; {row['compression_wall_s']:.0f} + "
                  f"{row['tension_wall_s']:.0f} s)", flush=True)
            rows.append(row)
    summary = summarise(rows)
    for key, v in summary.items():
        print(f"{key}: baseline {v['baseline_mean']:.3f} ± {v['baseline_std']:.3f}, refined "
              f"{v['refined_mean']:.3f} ± {v['refined_std']:.3f}; refined − baseline "
              f"{v['difference_percent']:+.1f} % (paired, per packing: "
              f"{' '.join(f'{d:+.1f}' for d in v['paired_percent'])}); thesis "
              f"{v['thesis_baseline']} / {v['thesis_refined']} "
              f"({v['thesis_difference_percent']:+.1f} %)")
    print(f"{time.perf_counter() - t0:.0f} s in all")
    write_json({"rows": rows, "summary": summary, "beta": BETA, "level": LEVEL, "phi": PHI,
                "band_half_height_over_width": BAND,
                "wall_time_s": time.perf_counter() - t0}, args.json)


def summarise(rows: list[dict]) -> dict:
    """Per property: each variant's mean and std over the packings, the refined-over-
    baseline difference of the means and per packing [%], and the thesis' figures."""
    out = {}
    for key in ("ucs_mpa", "uts_mpa", "e_gpa", "nu"):
        v = {var: np.array([r[key] for r in rows if r["variant"] == var])
             for var in ("baseline", "refined")}
        tb, tr = THESIS["baseline"][key], THESIS["refined"][key]
        out[key] = dict(
            baseline_mean=float(v["baseline"].mean()), refined_mean=float(v["refined"].mean()),
            baseline_std=_std(v["baseline"]), refined_std=_std(v["refined"]),
            difference_percent=float(100 * (v["refined"].mean() / v["baseline"].mean() - 1)),
            paired_percent=[float(100 * (r / b - 1)) for b, r in
                            zip(v["baseline"], v["refined"], strict=True)],
            thesis_baseline=tb, thesis_refined=tr,
            thesis_difference_percent=100 * (tr / tb - 1),
            baseline_over_thesis=float(v["baseline"].mean() / tb))
    return out


def _std(v: np.ndarray) -> float:
    return float(v.std(ddof=1)) if len(v) > 1 else 0.0


if __name__ == "__main__":
    main()
