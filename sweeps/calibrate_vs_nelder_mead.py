"""jaxdem calibrate against scipy Nelder-Mead on the same simulations, side by side, on the
shipped 25 x 50 mm specimen (docs/calibration.md). Run pinned to one core:

    taskset -c 1 .venv/bin/python sweeps/calibrate_vs_nelder_mead.py results/calibration_25x50.json
"""

import json
import sys
import time

from jaxdem.specimens import assembly, shipped
from jaxdem.studies.calibrate import KEYS, Micro, Runner, Targets, calibrate
from jaxdem.studies.calibrate_baseline import nelder_mead

out = sys.argv[1]
a = assembly.load(shipped.shipped_path("rect2d_25x50mm_seed0.nc"))
report = {}
cases = {"table_2_2_beta_0.1": (Targets(51.18e9, 0.29, 93.53e6, 8.37e6), None)}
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
    print(name, "calibrate", json.dumps(mine), flush=True)
    nm = nelder_mead(a, tg, beta=0.1, max_simulations=120)
    base = {k: v for k, v in nm.items() if k not in ("history", "micro")}
    base["micro"] = None if nm["micro"] is None else nm["micro"].__dict__
    print(name, "nelder-mead", json.dumps(base), flush=True)
    report[name] = dict(targets=tg.__dict__, known=None if known is None else known.__dict__,
                        calibrate=mine, nelder_mead=base)
    with open(out, "w") as f:
        json.dump(report, f, indent=1)
