"""The macro-properties of Appendix A's 3D material (Table A.1) against β: unconfined
compression and direct tension of the shipped 40 × 80 mm cylinder, β = 0.01, 0.02, 0.05,
0.1, 1, ∞ with σ̄_c = 10 ± 1 MPa and τ̄_c = 100 ± 10 MPa held (Section A.3: "the normal bond
strength is not scaled"), bond-strength seeds 0 … N−1 on the one packing, the uniaxial
tests' default loadings (issue 22, item 2).

    taskset -c 0 python sweeps/table_a1_macro.py --betas 0.01,0.02,0.05,0.1,1,inf \\
        --seeds 1 --json results/table_a1_macro_3d.json

``--seed-list 1,2 --separate`` runs the given seeds, each alone (``--batch-size 1``: a lone
run, not a batch member; `beta_sweep`'s default on a one-device CPU does the same).
``--merge A.json B.json --json C.json`` writes the rows of earlier runs over the union of
their seeds (per β, each seed's values from the first file that has it) and prints them; it
runs nothing.

Each β is one `beta_sweep` call (its seeds in batches of ``--batch-size``); after each β the
rows so far are written (atomically) to the JSON, so a stopped sweep keeps what it measured.
Prints one line per β: UCS, UTS, E′, ν′ and UCS/UTS (mean ± std over the seeds).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

SPECIMEN = "cyl3d_40x80mm_seed0.nc"


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def _stat(v) -> dict:
    return {"mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
            "values": [float(x) for x in v]}


def _print_row(row: dict, extra: str = "") -> None:
    print(f"beta {row['beta']}: UCS {row['ucs_mpa']['mean']:.2f} ± {row['ucs_mpa']['std']:.2f}"
          f" MPa, UTS {row['uts_mpa']['mean']:.2f} ± {row['uts_mpa']['std']:.2f} MPa, "
          f"E' {row['e_gpa']['mean']:.2f} GPa, nu' {row['nu']['mean']:.3f}, UCS/UTS "
          f"{row['ucs_over_uts']['mean']:.2f} ± {row['ucs_over_uts']['std']:.2f} "
          f"(seeds {row['seeds']}{extra})", flush=True)


def _end_over_peak(ds) -> float:
    """|axial stress| at the last record over its peak [-] (1: the run ended at its peak)."""
    s = np.abs(np.asarray(ds["axial_stress"].values, float))
    return float(s[-1] / s.max()) if s.size and s.max() > 0 else float("nan")


def merge(paths: list[str], out: str) -> None:
    """Rows over the union of the files' seeds (each seed's values from the first file that
    has it for that β), written atomically to ``out``."""
    import json

    from jaxdem.bench.throughput import write_json

    per: dict = {}
    for path in paths:
        with open(path) as fh:
            d = json.load(fh)
        for row in d["rows"]:
            got = per.setdefault(str(row["beta"]), {})
            for k, s in enumerate(d["seeds"]):
                if s not in got:
                    got[s] = {q: row[q]["values"][k] for q in ("ucs_mpa", "uts_mpa", "e_gpa",
                                                                "nu")}
    rows = []
    for beta, got in per.items():
        seeds = sorted(got)
        v = {q: np.array([got[s][q] for s in seeds]) for q in ("ucs_mpa", "uts_mpa", "e_gpa",
                                                                 "nu")}
        row = {"beta": beta, "seeds": seeds, **{q: _stat(x) for q, x in v.items()},
               "ucs_over_uts": _stat(v["ucs_mpa"] / v["uts_mpa"])}
        rows.append(row)
        _print_row(row)
    write_json({"specimen": SPECIMEN, "merged_from": paths, "rows": rows}, out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--betas", type=_floats, default=_floats("0.01,0.02,0.05,0.1,1,inf"))
    ap.add_argument("--seeds", type=int, default=3, help="bond-strength seeds 0 ... N-1")
    ap.add_argument("--seed-list", type=lambda t: [int(v) for v in t.split(",") if v.strip()],
                    default=None, help="bond-strength seeds, comma-separated (overrides "
                    "--seeds)")
    ap.add_argument("--batch-size", type=int, default=None,
                    help="members per batched call (beta_sweep's default: one per CPU device)")
    ap.add_argument("--separate", action="store_true",
                    help="each seed alone: --batch-size 1")
    ap.add_argument("--json", default="table_a1_macro_3d.json")
    ap.add_argument("--merge", nargs="+", default=None,
                    help="JSON files of earlier runs to merge (runs nothing)")
    args = ap.parse_args()
    if args.merge:
        merge(args.merge, args.json)
        return

    from jaxdem.bench.throughput import write_json
    from jaxdem.labtests.notched_beam import table_a1_material, table_a1_strengths
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path
    from jaxdem.studies.beta_sweep import beta_sweep

    a = load(shipped_path(SPECIMEN))
    material, strengths = table_a1_material(), table_a1_strengths()
    seeds = args.seed_list if args.seed_list is not None else list(range(args.seeds))
    batch_size = 1 if args.separate else args.batch_size
    t0 = time.perf_counter()
    rows = []
    for beta in args.betas:
        t = time.perf_counter()
        summary, runs = beta_sweep(a, [beta], seeds=seeds, material=material,
                                   strengths=strengths, batch_size=batch_size)
        peak = summary.peak_stress.sel(beta=beta)
        ucs = np.abs(peak.sel(mode="compression").values) / 1e6
        uts = np.abs(peak.sel(mode="tension").values) / 1e6
        e = summary.young_modulus.sel(mode="compression", beta=beta).values / 1e9
        nu = summary.poisson_ratio.sel(mode="compression", beta=beta).values
        stopped = {f"{m}_stopped_by": [str(runs[(m, float(beta), s)].attrs.get("stopped_by"))
                                       for s in seeds] for m in ("compression", "tension")}
        # a run stopped by its step limit still has its peak when the last record is below it
        stopped.update({f"{m}_end_over_peak": [_end_over_peak(runs[(m, float(beta), s)])
                                               for s in seeds] for m in ("compression", "tension")})
        row = {"beta": "inf" if math.isinf(beta) else beta, "seeds": seeds, "ucs_mpa": _stat(ucs),
               "uts_mpa": _stat(uts), "e_gpa": _stat(e), "nu": _stat(nu),
               "ucs_over_uts": _stat(ucs / uts), "wall_time_s": time.perf_counter() - t,
               **stopped}
        rows.append(row)
        _print_row(row, f"; {row['wall_time_s']:.0f} s; {stopped['compression_stopped_by']} / "
                        f"{stopped['tension_stopped_by']}")
        write_json({"specimen": SPECIMEN, "particles": int(a.n_particles),
                    "bonds": int(a.n_bonds), "seeds": seeds, "rows": rows,
                    "wall_time_s": time.perf_counter() - t0}, args.json)


if __name__ == "__main__":
    main()
