"""Does a deeper locked-in overlap bring ν′ down within Eq. 3 (issue 16)? The seed-0
60 × 120 mm rectangle made by the genesis at isotropic stresses σ₀ (default 0.5 MPa, the
shipped packing's, and higher), each with bonds at its contacts and the locked-in forces
kept; per packing: the interior porosity and Z_m, the bonded pairs' median overlap, the static
solve's E′ and ν′ (:mod:`jaxdem.analysis.stiffness`) and the dynamic uniaxial compression and
tension at β = ∞ (Table 2.1, Table 2.2's strengths, bond-strength seed 0).

    taskset -c 1 python sweeps/poisson_prestress.py --stress-mpa 0.5,20 \\
        --json results/poisson_prestress.json

Writes one row per σ₀ to the JSON (atomically, after each).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

MM = 1e-3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stress-mpa", default="0.5,20")
    ap.add_argument("--json", required=True)
    args = ap.parse_args()

    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import numpy as np

    from jaxdem.analysis.stiffness import closed_set, static_model, tangent_moduli
    from jaxdem.labtests.setup import Setup
    from jaxdem.labtests.uniaxial import macro_properties
    from jaxdem.specimens.genesis import make_assembly

    rows = []
    for s_mpa in (float(v) for v in args.stress_mpa.split(",")):
        t0 = time.perf_counter()
        a = make_assembly((60 * MM, 120 * MM), seed=0, isotropic_stress=s_mpa * 1e6)
        t_gen = time.perf_counter() - t0
        i, j = a.bonds.T
        gap = np.linalg.norm(a.position[j] - a.position[i], axis=1) - a.radius[i] - a.radius[j]
        model = static_model(Setup(a))
        act = closed_set(model, 4e-4)
        e, nu = tangent_moduli(model, act, jnp.asarray(50e9), jnp.asarray(4.0))
        macro = macro_properties(a, beta=math.inf)
        rows.append(dict(
            isotropic_stress_mpa=s_mpa, n_particles=int(a.n_particles), n_bonds=int(a.n_bonds),
            porosity=a.info.get("porosity"), z_m=a.info.get("mechanical_coordination"),
            bonded_overlap_median_um=float(-np.median(gap)) * 1e6,
            static_e_gpa=float(e) / 1e9, static_nu=float(nu),
            bonded_contacts_closed=float(act.contacts[:model.n_bonds].mean()),
            **{k: v for k, v in macro.items() if not k.endswith("_stopped_by")},
            genesis_s=round(t_gen, 1), wall_time_s=round(time.perf_counter() - t0, 1)))
        print(json.dumps(rows[-1], default=float), flush=True)
        tmp = args.json + ".partial"
        with open(tmp, "w") as f:
            json.dump(rows, f, indent=1, default=float)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()
