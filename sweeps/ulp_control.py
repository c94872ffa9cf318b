"""One-ulp controls: how far a run moves when one coordinate of one particle moves by one ulp
(``np.nextafter``), the yardstick for a batch member against its lone run
(docs/engine_notes.md, "Batch members and lone runs").

    python sweeps/ulp_control.py disk     # the shipped 40 mm disk of test_member_time_step
    python sweeps/ulp_control.py table-a1 --json results/table_a1_control_ulp_betainf_seed0.json

``disk``: the Brazilian test of ``tests/labtests/test_member_time_step.py`` (0.1 m/s walls,
2,000 steps, records every 20), printing the difference of the wall-force records relative to
their largest value, and both BTS peaks. ``table-a1``: Table A.1's material on the shipped
40 × 80 mm cylinder at β = ∞, seed 0 (`beta_sweep`, compression and tension), printing UCS
and UTS of both runs. Writes the figures as JSON (atomically) with ``--json``.
"""

from __future__ import annotations

import argparse

import numpy as np


def _moved(a):
    from jaxdem.specimens.assembly import Assembly

    p = np.array(a.position, copy=True)
    p[0, 0] = np.nextafter(p[0, 0], 1.0)
    return Assembly(p, a.radius, a.bonds, a.density, dict(a.info))


def disk() -> dict:
    from jaxdem.labtests import Brazilian, Setup
    from jaxdem.labtests.loading import Loading
    from jaxdem.labtests.runner import run_test
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path

    a = load(shipped_path("disks/disk2d_D40mm_seed0.nc"))
    loading = Loading(velocity=0.1, ramp_steps=500, max_steps=2000, record_every=20)
    one, other = (run_test(Brazilian(), Setup(x, loading=loading)) for x in (a, _moved(a)))
    f0, f1 = one["force"].values, other["force"].values
    rel = np.abs(f1 - f0) / np.max(np.abs(f0))
    steps = one["step"].values
    for k in range(0, len(rel), 8):
        print(f"step {int(steps[k]):5d}: {rel[k]:.1e}")
    out = {"steps": steps.tolist(), "relative_force_difference": rel.tolist(),
           "max": float(rel.max()), "n_broken_end": int(one["n_broken"].values[-1]),
           "bts_peak_pa": [one.attrs["bts_peak_pa"], other.attrs["bts_peak_pa"]]}
    print(f"max {out['max']:.2e}; peaks {out['bts_peak_pa']}; bonds broken {out['n_broken_end']}")
    return out


def table_a1() -> dict:
    from jaxdem.labtests.notched_beam import table_a1_material, table_a1_strengths
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path
    from jaxdem.studies.beta_sweep import beta_sweep

    a = load(shipped_path("cyl3d_40x80mm_seed0.nc"))
    out = {}
    for name, x in (("as_shipped", a), ("one_ulp", _moved(a))):
        summary, _ = beta_sweep(x, [float("inf")], seeds=[0], material=table_a1_material(),
                                strengths=table_a1_strengths())
        peak = summary.peak_stress.sel(beta=float("inf"))
        out[name] = {m: float(abs(peak.sel(mode=mode).values[0]) / 1e6)
                     for m, mode in (("ucs_mpa", "compression"), ("uts_mpa", "tension"))}
        print(name, out[name], flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", choices=("disk", "table-a1"))
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = disk() if args.case == "disk" else table_a1()
    if args.json:
        from jaxdem.bench.throughput import write_json

        write_json(out, args.json)


if __name__ == "__main__":
    main()
