"""jaxdem calibrate against scipy Nelder-Mead on the same simulations, side by side, on a
shipped specimen (default the 25 x 50 mm one; docs/calibration.md). Run pinned to one core:

    taskset -c 1 .venv/bin/python sweeps/calibrate_vs_nelder_mead.py results/calibration_25x50.json
    taskset -c 1 .venv/bin/python sweeps/calibrate_vs_nelder_mead.py \\
        results/calibration_60x120_vs_nm.json --specimen rect2d_60x120mm_seed0.nc --cases table

Cases: ``table`` (Table 2.2's beta = 0.1 targets) and ``recovery`` (targets that a known
parameter set produced on the specimen). The report is written atomically as JSON.
"""

import argparse
import json
import time

from jaxdem.bench.throughput import write_json
from jaxdem.specimens import assembly, shipped
from jaxdem.studies.calibrate import KEYS, Micro, Runner, Targets, calibrate
from jaxdem.studies.calibrate_baseline import nelder_mead

ap = argparse.ArgumentParser(description=__doc__,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("out")
ap.add_argument("--specimen", default="rect2d_25x50mm_seed0.nc")
ap.add_argument("--cases", default="table,recovery")
ap.add_argument("--max-nm-simulations", type=int, default=120)
args = ap.parse_args()
a = assembly.load(shipped.shipped_path(args.specimen))
report = {"specimen": args.specimen, "n_particles": a.n_particles}
cases = {}
wanted = args.cases.split(",")
if "table" in wanted:
    cases["table_2_2_beta_0.1"] = (Targets(51.18e9, 0.29, 93.53e6, 8.37e6), None)
if "recovery" in wanted:
    # a target a known parameter set produced (the recovery case of tests/studies)
    truth = Micro(e_c=40e9, ratio=2.5, sigma_c=12e6, tau_c=40e6, beta=0.1)
    (m,) = Runner(a).run([truth])
    cases["recovery"] = (Targets(m["young_modulus"], m["poisson_ratio"], m["ucs"], m["uts"]),
                         truth)
for name, (tg, known) in cases.items():
    t = time.perf_counter()
    ds = calibrate(a, tg, beta=0.1, seeds=[0, 1, 2], progress=True)
    mine = dict(wall_time_s=time.perf_counter() - t, converged=ds.attrs["converged"],
                simulations=ds.attrs["simulations"], static_solves=ds.attrs["static_solves"],
                micro={k: ds.attrs[k] for k in ("e_c_pa", "ratio", "sigma_c_pa", "tau_c_pa")},
                macro={k: ds.attrs[f"{k}_mean"] for k in KEYS},
                spread={k: ds.attrs[f"{k}_std"] for k in KEYS},
                errors={k: ds.attrs[f"{k}_error"] for k in KEYS},
                static_e_factor=ds.attrs["static_e_factor"],
                static_nu_shift=ds.attrs["static_nu_shift"])
    print(name, "calibrate", json.dumps(mine, default=float), flush=True)
    nm = nelder_mead(a, tg, beta=0.1, max_simulations=args.max_nm_simulations)
    base = {k: v for k, v in nm.items() if k not in ("history", "micro")}
    base["micro"] = None if nm["micro"] is None else nm["micro"].__dict__
    print(name, "nelder-mead", json.dumps(base, default=float), flush=True)
    report[name] = dict(targets=tg.__dict__, known=None if known is None else known.__dict__,
                        calibrate=mine, nelder_mead=base)
    write_json(report, args.out)
